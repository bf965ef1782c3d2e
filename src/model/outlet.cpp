// A hopper's outlet (System::apply_outlet; Domain::outlet): the exits
// through the outlet line and, for a sink or a reinsert outlet, what
// becomes of the bubbles past it.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "foamjam/core/format.hpp"
#include "foamjam/core/rng.hpp"
#include "foamjam/model/system.hpp"

namespace foamjam {

namespace {

// The line's copies lie at k Lx + line in the unwrapped x; a bubble
// crossed one forward between two checks when its copy index grew.
double copy_index(double X, const Domain& d) { return std::floor((X - d.outlet.line) * d.inv_Lx); }

// A spot of the hopper's top (x in [r, top - r], between the flat walls)
// where a bubble of radius r overlaps no bubble of p: d >= r + R_j for
// every one. Drawn from `seed` and the search's count; false after
// kTries draws (the top is full: the bubble waits for the next check).
bool free_spot(const Particles& p, const Domain& d, double r, std::uint64_t seed, long count, double& x, double& y) {
  constexpr int kTries = 200;
  const double x_lo = r, x_hi = d.outlet.top - r, y_lo = r, y_hi = d.Ly - r;
  if (!(x_hi > x_lo) || !(y_hi > y_lo)) return false;
  Rng rng(seed ^ (0x9e3779b97f4a7c15ULL * std::uint64_t(count + 1)));
  for (int k = 0; k < kTries; ++k) {
    x = x_lo + (x_hi - x_lo) * rng.uniform();
    y = y_lo + (y_hi - y_lo) * rng.uniform();
    bool clear = !d.blocked(x, y, r);
    for (std::size_t j = 0; clear && j < p.size(); ++j) {
      double dx = x - p.x[j], dy = y - p.y[j];
      d.pair_delta(dx, dy);
      const double s = r + p.radius[j];
      clear = dx * dx + dy * dy >= s * s;
    }
    if (clear) return true;
  }
  return false;
}

}  // namespace

bool System::apply_outlet(double t) {
  const Outlet& o = domain.outlet;
  OutletLog& g = outlet_;
  const std::size_t nm = p.n_mobile;
  const bool acts = o.mode == OutletMode::sink || o.mode == OutletMode::reinsert;
  // Mobile bubbles in id order: the log's order and the reinsertions' draws
  // do not depend on the memory order.
  std::vector<std::size_t> order(nm);
  for (std::size_t i = 0; i < nm; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  std::vector<std::size_t> past;  // memory indices past the line, to remove or move
  if (!g.started) {
    std::uint32_t idmax = 0;
    for (std::uint32_t id : p.id) idmax = std::max(idmax, id);
    g.last.assign(std::size_t(idmax) + 1, std::numeric_limits<double>::quiet_NaN());
    g.armed.assign(std::size_t(idmax) + 1, 0);
    for (std::size_t i : order) {
      const double X = p.x[i] + double(p.image_x[i]) * domain.Lx, s = domain.wrap_x(X);
      const std::uint32_t id = p.id[i];
      g.last[id] = X;
      if (!acts) {
        g.armed[id] = s < o.line;
      } else if (s > o.exit) {
        past.push_back(i);  // not in the hopper: it never went through the exit
        ++g.discarded;
      } else {
        g.armed[id] = 1;
      }
    }
    g.started = true;
  } else {
    for (std::size_t i : order) {
      const std::uint32_t id = p.id[i];
      const double X = p.x[i] + double(p.image_x[i]) * domain.Lx, X0 = g.last[id];
      if (domain.wrap_x(X) < o.top) g.armed[id] = 1;
      if (copy_index(X, domain) > copy_index(X0, domain)) {
        if (g.armed[id]) {
          g.time.push_back(t);
          g.id.push_back(double(id));
          g.radius.push_back(p.radius[i]);
          g.armed[id] = 0;
        }
        if (acts) past.push_back(i);
      }
      g.last[id] = X;
    }
  }
  // Bubbles past the line leave; a reinsert outlet queues them (first
  // come, first placed) until a spot at the top is free.
  const bool changed = !past.empty() || !g.queue_id.empty();
  if (!past.empty()) {
    std::vector<char> gone(p.size(), 0);
    for (std::size_t i : past) {
      gone[i] = 1;
      const std::uint32_t id = p.id[i];
      g.last[id] = std::numeric_limits<double>::quiet_NaN();
      g.armed[id] = 0;
      if (o.mode == OutletMode::reinsert) {
        const double X = p.x[i] + double(p.image_x[i]) * domain.Lx;
        g.queue_id.push_back(double(id));
        g.queue_radius.push_back(p.radius[i]);
        // One period on: the unwrapped x goes on growing, as through the periodic boundary.
        g.queue_image.push_back(std::floor(X * domain.inv_Lx) + 1);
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
  if (!changed) return false;
  std::size_t placed = 0;
  for (; placed < g.queue_id.size(); ++placed) {
    double x = 0, y = 0;
    if (!free_spot(p, domain, g.queue_radius[placed], seed, g.draws++, x, y)) break;  // the top is full: wait
    // At rest, a mobile bubble again (mobile ones come first).
    const std::size_t at = p.n_mobile;
    const auto id = std::uint32_t(g.queue_id[placed]);
    auto put = [&](auto& field, auto v) { field.insert(field.begin() + std::ptrdiff_t(at), static_cast<typename std::decay_t<decltype(field)>::value_type>(v)); };
    put(p.x, x); put(p.y, y); put(p.vx, 0.0); put(p.vy, 0.0); put(p.fx, 0.0); put(p.fy, 0.0);
    put(p.radius, g.queue_radius[placed]); put(p.id, id);
    put(p.image_x, g.queue_image[placed]); put(p.image_y, g.queue_image_y[placed]);
    ++p.n_mobile;
    g.last[id] = x + g.queue_image[placed] * domain.Lx;
    g.armed[id] = 1;
    ++g.reinserted;
  }
  for (auto* q : {&g.queue_id, &g.queue_radius, &g.queue_image, &g.queue_image_y})
    q->erase(q->begin(), q->begin() + std::ptrdiff_t(placed));
  if (past.empty() && placed == 0) return false;  // a queue still waiting, nothing moved
  nl.rebuild(p, domain, ff.params().range, skin);
  compute_forces(false);
  return true;
}

}  // namespace foamjam
