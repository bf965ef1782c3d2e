#pragma once
// The domain: the region the bubbles live in, and the one owner of its
// geometry. The paper's straight channel is periodic in x with length Lx
// and bounded in y by two rows of fixed wall bubbles centred on y = 0 and
// y = Ly; it may carry a circular obstacle, a constriction of both walls,
// or walls that move along x (plane Couette). The periodic box has no
// walls and is periodic in y as well. Everything that depends on the
// shape asks the domain:
//  * the periodic images: wrap_dx / wrap_dy (minimum image of a pair's
//    difference; std::nearbyint is odd-symmetric, so wrap_dx(x_i - x_j) ==
//    -wrap_dx(x_j - x_i) to the bit and Newton's third law holds exactly),
//    wrap_x / wrap_y (a position into the box), and their counted forms
//    that keep the image counters. The pair loop and the neighbour list's
//    candidate search take these as min_image<T>, in double and in float;
//  * containment: escaped(y) for the integrators' fused state checks,
//    escape_reason() for the message;
//  * the walls: the fixed bubbles lining them, the lines the backstop acts
//    at, their velocity;
//  * the area: sized_for(gas area, phi, aspect) gives the box that holds
//    the bubbles at phi, open_area() what phi is counted over (up to the
//    fixed bubbles' centre lines: the walls' half discs, an obstacle's
//    circle and a constriction's bumps are left out; docs/model-choices.md);
//  * the coordinates the analyses use: mid_y() (the centreline) and wrap_x;
//  * what output files say of the box: label() (H5MD boundary, extended
//    XYZ pbc, the walls in words).
// In a channel wrap_dy is the identity and costs nothing: the loops that
// would pay for it (the pair loop's loads, the list's candidate search) are
// compiled in two forms and pick one per call, outside their inner loops.
#include <cmath>
#include <limits>
#include <string>

#include "foamjam/core/box_label.hpp"
#include "foamjam/core/particles.hpp"

