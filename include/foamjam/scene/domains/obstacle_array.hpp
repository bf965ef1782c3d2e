#pragma once
// A periodic array of circular obstacles: one obstacle in a box periodic in
// x and y, so the box is the unit cell of a rectangular lattice of
// obstacles with spacings Lx and Ly (flow through a model porous medium,
// with no walls). A domain kind (scene/domain_kinds.hpp), registered in
// DomainKinds (scene/domain_spec.hpp).
#include "foamjam/scene/domain_kinds.hpp"

namespace foamjam {

struct ObstacleArrayDomain : DomainKindBase, ObstacleParams<ObstacleArrayDomain> {
  static constexpr const char* key = "obstacle_array";
  static constexpr const char* doc =
      "a periodic array of obstacles: one obstacle in a box periodic in x and y, the unit cell of a lattice of obstacles (no walls)";
  static constexpr bool kWalled = false;
  static constexpr const char* kFixed = "obstacle's bubbles";
  static const Fields<ObstacleArrayDomain>& fields() {
    static const Fields<ObstacleArrayDomain> f = obstacle_fields<ObstacleArrayDomain>();
    return f;
  }
  // The largest mobile radius of the scene's distribution.
  template <class Sc>
  static double max_radius(const Sc& s) {
    const auto& g = s.geometry;
    return g.bidisperse() ? g.ratio * g.small_radius() : 1.0 + g.w;
  }
  template <class Sc>
  std::pair<double, double> blocked(const Sc&) const { return obstacle_blocked(); }
  // The obstacle keeps two largest radii from the box's y-edges, so no
  // bubble meets both the obstacle and its image across y (its push and
  // on_obstacle measure y without a periodic image).
  template <class Sc>
  void check(const Sc& s) const {
    obstacle_check(s, 2 * max_radius(s), "the obstacle and its image across y must stay apart");
    PeriodicBoxDomain{}.check(s);
  }
  template <class Sc>
  Domain build(Domain d, const Sc& s) const { return d.periodic_in_y().with_obstacle(obstacle_shape(s)); }
  template <class Sc>
  void backstops(ForceParams& fp, const Sc&) const {
    fp.boundary.walls.kb = 0.0;
    fp.boundary.obstacle.kb = obstacle_backstop();
  }
  template <class Sc>
  double packing_margin(const Sc&) const { return obstacle_margin(); }
  template <class Sc>
  void append_fixed(const Domain& d, const Sc&, Particles& p) const { d.append_obstacle_bubbles(p, bubble_radius); }
};

}  // namespace foamjam
