#pragma once
// The boundary forces: each boundary's backstop, a push on the mobile
// bubbles that reach it, one struct each. The force start values, the
// integrators' update loops, the stability bounds and the reaction sums
// fold over BoundaryForces::all(), as they fold over the one-body terms
// (terms.hpp), so none of them names a boundary. A boundary declares
//   kBit       its bit in the force start's extras (ForceStart::extras),
//              so a loop compiles its push in only when it acts; 0: always
//              compiled in, behind a uniform test on kb (the walls');
//   kPerChunk  pushed per chunk of bubbles that near() flags, in a SIMD
//              loop of its own, instead of per bubble;
//   kb         its stiffness [F0], 0 when off (the domain kind sets it:
//              DomainSpec::backstops);
//   push       its push added to a bubble's start values;
//   stiffness  its bound on |dF/dx| for one bubble (System::local_rates);
//   react      its push added to the reaction sums (BackstopForce), where
//              the force its boundary takes is booked.
// The shapes' distances are the domain's (geometry/domain.hpp).
#include <cstddef>
#include <tuple>
#include <utility>

#include "foamjam/geometry/domain.hpp"

namespace foamjam {

#define FOAMJAM_BOUNDARY_LANE __attribute__((always_inline)) inline

// The total push of the backstops on the mobile bubbles: along y from the
// straight walls and along x and y from the constriction's walls (wall_*),
// and from the obstacle (obstacle_*). The boundaries take its negative.
struct BackstopForce {
  double wall_fx = 0, wall_fy = 0, obstacle_fx = 0, obstacle_fy = 0;
};

// The straight walls': a mobile bubble whose disc crosses a wall row's
// centre line (y < R above the bottom one, or y > Ly - R) is pushed back
// by kb (R - y) / R (the mirror of the bubble-bubble law, kb times
// stiffer); exactly 0 for every other bubble, and when kb = 0. It sets fy.
struct WallBackstop {
  static constexpr unsigned kBit = 0;
  static constexpr bool kPerChunk = false;
  double kb = 0;
  bool on() const { return kb > 0; }
  FOAMJAM_BOUNDARY_LANE double fy(const Domain& box, double y, double r) const {
    if (kb == 0) return 0.0;
    const double lo = r - (y - box.wall_lo()), hi = y - (box.wall_hi() - r);
    return lo > 0 ? kb * lo / r : (hi > 0 ? -kb * hi / r : 0.0);
  }
  double stiffness(double r) const { return kb / r; }
  void react(const Domain& box, double, double y, double r, BackstopForce& s) const { s.wall_fy += fy(box, y, r); }
};

// The obstacle's: kb / R along the radius (Domain::obstacle_push).
// What a backstop about a curved boundary (a circle, a polyline) has of
// its own beyond its shape: its stiffness and the bound kb / R along the
// normal plus the tangential part |F|/d <= kb / R (Gershgorin, as for a
// pair).
struct CurvedBackstop {
  double kb = 0;
  bool on() const { return kb > 0; }
  double stiffness(double r) const { return 2 * kb / r; }
};

struct ObstacleBackstop : CurvedBackstop {
  static constexpr unsigned kBit = 2;
  static constexpr bool kPerChunk = false;
  FOAMJAM_BOUNDARY_LANE void push(const Domain& box, double x, double y, double r, double& fx, double& fy) const {
    box.obstacle_push(x, y, r, kb, fx, fy);
  }
  void react(const Domain& box, double x, double y, double r, BackstopForce& s) const {
    box.obstacle_push(x, y, r, kb, s.obstacle_fx, s.obstacle_fy);
  }
};

// The constriction's walls' (in place of the straight walls'): the same
// law about each wall's polyline (Domain::constriction_push). Only a chunk
// with a bubble near a bump or a wall (Domain::near_constriction) computes
// it: elsewhere it is exactly +-0, and the start values it would be added
// to are never -0 (they start from +0 or F_p, and x + y is -0 only when
// both are), so skipping it changes no bit.
struct ConstrictionBackstop : CurvedBackstop {
  static constexpr unsigned kBit = 4;
  static constexpr bool kPerChunk = true;
  FOAMJAM_BOUNDARY_LANE bool near(const Domain& box, double x, double y, double r) const {
    return box.near_constriction(x, y, r);
  }
  FOAMJAM_BOUNDARY_LANE void push(const Domain& box, double x, double y, double r, double& fx, double& fy) const {
    box.constriction_push(x, y, r, kb, fx, fy);
  }
  void react(const Domain& box, double x, double y, double r, BackstopForce& s) const {
    box.constriction_push(x, y, r, kb, s.wall_fx, s.wall_fy);
  }
};

// The list, in the order their pushes are added. An obstacle and a
// constriction never come together (the scene refuses it).
struct BoundaryForces {
  WallBackstop walls;
  ObstacleBackstop obstacle;
  ConstrictionBackstop constriction;
  auto all() const { return std::tie(walls, obstacle, constriction); }
  static constexpr std::size_t kCount = 3;
  bool any_on() const {
    return std::apply([](const auto&... b) { return (b.on() || ...); }, all());
  }
  // The extras bits of the boundaries that act.
  unsigned bits() const {
    return std::apply([](const auto&... b) { return ((b.on() ? b.kBit : 0u) | ... | 0u); }, all());
  }
  // The bits of the boundaries pushed per chunk.
  static constexpr unsigned kChunkBits = ConstrictionBackstop::kBit;
  // Adds the pushes of the boundaries in E to one bubble's start values
  // (a loop that pushes the per-chunk ones itself leaves their bits out of
  // E); inlined always, for the SIMD update loops.
  template <unsigned E>
  FOAMJAM_BOUNDARY_LANE void push(const Domain& box, double x, double y, double r, double& fx, double& fy) const {
    push_each<E>(box, x, y, r, fx, fy, std::make_index_sequence<kCount>{});
  }
  // f(b) for each boundary with kBit != 0.
  template <class F>
  void for_each_bit(F&& f) const {
    std::apply([&](const auto&... b) { ((b.kBit != 0 ? f(b) : void()), ...); }, all());
  }

 private:
  template <unsigned E, std::size_t... K>
  FOAMJAM_BOUNDARY_LANE void push_each(const Domain& box, double x, double y, double r, double& fx, double& fy,
                                       std::index_sequence<K...>) const {
    (push_one<E>(std::get<K>(all()), box, x, y, r, fx, fy), ...);
  }
  template <unsigned E, class B>
  FOAMJAM_BOUNDARY_LANE static void push_one(const B& b, const Domain& box, double x, double y, double r, double& fx,
                                             double& fy) {
    if constexpr (B::kBit != 0 && (E & B::kBit) != 0) b.push(box, x, y, r, fx, fy);
  }
};

}  // namespace foamjam
