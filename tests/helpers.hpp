#pragma once
// Test helpers: scenes from inline JSON, systems with explicit bubbles, and
// an independent O(N^2) reference of the force field (written from
// docs/model.md's table, not from the production kernel).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>
#include <omp.h>

#include "foamjam/core/rng.hpp"
#include "foamjam/model/prepare.hpp"
#include "foamjam/model/system.hpp"
#include "foamjam/sim/run.hpp"
#include "foamjam/scene/scene.hpp"
#include "foamjam/core/error.hpp"
#include "state_hash.hpp"

namespace fjt {

struct B { double x, y, r, vx = 0, vy = 0; bool fixed = false; };

inline std::string bubbles_json(double Lx, double Ly, const std::vector<B>& bs) {
  std::ostringstream o;
  o.precision(17);
  auto col = [&](const char* name, auto get) {
    o << "\"" << name << "\": [";
    for (std::size_t i = 0; i < bs.size(); ++i) o << (i ? "," : "") << get(bs[i]);
    o << "]";
  };
  o << "\"box\": {\"Lx\": " << Lx << ", \"Ly\": " << Ly << "}, \"bubbles\": {";
  col("x", [](const B& b) { return b.x; }); o << ",";
  col("y", [](const B& b) { return b.y; }); o << ",";
  col("radius", [](const B& b) { return b.r; }); o << ",";
  col("vx", [](const B& b) { return b.vx; }); o << ",";
  col("vy", [](const B& b) { return b.vy; }); o << ",";
  col("fixed", [](const B& b) { return b.fixed ? "true" : "false"; });
  o << "}";
  return o.str();
}

// A standard normal deviate from rng (Box-Muller), for synthetic signals.
inline double normal(foamjam::Rng& rng) {
  const double u1 = 1.0 - rng.uniform(), u2 = rng.uniform();
  return std::sqrt(-2 * std::log(u1)) * std::cos(2 * M_PI * u2);
}

// The message a scene text is refused with, or "accepted".
inline std::string input_error_of(const std::string& t) {
  try {
    foamjam::parse_scene_text(t, "t");
  } catch (const foamjam::InputError& e) {
    return std::string(e.what());
  }
  return std::string("accepted");
}

// Signed distance of (x, y) to the nearer wall polyline of a constriction
// or hopper (> 0: the open side).
inline double wall_distance(const foamjam::Domain& d, double x, double y) {
  double best = 1e300;
  for (int w = 0; w < 2; ++w) {
    const foamjam::Domain::Nearest q = d.nearest_on_wall(x, w == 0 ? y : d.Ly - y);
    best = std::min(best, q.side >= 0 ? std::sqrt(q.d2) : -std::sqrt(q.d2));
  }
  return best;
}

// A scene with explicit bubbles and the given "forces" object (JSON text).
inline foamjam::Scene scene_of(double Lx, double Ly, const std::vector<B>& bs, const std::string& forces,
                               const std::string& extra = "") {
  std::string t = "{" + bubbles_json(Lx, Ly, bs) + ", \"forces\": " + forces;
  if (!extra.empty()) t += ", " + extra;
  t += "}";
  return foamjam::parse_scene_text(t, "test scene");
}

// nx x ny discs of radius 1 at spacing a on a triangular lattice filling a
// periodic box of nx a x ny a sqrt(3)/2 (ny even), repulsion only (its
// forces section: `forces`).
struct Lattice { foamjam::Scene s; double Lx, Ly; std::size_t n; };
inline Lattice triangular_lattice(int nx, int ny, double a, const std::string& forces = R"({"repulsion": {}})") {
  const double Lx = nx * a, Ly = ny * a * std::sqrt(3.0) / 2;
  std::vector<B> bs;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) bs.push_back({0.3 + a * (i + 0.5 * (j % 2)), 0.2 + j * a * std::sqrt(3.0) / 2, 1.0});
  return {scene_of(Lx, Ly, bs, forces, R"("domain": {"kind": "periodic_box"})"), Lx, Ly, bs.size()};
}

// State hash after `steps` steps of scene s at `threads` OpenMP threads
// (energies sampled every 10th step, as a run does).
inline std::uint64_t hash_after_steps(const foamjam::Scene& s, int threads, long steps) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  foamjam::Prepared pr = foamjam::prepare_scene(s);
  for (long k = 0; k < steps; ++k) REQUIRE_FALSE(pr.integrator->step(pr.sys, k % 10 == 0).bad);
  omp_set_num_threads(saved);
  return state_hash(pr.sys);
}

// Force on each bubble (by id) after one evaluation at the given state.
inline std::vector<std::array<double, 2>> forces_by_id(foamjam::System& sys) {
  std::vector<std::array<double, 2>> f(sys.p.size());
  for (std::size_t k = 0; k < sys.p.size(); ++k) f[sys.p.id[k]] = {sys.p.fx[k], sys.p.fy[k]};
  return f;
}