namespace foamjam {

// floor(v), bit for bit (checked against std::floor on 1e8 values:
// uniform, half-integers, neighbours of integers and random bit patterns,
// NaN and -0 included), written with nearbyint so that loops using it
// vectorise: GCC 12 leaves a loop with std::floor scalar.
inline double floor_exact(double v) {
  const double r = std::nearbyint(v);
  return r > v ? r - 1.0 : r;
}

// A circular obstacle: centre (x, y) and the radius R of its bubbles'
// centre line.
struct Obstacle {
  double x = 0, y = 0, R = 0;
  double area() const { return M_PI * R * R; }
};

// A straight segment of a wall's centre line: from (ax, ay) along (ex, ey)
// (inv_len2 = 1/|e|^2, (mx, ay + ey/2) its midpoint's x), with the unit
// normal (nx, ny) pointing into the open channel.
struct WallSeg {
  double ax = 0, ay = 0, ex = 1, ey = 0, inv_len2 = 1, mx = 0, nx = 0, ny = 1;
  static WallSeg from(double ax, double ay, double bx, double by) {
    WallSeg g;
    g.ax = ax; g.ay = ay; g.ex = bx - ax; g.ey = by - ay;
    const double l2 = g.ex * g.ex + g.ey * g.ey, l = std::sqrt(l2);
    g.inv_len2 = 1.0 / l2;
    g.mx = ax + 0.5 * g.ex;
    g.nx = -g.ey / l; g.ny = g.ex / l;  // left of the direction of travel (+x): the open side of the bottom wall
    return g;
  }
  double length() const { return std::sqrt(ex * ex + ey * ey); }
};

// A constriction (docs/geometries.md): both walls' centre lines step in
// by `depth` over x in [xa, xb], with linear tapers of length `taper` at
// the upstream end and `taper_out` at the downstream one (0: sharp steps;
// equal: the symmetric constriction; taper_out 0 and `angle` > 0: the
// hopper, whose walls converge at `angle` degrees to the axis). The bottom wall is the polyline
// seg[0..3]: the flat part from xb round the periodic box to xa + Lx, the
// ramp up, the plateau at y = depth, the ramp down; the top wall is its
// mirror image about y = Ly/2.
struct Constriction {
  double xa = 0, xb = 0, taper = 0, taper_out = 0, depth = 0;
  double angle = 0;  // the hopper's wall angle to the axis [degrees]; 0: a constriction
  double xm = 0;  // (xa + xb)/2
  WallSeg seg[4];
  // The area inside one wall's bump (below its polyline, above y = 0).
  double bump_area() const { return depth * ((xb - xa) - 0.5 * (taper + taper_out)); }
};

// A hopper's outlet (docs/geometries.md): what becomes of a bubble whose
// centre passes the outlet line x = line (mod Lx), checked every `every`
// steps by System::apply_outlet. count: it flows on through the periodic
// boundary into the hopper's top (the recycling hopper), its exit only
// recorded; sink: it leaves the simulation; reinsert: it is placed at rest
// at a random spot of the hopper's top (x in [0, top]) where it overlaps
// nothing. none: no outlet (every other domain, and a hopper nothing asks
// the exits of).
enum class OutletMode { none, count, sink, reinsert };
struct Outlet {
  OutletMode mode = OutletMode::none;
  long every = 10;
  double line = 0;  // the outlet line (the exit's end plus domain.outlet_distance) [<R>]
  double exit = 0;  // the exit's end: in a sink or reinsert outlet, a bubble downstream of it at the start is not in the hopper
  double top = 0;   // the hopper's top ends here (the funnel's start); a bubble counts again once it is upstream of it
};

struct Domain {
  double Lx = 1, Ly = 1;
  double inv_Lx = 1, inv_Ly = 1;
  bool periodic_y = false;
  // The band a mobile centre must stay strictly inside: (0, Ly) in a
  // channel, all of the reals in a periodic box.
  double y_lo = 0, y_hi = 1;
  bool has_obstacle = false;
  Obstacle obstacle;
  bool has_constriction = false;
  Constriction constriction;
  // Sheared walls (plane Couette, docs/geometries.md): the top row moves
  // at +wall_speed/2 along x, the bottom row at -wall_speed/2; 0: fixed.
  double wall_speed = 0;
  // A channel whose y-boundaries are lined with rows of fixed bubbles
  // (false: a scene that lists its bubbles without walls).
  bool wall_rows = true;
  // Lees-Edwards (sliding-brick) boundaries of a periodic box in simple
  // shear at rate le_rate (docs/geometries.md): the copy of the box k
  // periods up (y + k Ly) is shifted along x by k le_offset and moves
  // along x at k le_U faster (le_U = le_rate Ly). le_offset in [0, Lx)
  // grows by le_U dt each step (advance_shear). A bubble's (x, y, v_x) is
  // a point of that tiled plane: between sorted list builds a bubble may
  // sit in a copy above or below the box, and every pair difference, pair
  // velocity difference and binned position here takes the copy into
  // account (pair_delta, image_dvx, box_x, wrap_counted).
  bool lees_edwards = false;
  double le_rate = 0, le_U = 0, le_offset = 0;
  Outlet outlet;  // a hopper's; mode none elsewhere
  Domain() = default;
  Domain(double lx, double ly) : Lx(lx), Ly(ly), inv_Lx(1.0 / lx), inv_Ly(1.0 / ly), y_hi(ly) {}
  // The same box periodic in y (no walls).
  Domain periodic_in_y() const {
    Domain d = *this;
    d.periodic_y = true;
    d.wall_rows = false;
    d.y_lo = -std::numeric_limits<double>::infinity();
    d.y_hi = std::numeric_limits<double>::infinity();
    return d;
  }
  // The channel of aspect Lx/Ly whose open area (the box less `blocked`,
  // an obstacle's) holds gas area A (the bubbles' pi sum R^2) at area
  // fraction phi; and the gas area it holds at phi.
  // `blocked_fraction` is a share of Lx Ly blocked as well (a
  // constriction's bumps, which scale with the box).
  static Domain sized_for(double gas_area, double phi, double aspect, double blocked = 0, double blocked_fraction = 0) {
    const double ly = std::sqrt((gas_area / phi + blocked) / (aspect * (1.0 - blocked_fraction)));
    return Domain(aspect * ly, ly);
  }
  double open_area() const {
    return Lx * Ly - (has_obstacle ? obstacle.area() : 0.0) - (has_constriction ? 2.0 * constriction.bump_area() : 0.0);
  }
  double gas_area(double phi) const { return phi * open_area(); }
  // The same channel with a constriction: the gap between the walls'
  // centre lines narrows to width_ratio Ly over [xa, xb] (0 <= xa < xb <
  // Lx, no wrap), with tapers of length `taper` upstream and `taper_out`
  // downstream (taper + taper_out < xb - xa: a plateau of positive length).
  Domain with_constriction(double xa, double xb, double taper, double taper_out, double width_ratio) const;
  Domain with_obstacle(const Obstacle& o) const {
    Domain d = *this;
    d.has_obstacle = true;
    d.obstacle = o;
    return d;
  }

