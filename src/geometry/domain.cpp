#include "foamjam/geometry/domain.hpp"

#include <algorithm>
#include <cmath>

#include "foamjam/core/format.hpp"

namespace foamjam {

namespace {

// The id after the largest in p (0 when empty): appended bubbles' first.
std::uint32_t first_free_id(const Particles& p) {
  std::uint32_t next = 0;
  for (auto v : p.id) next = std::max(next, v + 1);
  return next;
}

}  // namespace

std::string Domain::escape_reason(double y) const {
  return "it escaped the channel (y = " + fmt_num(y, 6) + ", walls at 0 and " + fmt_num(Ly, 6) + ")";
}

BoxLabel Domain::label() const {
  BoxLabel b;
  b.Lx = Lx;
  b.Ly = Ly;
  b.periodic_y = periodic_y;
  if (periodic_y && lees_edwards) {
    b.lees_edwards_rate = le_rate;
    b.walls = "none: periodic in x and y, with Lees-Edwards boundaries across y (simple shear at rate " +
              fmt_num(le_rate, 6) + " /tau: the copy of the box above is shifted along x by the offset le_rate Ly t mod Lx "
              "and moves at le_rate Ly = " + fmt_num(le_U, 6) + " <R>/tau along x)";
  } else if (periodic_y) {
    b.walls = "none: periodic in x and y";
  } else {
    b.walls = wall_rows ? "y = 0 and y = Ly are lined with rows of fixed bubbles (see fixed)"
                        : "none lined with bubbles; the fixed bubbles are the scene's own (see fixed); "
                          "a mobile centre must stay in 0 < y < Ly";
  }
  if (wall_rows && wall_speed != 0) {
    b.wall_speed = wall_speed;
    b.walls += ", moving along x: the bottom row at " + fmt_num(-0.5 * wall_speed, 6) + " and the top row at " +
               fmt_num(0.5 * wall_speed, 6) + " <R>/tau (plane Couette, U = " + fmt_num(wall_speed, 6) + ")";
  }
  if (has_constriction && constriction.angle > 0) {
    const Constriction& c = constriction;
    b.walls += "; a hopper: both walls converge at " + fmt_num(c.angle, 6) + " degrees to the axis over x in [" +
               fmt_num(c.xa, 6) + ", " + fmt_num(c.xa + c.taper, 6) + "] to an exit of width " + fmt_num(Ly - 2 * c.depth, 6) +
               " <R> between the rows' centre lines, " + fmt_num(c.xb - c.xa - c.taper, 6) + " <R> long, and open again at x = " +
               fmt_num(c.xb, 6) + "; the flow re-enters the hopper's top through the periodic boundary (recycling)";
  } else if (has_constriction) {
    const Constriction& c = constriction;
    b.walls += "; both walls step in by " + fmt_num(c.depth, 6) + " <R> over x in [" + fmt_num(c.xa, 6) + ", " +
               fmt_num(c.xb, 6) + "] (tapers " + fmt_num(c.taper, 6) + " <R> long), leaving a gap of " +
               fmt_num(Ly - 2 * c.depth, 6) + " <R> between the rows' centre lines";
  }
  if (has_obstacle)
    b.walls += "; an obstacle: a ring of fixed bubbles on the circle of radius " + fmt_num(obstacle.R, 6) +
               " <R> about (" + fmt_num(obstacle.x, 6) + ", " + fmt_num(obstacle.y, 6) + ")";
  return b;
}

Domain Domain::with_constriction(double xa, double xb, double taper, double taper_out, double width_ratio) const {
  Domain d = *this;
  d.has_constriction = true;
  Constriction& c = d.constriction;
  c.xa = xa; c.xb = xb; c.taper = taper; c.taper_out = taper_out; c.depth = 0.5 * (1.0 - width_ratio) * Ly;
  c.xm = 0.5 * (xa + xb);
  c.seg[0] = WallSeg::from(xb, 0.0, xa + Lx, 0.0);
  c.seg[1] = WallSeg::from(xa, 0.0, xa + taper, c.depth);
  c.seg[2] = WallSeg::from(xa + taper, c.depth, xb - taper_out, c.depth);
  c.seg[3] = WallSeg::from(xb - taper_out, c.depth, xb, 0.0);
  return d;
}

double Domain::wall_profile(double x) const {
  if (!has_constriction) return 0.0;
  const Constriction& c = constriction;
  const double u = wrap_x(x);
  if (u <= c.xa || u >= c.xb) return 0.0;
  if (c.taper > 0 && u < c.xa + c.taper) return c.depth * (u - c.xa) / c.taper;
  if (c.taper_out > 0 && u > c.xb - c.taper_out) return c.depth * (c.xb - u) / c.taper_out;
  return c.depth;
}

void Domain::append_wall_bubbles(Particles& p, double r) const {
  if (has_constriction) {
    const Constriction& c = constriction;
    double len[4], total = 0;
    for (int k = 0; k < 4; ++k) total += len[k] = c.seg[k].length();
    const std::size_t nw = std::max<std::size_t>(1, std::size_t(std::ceil(total / (2 * r) - 1e-12)));
    const double spacing = total / double(nw);
    std::uint32_t next_id = first_free_id(p);
    const std::size_t n0 = p.size();
    p.resize(n0 + 2 * nw);
    for (std::size_t k = 0; k < nw; ++k) {
      // Arc length (k + 1/2) spacing along seg[0], seg[1], ...
      double a = (double(k) + 0.5) * spacing;
      int g = 0;
      while (g < 3 && a > len[g]) a -= len[g++];
      const WallSeg& sgm = c.seg[g];
      const double t = std::min(1.0, a / len[g]);
      const double x = wrap_x(sgm.ax + t * sgm.ex), y = sgm.ay + t * sgm.ey;
      for (std::size_t row = 0; row < 2; ++row) {
        const std::size_t i = n0 + row * nw + k;
        p.x[i] = x;
        p.y[i] = row == 0 ? y : Ly - y;
        p.radius[i] = r;
        p.vx[i] = p.vy[i] = p.fx[i] = p.fy[i] = 0;
      }
    }
    for (std::size_t i = n0; i < p.size(); ++i) p.id[i] = next_id++;
    return;
  }
  const std::size_t nw = std::max<std::size_t>(1, std::size_t(std::ceil(Lx / (2 * r) - 1e-12)));
  const double spacing = Lx / double(nw);
  std::uint32_t next_id = first_free_id(p);
  const std::size_t n0 = p.size();
  p.resize(n0 + 2 * nw);
  for (std::size_t row = 0; row < 2; ++row) {
    for (std::size_t k = 0; k < nw; ++k) {
      const std::size_t i = n0 + row * nw + k;
      p.x[i] = (double(k) + 0.5) * spacing;
      p.y[i] = row == 0 ? wall_lo() : wall_hi();
      p.radius[i] = r;
      p.vx[i] = wall_velocity(p.y[i]);
      p.vy[i] = p.fx[i] = p.fy[i] = 0;
      p.id[i] = next_id++;
    }
  }
}

void Domain::append_obstacle_bubbles(Particles& p, double r) const {
  const std::size_t n = std::max<std::size_t>(3, std::size_t(std::ceil(M_PI * obstacle.R / r - 1e-12)));
  std::uint32_t next_id = first_free_id(p);
  const std::size_t n0 = p.size();
  p.resize(n0 + n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = n0 + k;
    const double a = 2 * M_PI * double(k) / double(n);
    p.x[i] = wrap_x(obstacle.x + obstacle.R * std::cos(a));
    p.y[i] = obstacle.y + obstacle.R * std::sin(a);
    p.radius[i] = r;
    p.vx[i] = p.vy[i] = p.fx[i] = p.fy[i] = 0;
    p.id[i] = next_id++;
  }
}

}  // namespace foamjam