// A random dense packing with walls, prepared by the engine, then given
// random velocities; all terms on.
struct Dense {
  foamjam::Scene s;
  foamjam::System sys;
};
inline Dense dense(const std::string& cutoff, bool minimize = true) {
  foamjam::Scene s = foamjam::parse_scene_text(
      R"({"seed": 7, "geometry": {"N": 300, "phi": 0.95, "aspect": 2},
          "forces": {"repulsion": {}, "attraction": {"alpha": 1.3, "cutoff": ")" + cutoff + R"("},
                     "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.4}},
          "prepare": {"tolerance": 1e-6}})",
      "dense");
  foamjam::System sys = foamjam::build_system(s);
  if (minimize) foamjam::minimize_fire(sys, 1e-6, 100000);
  foamjam::set_drive_from_count(sys, s);
  foamjam::Rng rng(99);
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
    sys.p.vx[i] = rng.uniform() - 0.5;
    sys.p.vy[i] = rng.uniform() - 0.5;
  }
  sys.refresh_neighbours(foamjam::System::ListOrder::sort_when_due, foamjam::System::ListRebuild::now);
  return {s, std::move(sys)};
}

// Independent reference: every pair, minimum image (in y too in a periodic
// box), terms from docs/model.md.
struct Ref { std::vector<double> fx, fy; double elastic = 0, attractive = 0, well = 0; };
// f(i, j, dx, dy, fx, fy, energies) for every ordered pair but two fixed
// bubbles: r = r_i - r_j = (dx, dy) at the minimum image, (fx, fy) the force
// on i from j by every pair term, and the pair's energies added to `e`
// when the pair is counted once (j fixed, or i < j).
template <class F>
inline void reference_pairs(const foamjam::Scene& s, const foamjam::System& sys, Ref& e, F&& f) {
  const auto& p = sys.p;
  const std::size_t n = p.size();
  const double Lx = sys.domain.Lx;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j || (p.is_fixed(i) && p.is_fixed(j))) continue;
      // Lees-Edwards: j's nearest copy in y is k periods up, at x_j + k
      // offset moving at v_x,j + k U (docs/geometries.md).
      double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dvx = p.vx[i] - p.vx[j];
      if (sys.domain.periodic_y) {
        const double k = std::round(dy / sys.domain.Ly);
        dy -= sys.domain.Ly * k;
        if (sys.domain.lees_edwards) { dx -= k * sys.domain.le_offset; dvx -= k * sys.domain.le_rate * sys.domain.Ly; }
      }
      dx -= Lx * std::round(dx / Lx);
      const double d = std::hypot(dx, dy);
      const double Rs = p.radius[i] + p.radius[j];
      const double delta = Rs - d;
      const double kr = s.forces.repulsion.F0 / Rs;
      double fn = 0, g = 0;
      const bool count = p.is_fixed(j) || i < j;  // energy once per pair
      if (s.forces.repulsion.on && delta > 0) { fn += kr * delta; if (count) e.elastic += 0.5 * kr * delta * delta; }
      if (s.forces.attraction.on && delta <= 0 && delta >= -s.forces.attraction.eps) {
        const double ka = s.forces.attraction.alpha * kr, ep = s.forces.attraction.eps;
        if (!s.forces.attraction.smooth()) {
          fn += ka * delta;
          if (count) { e.attractive += 0.5 * ka * delta * delta; e.well += 0.5 * ka * ep * ep; }
        } else {
          fn += ka * delta * (1 - delta * delta / (ep * ep));
          if (count) {
            e.attractive += ka * (delta * delta / 2 - std::pow(delta, 4) / (4 * ep * ep));
            e.well += 0.25 * ka * ep * ep;
          }
        }
      }
      if (s.forces.viscous.on && delta > 0) g = s.forces.viscous.b;
      if (s.forces.viscous_extended.on && delta <= 0 && delta >= -s.forces.viscous_extended.eps_v)
        g = s.forces.viscous_extended.b * s.forces.viscous_extended.eta / (s.forces.viscous_extended.eta - delta);
      f(i, j, dx, dy, fn * dx / d - g * dvx, fn * dy / d - g * (p.vy[i] - p.vy[j]));
    }
}
inline Ref reference_forces(const foamjam::Scene& s, const foamjam::System& sys) {
  const auto& p = sys.p;
  const std::size_t n = p.size();
  Ref r;
  r.fx.assign(n, 0); r.fy.assign(n, 0);
  const double Lx = sys.domain.Lx;
  reference_pairs(s, sys, r, [&](std::size_t i, std::size_t, double, double, double fx, double fy) {
    r.fx[i] += fx;
    r.fy[i] += fy;
  });
  if (s.drive.on)
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      const double xw = p.x[i] - Lx * std::floor(p.x[i] / Lx);
      if (xw < sys.ff.params().edge) r.fx[i] += sys.ff.params().F_p;
    }
  return r;
}

}  // namespace fjt