  // Minimum image of a difference d in a period L (inv_L = 1/L), in the
  // precision of the caller.
  template <class T>
  static T min_image(T d, T L, T inv_L) { return d - L * std::nearbyint(d * inv_L); }
  double wrap_dx(double dx) const { return min_image(dx, Lx, inv_Lx); }
  double wrap_x(double x) const { return x - Lx * floor_exact(x * inv_Lx); }
  // The y-difference of a pair: its minimum image in a periodic box, as
  // given in a channel; a position into [0, Ly) in a periodic box.
  double wrap_dy(double dy) const { return periodic_y ? min_image(dy, Ly, inv_Ly) : dy; }
  double wrap_y(double y) const { return periodic_y ? y - Ly * floor_exact(y * inv_Ly) : y; }
  // The minimum image r_i - r_j of the raw difference (dx, dy) = (x_i -
  // x_j, y_i - y_j) of a pair: with Lees-Edwards boundaries, the image k
  // periods up is the nearest in y and its x is shifted by k le_offset;
  // then the nearest along x. For k = 0 (and outside Lees-Edwards) the
  // bits of wrap_dx and wrap_dy. Odd-symmetric like them.
  template <class T>
  static T periods(T dy, T inv_L) { return std::nearbyint(dy * inv_L); }
  void pair_delta(double& dx, double& dy) const {
    if (lees_edwards) {
      const double k = periods(dy, inv_Ly);
      dy -= Ly * k;
      dx -= le_offset * k;
    } else {
      dy = wrap_dy(dy);
    }
    dx = wrap_dx(dx);
  }
  // The velocity along x the partner's image carries relative to the
  // partner, for a pair with raw y-difference dy: k le_U (0 outside
  // Lees-Edwards). The pair's velocity difference is v_i - v_j minus it.
  double image_dvx(double dy) const { return lees_edwards ? le_U * periods(dy, inv_Ly) : 0.0; }
  // x of the bubble's copy inside the box, in [0, Lx): its x shifted back
  // by the offset of the periods its y lies above the box.
  double box_x(double x, double y) const {
    return lees_edwards ? wrap_x(x - le_offset * floor_exact(y * inv_Ly)) : wrap_x(x);
  }
  // The state of a bubble into the box, the periods crossed counted: with
  // Lees-Edwards boundaries a bubble k periods up moves to its copy in the
  // box (y - k Ly, x - k le_offset, v_x - k le_U); then x into [0, Lx).
  // Under Lees-Edwards image_x counts Lx-periods of that shifted x, so x +
  // image_x Lx is not a continuous trajectory (the msd analysis is refused).
  void wrap_counted(double& x, double& y, double& vx, std::int32_t& ix, std::int32_t& iy) const {
    if (lees_edwards) {
      const double k = floor_exact(y * inv_Ly);
      y -= Ly * k;
      x -= le_offset * k;
      vx -= le_U * k;
      iy += std::int32_t(k);
    } else {
      wrap_y_counted(y, iy);
    }
    wrap_x_counted(x, ix);
  }
  // One step of simple shear: the images' offset grows by le_U dt.
  void advance_shear(double dt) {
    le_offset += le_U * dt;
    le_offset -= Lx * floor_exact(le_offset * inv_Lx);
  }
  // The same wraps, counting the periods crossed into image_x / image_y
  // (the bits of x and y are those of wrap_x and wrap_y).
  void wrap_x_counted(double& x, std::int32_t& image) const {
    const double k = floor_exact(x * inv_Lx);
    x = x - Lx * k;
    image += std::int32_t(k);
  }
  void wrap_y_counted(double& y, std::int32_t& image) const {
    const double k = periodic_y ? floor_exact(y * inv_Ly) : 0.0;
    y = periodic_y ? y - Ly * k : y;
    image += std::int32_t(k);
  }

