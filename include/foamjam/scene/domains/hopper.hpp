#pragma once
// A hopper draining under the body force (docs/geometries.md): the
// channel's two walls converge at `angle` degrees to the axis, down to an
// exit of width `exit_width` between the rows' centre lines, which runs
// straight for `exit_length` and ends at x Lx, where the walls step back
// out to the full width. The body drive along +x is the gravity; the
// flow leaves the exit into the wide part and, through the periodic
// boundary in x, re-enters the hopper's top (the recycling hopper), or
// past the outlet line leaves (a sink) or is put back at the top
// (reinsert): Domain::outlet, applied by System::apply_outlet. The
// walls are the constriction's polylines (Constriction, taper_out 0), so
// their rows of fixed bubbles and their backstop are the constriction's.
// A domain kind (scene/domain_kinds.hpp), registered in DomainKinds
// (scene/domain_spec.hpp).
#include <cmath>
#include <optional>
#include <string>

#include "foamjam/scene/domain_kinds.hpp"

namespace foamjam {

struct HopperDomain : DomainKindBase {
  static constexpr const char* key = "hopper";
  static constexpr const char* doc =
      "a hopper: the walls converge at an angle to an exit and open again past it; the body drive is gravity and the "
      "flow re-enters the top through the periodic boundary (generated geometry only)";
  double x = 0.7;            // the exit's end along the channel, a fraction of Lx
  double exit_width = 6.0;   // w: the gap between the rows' centre lines at the exit [<R>]
  double angle = 30.0;       // each wall's angle to the axis [degrees]
  double exit_length = 2.0;  // the exit's straight part [<R>]
  std::string outlet = "periodic";  // what becomes of a bubble past the outlet line (geometry/domain.hpp Outlet)
  double outlet_distance = 2.0;     // the outlet line's distance past the exit's end [<R>]
  long outlet_every = 10;           // steps between checks of the outlet line
  FOAMJAM_FIELDS(HopperDomain,
      {"x", &S::x, "Lx", Range::of(0, 1, "()"), {}, "where the exit ends and the walls open again, a fraction of Lx"},
      {"exit_width", &S::exit_width, "<R>", Range::of(0, 1e6, "()"), {}, "w: the gap between the wall rows' centre lines at the exit (w/d = exit_width/2 mean bubble diameters less the rows' radius)"},
      {"angle", &S::angle, "degrees", Range::of(0, 90, "()"), {}, "each wall's angle to the axis (the flow direction +x) in the funnel"},
      {"exit_length", &S::exit_length, "<R>", Range::of(0, 1e6, "()"), {}, "length of the exit's straight part"},
      {"outlet", &S::outlet, "", {}, {"periodic", "sink", "reinsert"}, "what becomes of a bubble whose centre passes the outlet line: \"periodic\": it flows on through the periodic boundary into the hopper's top (the recycling hopper); \"sink\": it leaves the simulation (the hopper drains; its exit time, id and radius recorded); \"reinsert\": it leaves into a queue and is placed back at rest at a random spot of the hopper's top, upstream of the funnel, where it overlaps no bubble (d >= R_i + R_j), as soon as one is found (20 random draws per check; it waits while the top is full). With sink and reinsert, the bubbles packed downstream of the exit at the start leave (or queue) at the first check, unrecorded"},
      {"outlet_distance", &S::outlet_distance, "<R>", Range::at_least(0), {}, "the outlet line lies this far past the exit's end; a bubble's exit is recorded when its centre passes it, once per passage (it counts again only after re-entering the hopper's top, upstream of the funnel)"},
      {"outlet_every", &S::outlet_every, "steps", Range::at_least(1), {}, "steps between checks of the outlet line (a sink or reinsert outlet acts at these steps only)"})
  static constexpr double kDeg = M_PI / 180.0;
  // The funnel's length along x, for a gap Ly.
  double funnel(double Ly) const { return 0.5 * (Ly - exit_width) / std::tan(angle * kDeg); }
  // One wall's blocked area for a gap Ly: the funnel's triangle and the exit's rectangle.
  double bump(double Ly) const {
    const double depth = 0.5 * (Ly - exit_width);
    return depth * exit_length + 0.5 * depth * funnel(Ly);
  }
  template <class Sc>
  std::pair<double, double> blocked(const Sc& s) const {
    return s.geometry.Ly > 0 ? std::pair<double, double>{2 * bump(s.geometry.Ly), 0.0} : std::pair<double, double>{0.0, 0.0};
  }
  // aspect Ly^2 - 2 bump(Ly) = gas/phi, a quadratic in Ly: (aspect - c) Ly^2
  // + (2 c w - l) Ly + (l w - c w^2 - gas/phi) = 0, c = 1/(4 tan angle).
  template <class Sc>
  std::optional<std::pair<double, double>> box_for(const Sc&, double gas, double phi, double aspect) const {
    using domain_detail::num;
    const double c = 0.25 / std::tan(angle * kDeg), w = exit_width, l = exit_length;
    const double a = aspect - c, b = 2 * c * w - l, cc = l * w - c * w * w - gas / phi;
    if (!(a > 0))
      throw InputError("domain.angle", num(angle),
                       "the funnel would be longer than the box: geometry.aspect must exceed 1/(4 tan angle) = " + num(c));
    const double Ly = (-b + std::sqrt(b * b - 4 * a * cc)) / (2 * a);
    return std::pair<double, double>{aspect * Ly, Ly};
  }
  template <class Sc>
  void check(const Sc& s) const {
    using domain_detail::num;
    shaped_walls_check(s, "hopper");
    if (s.drive.on && !(s.drive.mode == "body"))
      throw InputError("forces.drive.mode", "\"" + s.drive.mode.str() + "\"",
                       "a hopper drains under gravity: the body drive, \"body\" (or no drive: a static hopper)");
    const double Lx = s.geometry.Lx, Ly = s.geometry.Ly, w = exit_width;
    if (!(w < Ly))
      throw InputError("domain.exit_width", num(w), "the exit must be narrower than the hopper: exit_width < Ly = " + num(Ly));
    if (!(w > 2 * s.walls.radius + 2.0))
      throw InputError("domain.exit_width", num(w),
                       "the exit must hold the walls' rows and one bubble: exit_width > 2 walls.radius + 2 <R> = " +
                           num(2 * s.walls.radius + 2.0));
    const double xb = x * Lx, xa = xb - exit_length - funnel(Ly);
    if (!(xa > 0))
      throw InputError("domain", "x = " + num(x) + ", angle = " + num(angle) + ", exit_length = " + num(exit_length),
                       "the funnel, (Ly - exit_width) / (2 tan angle) = " + num(funnel(Ly)) + " <R> long, and the exit must fit upstream of x Lx = " +
                           num(xb) + " (they start at x = " + num(xa) + "): raise x or angle, or lengthen the box");
    if (!((1 - x) * Lx >= 8.0))
      throw InputError("domain.x", num(x), "the open part past the exit, (1 - x) Lx = " + num((1 - x) * Lx) + ", must be at least 8 <R>");
    if (outlet != "periodic") {
      // Removed or moved before they reach the box's end, the bubbles past
      // the line never wrap into the hopper's top.
      if (!(xb + outlet_distance <= Lx - 4.0))
        throw InputError("domain.outlet_distance", num(outlet_distance),
                         "a \"" + outlet + "\" outlet's line must lie at least 4 <R> before the box's end: outlet_distance <= (1 - x) Lx - 4 = " +
                             num((1 - x) * Lx - 4.0));
      // What follows each bubble for the whole run cannot follow one that leaves or jumps.
      auto refuse = [&](bool given, const char* field) {
        if (given)
          throw InputError(field, "given with domain.outlet \"" + outlet + "\"",
                           "it follows every bubble for the whole run, and a " + outlet + " outlet removes or moves bubbles; use domain.outlet \"periodic\"");
      };
      refuse(bool(s.analysis.msd), "analysis.msd");
      refuse(bool(s.analysis.autocorrelation), "analysis.autocorrelation");
      refuse(bool(s.analysis.neighbour_changes), "analysis.neighbour_changes");
    }
  }
  template <class Sc>
  Domain build(Domain d, const Sc& s) const {
    const double Lx = s.Lx(), Ly = s.Ly();
    const double xb = x * Lx, L = funnel(Ly);
    d = d.with_constriction(xb - exit_length - L, xb, L, 0.0, exit_width / Ly);
    d.constriction.angle = angle;
    // The exits are counted when something asks for them (the outflow) or
    // the outlet acts on the bubbles.
    d.outlet.mode = outlet == "sink" ? OutletMode::sink
                    : outlet == "reinsert" ? OutletMode::reinsert
                    : s.analysis.outflow ? OutletMode::count : OutletMode::none;
    d.outlet.every = outlet_every;
    d.outlet.line = xb + outlet_distance;
    d.outlet.exit = xb;
    d.outlet.top = d.constriction.xa;
    return d;
  }
  template <class Sc>
  void backstops(ForceParams& fp, const Sc& s) const {
    fp.boundary.walls.kb = 0.0;
    fp.boundary.constriction.kb = walls_backstop(s);
  }
  template <class Sc>
  double packing_margin(const Sc& s) const { return s.walls.radius; }
};

}  // namespace foamjam
