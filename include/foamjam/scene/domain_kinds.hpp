#pragma once
// The domain kinds (docs/geometries.md): one struct each, the single owner
// of what the kind is in a scene. A kind declares
//  key, doc      its name in `"domain": {"kind": KEY, ...}` and its docs row;
//  its fields    (FOAMJAM_FIELDS), read from the same `domain` object and
//                applying only when the kind is chosen;
//  kWalled       whether it has wall rows at y = 0 and Ly (a periodic box
//                has none);
//  kFixed        what its fixed bubbles are, as outputs name the force
//                they take ("walls");
//  blocked(s)    the share of the box it blocks, for the sizing from phi
//                (absolute area, fraction of Lx Ly);
//  check(s)      its cross-field checks on the resolved scene;
//  build(d, s)   the runtime shape (geometry/domain.hpp) from the channel d;
//  backstops(fp, s) the stiffness of its boundary's backstops;
//  packing_margin(s), append_fixed(d, s, p) its packing region and fixed
//                bubbles beyond the walls'.
// The methods are templates on the scene (Sc = Scene), so a kind needs
// nothing but this header's includes. DomainSpec (scene/domain_spec.hpp)
// derives from every kind (so a kind's field pointers are DomainSpec's)
// and dispatches on `kind`: the scene, the system and the packing ask the
// DomainSpec, never a kind. A new kind is its struct (here or in a header
// of its own, scene/domains/) and its entry in DomainKinds.
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include "foamjam/core/error.hpp"
#include "foamjam/core/fields.hpp"
#include "foamjam/forces/terms.hpp"
#include "foamjam/geometry/domain.hpp"