  // A mobile bubble whose centre is not strictly inside has left the
  // domain. Comparisons only, so that the integrators' loops vectorise; a
  // NaN counts as escaped.
  bool escaped(double y) const { return !(y > y_lo) | !(y < y_hi); }
  std::string escape_reason(double y) const;
  // The box as output files describe it (H5MD box, extended XYZ).
  BoxLabel label() const;
  double mid_y() const { return 0.5 * Ly; }
  // The lines the wall rows sit on and the backstop acts at.
  double wall_lo() const { return 0.0; }
  double wall_hi() const { return Ly; }
  // The velocity along x of the wall row at y (y = 0 or Ly).
  // Exactly +0 for fixed walls (not -0: the state's bits stay as they were).
  double wall_velocity(double y) const {
    if (wall_speed == 0) return 0.0;
    return y > mid_y() ? 0.5 * wall_speed : -0.5 * wall_speed;
  }
  // Append the fixed bubbles of radius r lining the walls: each row
  // ceil(Lx/(2 r)) bubbles, evenly spaced (touching or slightly
  // overlapping, never a gap), ids after the largest in p, moving at
  // wall_velocity. With a constriction each row follows its wall's
  // polyline: ceil(S/(2 r)) bubbles evenly spaced in arc length S.
  void append_wall_bubbles(Particles& p, double r) const;

