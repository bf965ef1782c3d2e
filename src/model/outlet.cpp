// A hopper's outlet (System::apply_outlet; Domain::outlet): the exits
// through the outlet line and, for a sink or a reinsert outlet, what
// becomes of the bubbles past it.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "foamjam/core/format.hpp"
#include "foamjam/core/rng.hpp"
#include "foamjam/model/system.hpp"

namespace foamjam {

namespace {

// The line's copies lie at k Lx + line in the unwrapped x; a bubble
// crossed one forward between two checks when its copy index grew.
double copy_index(double X, const Domain& d) { return std::floor((X - d.outlet.line) * d.inv_Lx); }

// The bubbles a spot of the top could overlap: wrapped x within R_max
// of [0, top] (the spots' x lie in [r, top - r]).
std::vector<std::uint32_t> near_top(const Particles& p, const Domain& d) {
  double rmax = 0;
  for (double r : p.radius) rmax = std::max(rmax, r);
  std::vector<std::uint32_t> near;
  for (std::size_t j = 0; j < p.size(); ++j) {
    const double s = d.wrap_x(p.x[j]);
    if (s < d.outlet.top + rmax || s > d.Lx - rmax) near.push_back(std::uint32_t(j));
  }
  return near;
}

// A spot of the hopper's top (x in [r, top - r], between the flat walls)
// where a bubble of radius r overlaps no bubble of p: d >= r + R_j for
// every one (every one that could: `near`). Drawn from `seed` and the
// search's count; false after kTries draws (the top is full: the bubble
// waits for the next check).
bool free_spot(const Particles& p, const std::vector<std::uint32_t>& near, const Domain& d, double r, std::uint64_t seed,
               long count, double& x, double& y) {
  constexpr int kTries = 20;
  const double x_lo = r, x_hi = d.outlet.top - r, y_lo = r, y_hi = d.Ly - r;
  if (!(x_hi > x_lo) || !(y_hi > y_lo)) return false;
  Rng rng(seed ^ (0x9e3779b97f4a7c15ULL * std::uint64_t(count + 1)));
  for (int k = 0; k < kTries; ++k) {
    x = x_lo + (x_hi - x_lo) * rng.uniform();
    y = y_lo + (y_hi - y_lo) * rng.uniform();
    bool clear = !d.blocked(x, y, r);
    for (std::size_t q = 0; clear && q < near.size(); ++q) {
      const std::uint32_t j = near[q];
      double dx = x - p.x[j], dy = y - p.y[j];
      d.pair_delta(dx, dy);
      const double s = r + p.radius[j];
      clear = dx * dx + dy * dy >= s * s;
    }
    if (clear) return true;
  }
  return false;
}

// The first check: every bubble's unwrapped x, armed if it can still exit;
// with a sink or reinsert outlet, those downstream of the exit's end
// (never in the hopper) are returned to leave unrecorded.
std::vector<std::size_t> start_log(const Particles& p, const Domain& d, OutletLog& g, bool acts) {
  const Outlet& o = d.outlet;
  std::vector<std::size_t> past;
  std::uint32_t idmax = 0;
  for (std::uint32_t id : p.id) idmax = std::max(idmax, id);
  g.last.assign(std::size_t(idmax) + 1, std::numeric_limits<double>::quiet_NaN());
  g.armed.assign(std::size_t(idmax) + 1, 0);
  for (std::size_t i = 0; i < p.n_mobile; ++i) {
    const double X = p.x[i] + double(p.image_x[i]) * d.Lx, s = d.wrap_x(X);
    const std::uint32_t id = p.id[i];
    g.last[id] = X;
    if (!acts) {
      g.armed[id] = s < o.line;
    } else if (s > o.exit) {
      past.push_back(i);
      ++g.discarded;
    } else {
      g.armed[id] = 1;
    }
  }
  g.started = true;
  return past;
}

// A later check: the armed bubbles that crossed the line since the last
// one are logged (in id order); with a sink or reinsert outlet every
// bubble that crossed is returned to leave.
std::vector<std::size_t> cross_line(const Particles& p, const Domain& d, OutletLog& g, bool acts, double t) {
  std::vector<std::size_t> past, exits;
  for (std::size_t i = 0; i < p.n_mobile; ++i) {
    const std::uint32_t id = p.id[i];
    const double X = p.x[i] + double(p.image_x[i]) * d.Lx, X0 = g.last[id];
    if (d.wrap_x(X) < d.outlet.top) g.armed[id] = 1;
    if (copy_index(X, d) > copy_index(X0, d)) {
      if (g.armed[id]) {
        exits.push_back(i);
        g.armed[id] = 0;
      }
      if (acts) past.push_back(i);
    }
    g.last[id] = X;
  }
  std::sort(exits.begin(), exits.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  for (std::size_t i : exits) {
    g.time.push_back(t);
    g.id.push_back(double(p.id[i]));
    g.radius.push_back(p.radius[i]);
  }
  return past;
}

// The bubbles `past` (ascending id) leave: removed from every per-bubble
// field; a reinsert outlet queues them in that order.
void leave(Particles& p, const Domain& d, OutletLog& g, const std::vector<std::size_t>& past) {
  std::vector<char> gone(p.size(), 0);
  for (std::size_t i : past) {
    gone[i] = 1;
    const std::uint32_t id = p.id[i];
    g.last[id] = std::numeric_limits<double>::quiet_NaN();
    g.armed[id] = 0;
    if (d.outlet.mode == OutletMode::reinsert) {
      const double X = p.x[i] + double(p.image_x[i]) * d.Lx;
      g.queue_id.push_back(double(id));
      g.queue_radius.push_back(p.radius[i]);
      // One period on: the unwrapped x goes on growing, as through the periodic boundary.
      g.queue_image.push_back(std::floor(X * d.inv_Lx) + 1);
      g.queue_image_y.push_back(double(p.image_y[i]));
    }
  }
  p.for_each_field([&](auto& field) {
    std::size_t k = 0;
    for (std::size_t i = 0; i < field.size(); ++i)
      if (!gone[i]) field[k++] = field[i];
    field.resize(k);
  });
  p.n_mobile -= past.size();
}

// Bubble 0 of `one` inserted at index `at` of p, through the one list of
// per-bubble fields (both lists have the same fields in the same order).
void insert_bubble(Particles& p, Particles& one, std::size_t at) {
  std::vector<const void*> src;
  one.for_each_field([&](auto& v) { src.push_back(&v); });
  std::size_t k = 0;
  p.for_each_field([&](auto& v) {
    using V = std::decay_t<decltype(v)>;
    v.insert(v.begin() + std::ptrdiff_t(at), (*static_cast<const V*>(src[k++]))[0]);
  });
}

// The queue placed at rest at free spots of the top, first come first,
// until one finds none (the top is full: the rest wait). Returns how many.
std::size_t place_queued(Particles& p, const Domain& d, OutletLog& g, std::uint64_t seed) {
  std::size_t placed = 0;
  std::vector<std::uint32_t> near = near_top(p, d);
  for (; placed < g.queue_id.size(); ++placed) {
    Particles one;
    one.resize(1);
    if (!free_spot(p, near, d, g.queue_radius[placed], seed, g.draws++, one.x[0], one.y[0])) break;
    const auto id = std::uint32_t(g.queue_id[placed]);
    one.vx[0] = one.vy[0] = one.fx[0] = one.fy[0] = 0;
    one.radius[0] = g.queue_radius[placed];
    one.id[0] = id;
    one.image_x[0] = std::int32_t(g.queue_image[placed]);
    one.image_y[0] = std::int32_t(g.queue_image_y[placed]);
    insert_bubble(p, one, p.n_mobile);  // a mobile bubble again: mobile ones come first
    // The indices at and past it moved up by one; it is near the top itself.
    for (auto& j : near) j += j >= p.n_mobile;
    near.push_back(std::uint32_t(p.n_mobile));
    ++p.n_mobile;
    g.last[id] = one.x[0] + g.queue_image[placed] * d.Lx;
    g.armed[id] = 1;
    ++g.reinserted;
  }
  for (auto* q : {&g.queue_id, &g.queue_radius, &g.queue_image, &g.queue_image_y})
    q->erase(q->begin(), q->begin() + std::ptrdiff_t(placed));
  return placed;
}

}  // namespace

bool System::apply_outlet(double t) {
  OutletLog& g = outlet_;
  const bool acts = domain.outlet.mode == OutletMode::sink || domain.outlet.mode == OutletMode::reinsert;
  std::vector<std::size_t> past = g.started ? cross_line(p, domain, g, acts, t) : start_log(p, domain, g, acts);
  // Those that leave in id order: the queue's order, and so the
  // reinsertions' draws, do not depend on the memory order.
  std::sort(past.begin(), past.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  if (!past.empty()) leave(p, domain, g, past);
  const std::size_t placed = g.queue_id.empty() ? 0 : place_queued(p, domain, g, seed);
  if (past.empty() && placed == 0) return false;
  nl.rebuild(p, domain, ff.params().range, skin);
  compute_forces(false);
  return true;
}

}  // namespace foamjam
