#include "foamjam/model/prepare.hpp"

#include <algorithm>
#include <array>
#include <vector>
#include <cmath>

#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/core/interrupt.hpp"
#include "foamjam/core/rng.hpp"

namespace foamjam {

namespace {

// Triangular lattice of spacing a over the Lx x Ly box: rows spaced
// a sqrt(3)/2, alternate rows shifted by half a column. Its sites in row
// order, those that dom leaves open (at least `margin` from an obstacle's
// centre line), at most n of them.
std::vector<std::array<double, 2>> lattice_sites(const Domain& dom, double a, std::size_t n_fill, std::size_t n,
                                                 double margin) {
  const double Lx = dom.Lx, Ly = dom.Ly;
  const std::size_t rows = std::max<std::size_t>(1, std::size_t(std::lround(Ly / (a * std::sqrt(3.0) / 2))));
  const std::size_t cols = (n_fill + rows - 1) / rows;
  const double dx = Lx / double(cols), dy = Ly / double(rows);
  std::vector<std::array<double, 2>> out;
  for (std::size_t i = 0; i < rows * cols && out.size() < n; ++i) {
    const std::size_t r = i / cols, c = i % cols;
    double x = (double(c) + 0.5 + 0.5 * double(r % 2)) * dx;
    if (x >= Lx) x -= Lx;
    const double y = (double(r) + 0.5) * dy;
    if (!dom.blocked(x, y, margin)) out.push_back({x, y});
  }
  return out;
}

}  // namespace

Particles make_packing(const Scene& s, const Domain& dom) {
  const auto& g = s.geometry;
  const std::size_t N = std::size_t(g.N);
  Particles p;
  p.resize(N);
  p.n_mobile = N;
  // A lattice that fills the channel with N sites (a chosen from the box's
  // area). With an obstacle, the sites within 1 <R> of its bubbles' circle
  // or inside it are left out, and the lattice is refined (a shrunk by
  // 1 %) until N sites remain; the minimiser then spreads the bubbles.
  // With a constriction, those inside its bumps or within walls.radius of
  // their centre lines.
  const double margin = s.domain.packing_margin(s);
  auto fill = [&](std::size_t n_fill) {
    return lattice_sites(dom, std::sqrt(2.0 * g.Lx * g.Ly / (std::sqrt(3.0) * double(n_fill))), n_fill, N, margin);
  };
  std::size_t n_fill = N;
  std::vector<std::array<double, 2>> sites = fill(n_fill);
  while (sites.size() < N) sites = fill(n_fill = std::size_t(double(n_fill) * 1.01) + 1);
  Rng rng(s.seed);
  for (std::size_t i = 0; i < N; ++i) {
    p.x[i] = sites[i][0];
    p.y[i] = sites[i][1];
    if (!g.bidisperse()) p.radius[i] = rng.triangular(1.0, g.w);
    p.vx[i] = p.vy[i] = p.fx[i] = p.fy[i] = 0;
    p.id[i] = std::uint32_t(i);
  }
  if (g.bidisperse()) {
    // Exactly round(small_fraction N) small bubbles, on sites chosen by a
    // Fisher-Yates shuffle of the radii.
    const double rs = g.small_radius();
    const auto n_small = std::size_t(std::llround(g.small_fraction * double(N)));
    for (std::size_t i = 0; i < N; ++i) p.radius[i] = i < n_small ? rs : g.ratio * rs;
    for (std::size_t i = N; i > 1; --i) {
      const auto j = std::size_t(rng.uniform() * double(i));
      std::swap(p.radius[i - 1], p.radius[std::min(j, i - 1)]);
    }
  }
  if (s.walls.on) dom.append_wall_bubbles(p, s.walls.radius);
  s.domain.append_fixed(dom, s, p);
  return p;
}

void set_initial_velocities(System& sys, const Scene& s) {
  auto& p = sys.p;
  const std::size_t nm = p.n_mobile;
  switch (s.prepare.initial_velocities()) {
    case InitialVelocities::as_prepared: return;
    case InitialVelocities::zero:
      for (std::size_t i = 0; i < nm; ++i) p.vx[i] = p.vy[i] = 0;
      return;
    case InitialVelocities::affine_shear:
      for (std::size_t i = 0; i < nm; ++i) {
        // Under Lees-Edwards boundaries the raw y: a bubble in the copy
        // above the box then gets the profile's value there, le_U more.
        p.vx[i] = s.prepare.shear_rate * ((sys.domain.lees_edwards ? p.y[i] : sys.domain.wrap_y(p.y[i])) - sys.domain.mid_y());
        p.vy[i] = 0;
      }
      return;
    case InitialVelocities::gaussian: break;
  }
  if (nm == 0) return;
  // Drawn in id order, so the velocities do not depend on memory order.
  std::vector<std::size_t> by_id(nm);
  for (std::size_t i = 0; i < nm; ++i) by_id[i] = i;
  std::sort(by_id.begin(), by_id.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  Rng rng(~s.seed);
  double mx = 0, my = 0;
  for (std::size_t k = 0; k < nm; ++k) {
    const std::size_t i = by_id[k];
    p.vx[i] = rng.normal();
    p.vy[i] = rng.normal();
    mx += p.vx[i];
    my += p.vy[i];
  }
  mx /= double(nm);
  my /= double(nm);
  double v2 = 0;
  for (std::size_t k = 0; k < nm; ++k) {
    const std::size_t i = by_id[k];
    p.vx[i] -= mx;
    p.vy[i] -= my;
    v2 += p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
  }
  const double f = v2 > 0 ? std::sqrt(2 * double(nm) * s.prepare.kinetic_energy / (sys.mass * v2)) : 0.0;
  for (std::size_t i = 0; i < nm; ++i) {
    p.vx[i] *= f;
    p.vy[i] *= f;
  }
}

namespace {

// An iteration is one force evaluation and at most one list build (well
// under a second up to ~10^7 bubbles), so polling each one stops a
// minimisation promptly; a relaxed load and, every 64th, a clock read cost
// nothing next to it and change no value.
void poll_fire(long it, long max_iter) {
  if (interrupted())
    throw Interrupted("preparation: the FIRE minimisation was interrupted at iteration " + std::to_string(it) +
                      " of at most " + std::to_string(max_iter) + " (SIGINT or SIGTERM)");
  if ((it & 63) == 0 && job_deadline_passed())
    throw RunError("timeout: the job ran longer than its limit of " + fmt_num(job_time_limit(), 6) +
                   " s (sweep job_time_limit); preparation: the FIRE minimisation stopped at iteration " +
                   std::to_string(it));
}

// Under Lees-Edwards boundaries a static packing's images are at rest
// relative to each other: FIRE's velocities are its own, so a bubble
// wrapped across y by a sorted build must not gain le_U. le_U is restored
// on every way out (an interrupt throws).
struct ImagesAtRest {
  Domain& d;
  double U;
  explicit ImagesAtRest(Domain& dom) : d(dom), U(dom.le_U) { d.le_U = 0; }
  ~ImagesAtRest() { d.le_U = U; }
  ImagesAtRest(const ImagesAtRest&) = delete;
  ImagesAtRest& operator=(const ImagesAtRest&) = delete;
};

}  // namespace

MinimizeResult minimize_fire(System& sys, double tol, long max_iter) {
  // FIRE parameters (Bitzek et al., PRL 97, 170201; Guenole et al. 2020).
  const double dt_max = 0.2, dt_min = 1e-3, f_inc = 1.1, f_dec = 0.5, alpha0 = 0.1, f_alpha = 0.99;
  const double max_step = 0.1;  // cap on one bubble's move per iteration [<R>]
  const int n_min = 5;
  auto& p = sys.p;
  const unsigned mask = sys.ff.params().mask & kConservativeTerms;
  const ImagesAtRest at_rest(sys.domain);
  MinimizeResult res;
  for (std::size_t i = 0; i < p.n_mobile; ++i) p.vx[i] = p.vy[i] = 0;
  double dt = 0.05, alpha = alpha0;
  int n_pos = 0;
  sys.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now);
  sys.compute_forces_masked(mask, false, false);
  for (long it = 1; it <= max_iter; ++it) {
    poll_fire(it, max_iter);
    const std::size_t nm = p.n_mobile;
    // Serial sums in a fixed order (deterministic).
    double P = 0, vn = 0, fn = 0, fmax2 = 0;
    for (std::size_t i = 0; i < nm; ++i) {
      P += p.fx[i] * p.vx[i] + p.fy[i] * p.vy[i];
      vn += p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
      const double f2 = p.fx[i] * p.fx[i] + p.fy[i] * p.fy[i];
      fn += f2;
      fmax2 = std::max(fmax2, f2);
    }
    res.max_force = std::sqrt(fmax2);
    bool restart = false;
    if (P > 0) {
      if (++n_pos > n_min) { dt = std::min(dt * f_inc, dt_max); alpha *= f_alpha; }
    } else {
      n_pos = 0;
      dt = std::max(dt * f_dec, dt_min);
      alpha = alpha0;
      for (std::size_t i = 0; i < nm; ++i) {  // FIRE 2.0: step back half a step
        p.x[i] -= 0.5 * dt * p.vx[i];
        p.y[i] -= 0.5 * dt * p.vy[i];
        p.vx[i] = p.vy[i] = 0;
      }
      restart = true;
      vn = 0;
    }
    // Semi-implicit Euler with FIRE mixing (unit mass).
    double dmax2 = 0;
    const double mix = (fn > 0 && P > 0) ? alpha * std::sqrt(vn / fn) : 0.0;
    for (std::size_t i = 0; i < nm; ++i) {
      double vx = p.vx[i] + dt * p.fx[i], vy = p.vy[i] + dt * p.fy[i];
      if (P > 0) { vx = (1 - alpha) * vx + mix * p.fx[i]; vy = (1 - alpha) * vy + mix * p.fy[i]; }
      double sx = dt * vx, sy = dt * vy;
      const double s2 = sx * sx + sy * sy;
      if (s2 > max_step * max_step) {
        const double sc = max_step / std::sqrt(s2);
        sx *= sc; sy *= sc; vx *= sc; vy *= sc;
      }
      p.x[i] += sx; p.y[i] += sy;
      p.vx[i] = vx; p.vy[i] = vy;
      dmax2 = std::max(dmax2, sx * sx + sy * sy);
    }
    res.iterations = it;
    res.last_displacement = std::sqrt(dmax2);
    sys.refresh_neighbours(System::ListOrder::sort_when_due);
    sys.compute_forces_masked(mask, false, false);
    // A packing with no force at all (an unjammed one whose bubbles no
    // longer touch) has P = 0 and restarts every iteration: it is relaxed.
    if ((!restart || fn == 0) && res.last_displacement < tol && res.max_force * dt_max < tol) {
      res.converged = true;
      break;
    }
  }
  for (std::size_t i = 0; i < p.n_mobile; ++i) p.vx[i] = p.vy[i] = 0;
  return res;
}

}  // namespace foamjam