  // The constriction. Height of the bottom wall's centre line at x (the
  // top one is at Ly minus it).
  double wall_profile(double x) const;
  // The nearest point of the bottom wall's polyline to (x, yb) (the top
  // wall: yb = Ly - y, mirrored): q = P - Q, its squared length and the
  // side (q . n >= 0: the open side), over the segments from k0 (0: all;
  // 1: the bump's three). x enters through its images xf (for the flat
  // segment, nearest its midpoint) and xc (nearest the constriction's
  // centre, for the others: they lie within [xa, xb], less than Lx/2 from
  // it), so both walls share two wraps. The segments are visited in the
  // order 0, 2, 1, 3 and the first of equally near ones wins: a point
  // equally near the end of a sharp (vertical) flank and the bump's top
  // takes the top, whose side is the open one (in the order 0, 1, 2, 3 a
  // point a rounding error right of the left corner took the flank's
  // endpoint, on its closed side).
  struct Nearest { double qx, qy, d2, side, nx, ny; };
  struct WallX { double xf, xc; };
  WallX wall_x(double x) const {
    const WallSeg& f = constriction.seg[0];
    const double c = constriction.xm;
    return {wrap_dx(x - f.mx) + f.mx, wrap_dx(x - c) + c};
  }
  __attribute__((always_inline)) Nearest nearest_on_wall(const WallX& wx, double yb, int k0 = 0) const {
    Nearest best{0, 0, std::numeric_limits<double>::infinity(), 0, 0, 1};
    // Unrolled: a loop left here keeps the integrators' loops scalar.
    constexpr int kOrder[4] = {0, 2, 1, 3};
#pragma GCC unroll 4
    for (int j = k0; j < 4; ++j) {
      const int k = kOrder[j];
      const WallSeg& g = constriction.seg[k];
      const double px = (k == 0 ? wx.xf : wx.xc) - g.ax, py = yb - g.ay;
      double t = (px * g.ex + py * g.ey) * g.inv_len2;
      t = t < 0 ? 0.0 : (t > 1 ? 1.0 : t);
      const double qx = px - t * g.ex, qy = py - t * g.ey, d2 = qx * qx + qy * qy;
      const bool closer = d2 < best.d2;
      best.qx = closer ? qx : best.qx; best.qy = closer ? qy : best.qy; best.d2 = closer ? d2 : best.d2;
      best.nx = closer ? g.nx : best.nx; best.ny = closer ? g.ny : best.ny;
    }
    best.side = best.qx * best.nx + best.qy * best.ny;
    return best;
  }
  Nearest nearest_on_wall(double x, double yb, int k0 = 0) const { return nearest_on_wall(wall_x(x), yb, k0); }
  // The constriction's backstop on a mobile bubble of radius r at (x, y),
  // the walls' backstop law about each wall's polyline: with s the signed
  // distance to the nearest point of the polyline (> 0 on the open side),
  // a push kb (r - s)/r along the direction that increases s, for s < r;
  // 0 elsewhere. Branch-free (it runs in the integrators' SIMD loops).
  __attribute__((always_inline)) void constriction_push(double x, double y, double r, double kb, double& fx, double& fy) const {
    const WallX wx = wall_x(x);
#pragma GCC unroll 2
    for (int w = 0; w < 2; ++w) {
      const double sg = w == 0 ? 1.0 : -1.0;
      const Nearest q = nearest_on_wall(wx, w == 0 ? y : Ly - y);
      const double d = std::sqrt(q.d2);
      const bool open = q.side >= 0;
      const double s = open ? d : -d;
      const bool has_dir = d > 0;
      const double inv = has_dir ? (open ? 1.0 : -1.0) / (has_dir ? d : 1.0) : 0.0;
      const double ux = has_dir ? q.qx * inv : q.nx, uy = has_dir ? q.qy * inv : q.ny;
      const double f = s < r ? kb * (r - s) / r : 0.0;
      fx += f * ux;
      fy += sg * f * uy;
    }
  }
  // Whether constriction_push may act on a bubble of radius r at (x, y):
  // false only where it is exactly 0, i.e. where the bubble is at least r
  // from both polylines on their open side: at least r from both flat
  // walls (r <= y <= Ly - r) and either at least r beyond the bump's
  // x-range or at least r clear of its top. The integrators skip the push
  // for SIMD chunks with no such bubble (StartForce); a push of exactly 0
  // leaves a force unchanged, so the bits are those of the push applied to
  // every bubble. Comparisons only; a NaN counts as near.
  __attribute__((always_inline)) bool near_constriction(double x, double y, double r) const {
    const Constriction& c = constriction;
    const double u = std::abs(wrap_dx(x - c.xm));
    const bool clear_flat = (y >= r) & (y <= Ly - r);
    const bool clear_bump = (u >= 0.5 * (c.xb - c.xa) + r) | ((y >= c.depth + r) & (y <= Ly - c.depth - r));
    return !(clear_flat & clear_bump);
  }
  // The obstacle. Distance of (x, y) from its centre (periodic in x).
  double obstacle_distance(double x, double y) const {
    const double dx = wrap_dx(x - obstacle.x), dy = y - obstacle.y;
    return std::sqrt(dx * dx + dy * dy);
  }
  // Whether a point lies within `margin` of the obstacle's centre line or
  // inside it (the packing leaves it free).
  // With a constriction: inside a wall's bump or within `margin` of it.
  bool blocked(double x, double y, double margin) const {
    if (has_constriction) {
      const double b = wall_profile(x);
      if (y < b || y > Ly - b) return true;
      const Nearest lo = nearest_on_wall(x, y, 1), hi = nearest_on_wall(x, Ly - y, 1);
      if (lo.d2 < margin * margin || hi.d2 < margin * margin) return true;
    }
    return has_obstacle && obstacle_distance(x, y) < obstacle.R + margin;
  }
  // A fixed bubble on the obstacle (not a wall bubble).
  bool on_obstacle(double x, double y) const {
    return has_obstacle && std::abs(obstacle_distance(x, y) - obstacle.R) < 1e-6 * (1 + obstacle.R);
  }
  // The obstacle's backstop on a mobile bubble of radius r at (x, y): a
  // disc crossing the centre line (d < R + r) is pushed out along the
  // radius by kb (R + r - d)/r (the walls' backstop law, about a circle);
  // 0 elsewhere. Branch-free (it runs in the integrators' SIMD loops).
  void obstacle_push(double x, double y, double r, double kb, double& fx, double& fy) const {
    const double dx = wrap_dx(x - obstacle.x), dy = y - obstacle.y;
    const double d = std::sqrt(dx * dx + dy * dy);
    const double s = obstacle.R + r - d;
    const double f = ((s > 0) & (d > 0)) ? kb * s / (r * (d > 0 ? d : 1.0)) : 0.0;
    fx += f * dx;
    fy += f * dy;
  }
  // Append the obstacle's fixed bubbles of radius r on its centre line:
  // ceil(pi R / r) bubbles evenly spaced in angle (touching or slightly
  // overlapping, never a gap), ids after the largest in p.
  void append_obstacle_bubbles(Particles& p, double r) const;
};

}  // namespace foamjam