namespace foamjam {

namespace domain_detail {
inline std::string num(double v) { return fmt_num(v); }
}  // namespace domain_detail

// Defaults of a kind that adds nothing to the straight channel.
struct DomainKindBase {
  static constexpr bool kWalled = true;
  static constexpr const char* kFixed = "walls";
  template <class Sc>
  std::pair<double, double> blocked(const Sc&) const { return {0.0, 0.0}; }
  // The box (Lx, Ly) whose open area holds gas area `gas` at phi with
  // Lx = aspect Ly, for a kind whose blocked area is not an absolute area
  // plus a share of Lx Ly (a hopper's funnel); none: Domain::sized_for
  // with blocked().
  template <class Sc>
  std::optional<std::pair<double, double>> box_for(const Sc&, double, double, double) const { return std::nullopt; }
  template <class Sc>
  void check(const Sc&) const {}
  template <class Sc>
  Domain build(Domain d, const Sc&) const { return d; }
  template <class Sc>
  void backstops(ForceParams& fp, const Sc& s) const { fp.boundary.walls.kb = walls_backstop(s); }
  // The walls' backstop stiffness the scene asks for (walls.backstop), 0 when off.
  template <class Sc>
  static double walls_backstop(const Sc& s) {
    return s.walls.on && s.walls.backstop.value_or(false) ? s.walls.backstop_stiffness : 0.0;
  }
  template <class Sc>
  double packing_margin(const Sc&) const { return 0.0; }
  template <class Sc>
  void append_fixed(const Domain&, const Sc&, Particles&) const {}
  // The checks of a kind whose shape is its walls' (the constriction's and
  // the hopper's polylines): generated geometry, walls on, and no stress
  // analysis, whose wall parts and profiles assume straight walls.
  template <class Sc>
  static void shaped_walls_check(const Sc& s, const std::string& kind) {
    if (s.bubbles)
      throw InputError("domain.kind", "\"" + kind + "\" with box + bubbles",
                       "a " + kind + " is generated with geometry; with explicit bubbles list its wall bubbles as fixed ones");
    if (!s.walls.on) throw InputError("walls", "false", "a " + kind + " is a shape of the walls: turn walls on");
    if (s.analysis.stress)
      throw InputError("analysis.stress", "given with a " + kind,
                       "the stress's wall parts and profiles assume straight walls; drop it or the " + kind);
  }
};

// The paper's channel: periodic in x, rows of fixed bubbles at y = 0, Ly.
struct ChannelDomain : DomainKindBase {
  static constexpr const char* key = "channel";
  static constexpr const char* doc = "the paper's channel: periodic in x, walls of fixed bubbles at y = 0 and Ly";
  FOAMJAM_FIELDS(ChannelDomain)
};

// Bulk foam: periodic in x and y, no walls.
struct PeriodicBoxDomain : DomainKindBase {
  static constexpr const char* key = "periodic_box";
  static constexpr const char* doc = "periodic in x and y, no walls (bulk foam; the centreline and velocity_profile analyses are refused)";
  static constexpr bool kWalled = false;
  static constexpr const char* kFixed = "fixed bubbles";
  FOAMJAM_FIELDS(PeriodicBoxDomain)
  template <class Sc>
  void check(const Sc& s) const {
    if (s.analysis.centreline)
      throw InputError("analysis.centreline", "given in a periodic box",
                       "the centreline is a channel's line y = Ly/2 between its walls; a periodic box has none (use flux or autocorrelation)");
    if (s.analysis.velocity_profile)
      throw InputError("analysis.velocity_profile", "given in a periodic box",
                       "the profile across a channel and its plug fit need walls; a periodic box has none (use flux or stress)");
  }
  template <class Sc>
  Domain build(Domain d, const Sc&) const { return d.periodic_in_y(); }
  template <class Sc>
  void backstops(ForceParams& fp, const Sc&) const { fp.boundary.walls.kb = 0.0; }
};

// A circular obstacle's parameters, fields and behaviour, for every kind
// that has one (the channel's, the periodic array's). Tag is the kind, so
// that each kind's copy is its own base of DomainSpec.
template <class Tag>
struct ObstacleParams {
  double x = 0.5, y = 0.5;  // centre, as fractions of Lx and Ly
  double radius = 5.0;      // of the ring's centre line [<R>]
  double bubble_radius = 1.0;
  bool backstop = true;
  double backstop_stiffness = 10.0;
  template <class S>
  static Fields<S> obstacle_fields() {
    using P = ObstacleParams;
    return {
        {"x", &P::x, "Lx", Range::of(0, 1, "[)"), {}, "the obstacle's centre along x, a fraction of Lx"},
        {"y", &P::y, "Ly", Range::of(0, 1, "()"), {}, "the obstacle's centre along y, a fraction of Ly (0.5: centred)"},
        {"radius", &P::radius, "<R>", Range::of(0, 1e6, "()"), {}, "radius of the circle the obstacle's bubbles are centred on; the disc it bounds is not counted in phi's area"},
        {"bubble_radius", &P::bubble_radius, "<R>", Range::of(0, 1e3, "()"), {}, "radius of the obstacle's fixed bubbles; ceil(pi radius / bubble_radius) of them, evenly spaced (touching or overlapping, never a gap)"},
        {"backstop", &P::backstop, "", {}, {}, "push a mobile bubble whose disc crosses the circle back out by backstop_stiffness (radius + R - d)/R, so none leaks into the obstacle (docs/model-choices.md)"},
        {"backstop_stiffness", &P::backstop_stiffness, "F0", Range::of(0, 1e4, "()"), {}, "kb of the obstacle's backstop"}};
  }
  // Its disc is not open area (Domain::open_area).
  std::pair<double, double> obstacle_blocked() const { return {Obstacle{0, 0, radius}.area(), 0.0}; }
  // Generated geometry only, inside the box across y with `clearance`
  // to spare beyond its bubbles, shorter than the box along x.
  template <class Sc>
  void obstacle_check(const Sc& s, double clearance, const char* what) const {
    using domain_detail::num;
    if (s.bubbles)
      throw InputError("domain.kind", std::string("\"") + Tag::key + "\" with box + bubbles",
                       "an obstacle is generated with geometry; with explicit bubbles list its bubbles as fixed ones");
    const double Ly = s.geometry.Ly, Lx = s.geometry.Lx, reach = radius + bubble_radius + clearance;
    const double cy = y * Ly;
    if (!(cy - reach > 0 && cy + reach < Ly))
      throw InputError("domain", "y = " + num(y) + ", radius = " + num(radius) + ", bubble_radius = " + num(bubble_radius),
                       std::string(what) + ": 0 < y Ly - (radius + bubble_radius" + (clearance > 0 ? " + " + num(clearance) : "") +
                           ") and y Ly + radius + bubble_radius" + (clearance > 0 ? " + " + num(clearance) : "") +
                           " < Ly = " + num(Ly) + " (here " + num(cy - reach) + " and " + num(cy + reach) + ")");
    if (!(2 * (radius + bubble_radius) < Lx))
      throw InputError("domain.radius", num(radius),
                       "the obstacle must be shorter than the box: 2 (radius + bubble_radius) < Lx = " + num(Lx));
  }
  template <class Sc>
  Obstacle obstacle_shape(const Sc& s) const { return Obstacle{x * s.Lx(), y * s.Ly(), radius}; }
  double obstacle_backstop() const { return backstop ? backstop_stiffness : 0.0; }
  // The lattice sites within 1 <R> of its bubbles' circle stay free.
  double obstacle_margin() const { return bubble_radius + 1.0; }
};

// A circular obstacle in the channel: a ring of fixed bubbles with a
// backstop, the packing generated around it.
struct ObstacleDomain : DomainKindBase, ObstacleParams<ObstacleDomain> {
  static constexpr const char* key = "obstacle";
  static constexpr const char* doc = "the channel with a circular obstacle of fixed bubbles (generated geometry only)";
  static constexpr const char* kFixed = "walls and obstacle";
  static const Fields<ObstacleDomain>& fields() {
    static const Fields<ObstacleDomain> f = obstacle_fields<ObstacleDomain>();
    return f;
  }
  template <class Sc>
  std::pair<double, double> blocked(const Sc&) const { return obstacle_blocked(); }
  template <class Sc>
  void check(const Sc& s) const { obstacle_check(s, 0.0, "the obstacle must lie inside the channel"); }
  template <class Sc>
  Domain build(Domain d, const Sc& s) const { return d.with_obstacle(obstacle_shape(s)); }
  template <class Sc>
  void backstops(ForceParams& fp, const Sc& s) const {
    DomainKindBase::backstops(fp, s);
    fp.boundary.obstacle.kb = obstacle_backstop();
  }
  template <class Sc>
  double packing_margin(const Sc&) const { return obstacle_margin(); }
  template <class Sc>
  void append_fixed(const Domain& d, const Sc&, Particles& p) const { d.append_obstacle_bubbles(p, bubble_radius); }
};

// A symmetric constriction: both walls step in so that the gap narrows to
// width_ratio Ly over a length of the channel, with tapered or sharp
// ends; the walls' rows follow it.
struct ConstrictionDomain : DomainKindBase {
  static constexpr const char* key = "constriction";
  static constexpr const char* doc = "the channel with a symmetric constriction of both walls, their rows following it (generated geometry only)";
  double x = 0.5;            // centre along the channel, a fraction of Lx
  double width_ratio = 0.5;  // w_c / Ly
  double length = 0.3;       // of the narrowed part with its tapers, a fraction of Lx
  double taper = 0.0;        // of each end's ramp, a fraction of Lx (0: sharp)
  FOAMJAM_FIELDS(ConstrictionDomain,
      {"x", &S::x, "Lx", Range::of(0, 1, "()"), {}, "centre of the constriction along the channel, a fraction of Lx"},
      {"width_ratio", &S::width_ratio, "", Range::of(0, 1, "()"), {}, "w_c / Ly: the gap between the walls' centre lines in the constriction over the channel's"},
      {"length", &S::length, "Lx", Range::of(0, 1, "()"), {}, "length of the narrowed part, its tapers included, a fraction of Lx"},
      {"taper", &S::taper, "Lx", Range::of(0, 0.5, "[]"), {}, "length of each end's linear ramp, a fraction of Lx (0: sharp steps; at most length/2: the converging-diverging channel)"})
  // Its bumps: 2 depth (L - taper) = (1 - ratio)(length - taper) Lx Ly. The
  // checks the sizing needs come first.
  template <class Sc>
  std::pair<double, double> blocked(const Sc&) const {
    using domain_detail::num;
    if (!(2 * taper <= length))
      throw InputError("domain.taper", num(taper),
                       "two tapers must fit in the constriction: expected taper <= length / 2 = " + num(0.5 * length));
    if (!(x - 0.5 * length > 0 && x + 0.5 * length < 1))
      throw InputError("domain", "x = " + num(x) + ", length = " + num(length),
                       "the constriction must lie inside the periodic length: 0 < x - length/2 and x + length/2 < 1");
    return {0.0, (1 - width_ratio) * (length - taper)};
  }
  template <class Sc>
  void check(const Sc& s) const {
    using domain_detail::num;
    shaped_walls_check(s, "constriction");
    // The straight part must keep the two ends of the constriction apart
    // across the periodic boundary (Domain::wall_x: a bubble near one end
    // never sees the other's image within reach).
    const double flat = (1 - length) * s.geometry.Lx;
    if (!(flat >= 8.0))
      throw InputError("domain.length", num(length), "the straight part (1 - length) Lx = " + num(flat) + " must be at least 8 <R>");
    // The narrowed gap must hold the walls' bubbles and a mobile one.
    const double wc = width_ratio * s.geometry.Ly;
    if (!(wc > 2 * s.walls.radius + 2.0))
      throw InputError("domain.width_ratio", num(width_ratio),
                       "the gap w_c = width_ratio Ly = " + num(wc) + " must exceed 2 walls.radius + 2 <R> = " +
                           num(2 * s.walls.radius + 2.0) + " (room for the rows and one bubble)");
  }
  template <class Sc>
  Domain build(Domain d, const Sc& s) const {
    const double Lx = s.Lx();
    return d.with_constriction((x - 0.5 * length) * Lx, (x + 0.5 * length) * Lx, taper * Lx, taper * Lx, width_ratio);
  }
  // The walls' backstop acts about each wall's polyline, in place of the
  // straight walls'.
  template <class Sc>
  void backstops(ForceParams& fp, const Sc& s) const {
    fp.boundary.walls.kb = 0.0;
    fp.boundary.constriction.kb = walls_backstop(s);
  }
  // The lattice sites inside its bumps or within walls.radius of them stay free.
  template <class Sc>
  double packing_margin(const Sc& s) const { return s.walls.radius; }
};

// Plane Couette: the straight channel whose wall rows move along x.
struct CouetteDomain : DomainKindBase {
  static constexpr const char* key = "couette";
  static constexpr const char* doc = "plane Couette: the channel's top row moves at +speed/2 along x, the bottom row at -speed/2 (sheared walls)";
  double speed = 1.0;
  FOAMJAM_FIELDS(CouetteDomain,
      {"speed", &S::speed, "<R>/tau", Range::of(-1e3, 1e3, "[]"), {}, "U: the top row moves at +U/2 along x, the bottom row at -U/2 (the nominal shear rate U/Ly; docs/geometries.md)"})
  template <class Sc>
  void check(const Sc& s) const {
    using domain_detail::num;
    if (!s.walls.on) throw InputError("walls", "false", "sheared walls need walls: turn walls on, or use domain.kind \"channel\"");
    if (s.dynamics.implicit())
      throw InputError("domain.kind", "\"couette\"",
                       "sheared walls need an explicit integrator (dynamics.integrator \"crank_nicolson_pc\" or \"euler\"), not \"" +
                           s.dynamics.integrator.str() + "\"");
  }
  template <class Sc>
  Domain build(Domain d, const Sc&) const {
    d.wall_speed = speed;
    return d;
  }
};

}  // namespace foamjam
