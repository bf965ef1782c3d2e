// Range and consistency checks of a scene, and the values derived from it
// (box size or N, inlet length H, whether to minimise). Runs before any
// output is opened.
#include <cmath>
#include <limits>
#include <sstream>

#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/scene/scene.hpp"

namespace foamjam {
namespace {

std::string num(double v) { return fmt_num(v); }

void need(bool ok, const std::string& field, double value, const std::string& allowed) {
  if (!ok || std::isnan(value)) throw InputError(field, num(value), allowed);
}

}  // namespace

long Scene::total_steps() const {
  return std::lround((run.transient + run.measure) / dynamics.dt);
}

void validate_scene(Scene& s) {
  const double inf = std::numeric_limits<double>::infinity();
  if (s.bubbles) {
    auto& b = *s.bubbles;
    need(b.Lx > 0 && b.Lx < inf, "box.Lx", b.Lx, "expected a finite number > 0");
    need(b.Ly > 0 && b.Ly < inf, "box.Ly", b.Ly, "expected a finite number > 0");
    std::size_t n_mobile = 0;
    for (std::size_t i = 0; i < b.x.size(); ++i) {
      std::string at = "[";  // built in steps: GCC 12 warns falsely (-Wrestrict) on "[" + s + "]"
      at += std::to_string(i);
      at += ']';
      need(std::isfinite(b.x[i]), "bubbles.x" + at, b.x[i], "expected a finite number");
      need(b.radius[i] > 0 && b.radius[i] < inf, "bubbles.radius" + at, b.radius[i],
           "expected a finite number > 0");
      need(std::isfinite(b.vx[i]), "bubbles.vx" + at, b.vx[i], "expected a finite number");
      need(std::isfinite(b.vy[i]), "bubbles.vy" + at, b.vy[i], "expected a finite number");
      if (b.fixed[i]) {
        need(std::isfinite(b.y[i]), "bubbles.y" + at, b.y[i], "expected a finite number");
      } else {
        ++n_mobile;
        need(b.y[i] >= 0 && b.y[i] <= b.Ly, "bubbles.y" + at, b.y[i],
             "a mobile bubble's centre must lie in the channel, 0 <= y <= box.Ly = " + num(b.Ly));
      }
    }
    if (n_mobile == 0) throw InputError("bubbles.fixed", "all true", "at least one bubble must be mobile");
    if (!s.prepare.minimize) s.prepare.minimize = false;
  } else {
    auto& g = s.geometry;
    need(g.phi > 0 && g.phi <= 1.5, "geometry.phi", g.phi, "expected 0 < phi <= 1.5");
    need(g.w >= 0 && g.w < 1, "geometry.w", g.w, "expected 0 <= w < 1 (radii in [1-w, 1+w] must stay > 0)");
    const double R2 = 1.0 + g.w * g.w / 6.0;  // <R^2> of the triangular distribution
    if (g.size_from == "N_phi") {
      if (g.N < 1 || g.N > 100000000)
        throw InputError("geometry.N", std::to_string(g.N), "expected 1 <= N <= 1e8");
      need(g.aspect > 0 && g.aspect <= 1e6, "geometry.aspect", g.aspect, "expected 0 < aspect <= 1e6");
      g.Ly = std::sqrt(M_PI * double(g.N) * R2 / (g.phi * g.aspect));
      g.Lx = g.aspect * g.Ly;
    } else {
      need(g.Lx > 0 && g.Lx < 1e7, "geometry.Lx", g.Lx, "expected 0 < Lx < 1e7");
      need(g.Ly > 0 && g.Ly < 1e7, "geometry.Ly", g.Ly, "expected 0 < Ly < 1e7");
      const double n = std::round(g.phi * g.Lx * g.Ly / (M_PI * R2));
      if (n < 1 || n > 1e8)
        throw InputError("geometry", "Lx=" + num(g.Lx) + ", Ly=" + num(g.Ly) + ", phi=" + num(g.phi),
                         "these give N = " + num(n) + " bubbles; allowed 1 <= N <= 1e8");
      g.N = static_cast<long>(n);
      g.aspect = g.Lx / g.Ly;
    }
    if (!s.prepare.minimize) s.prepare.minimize = true;
  }
  need(s.walls.radius > 0 && s.walls.radius < 1e3, "walls.radius", s.walls.radius, "expected 0 < radius < 1e3");
  if (!s.walls.backstop) s.walls.backstop = false;  // opt-in: docs/model-choices.md
  need(s.walls.backstop_stiffness > 0 && s.walls.backstop_stiffness < 1e4, "walls.backstop_stiffness",
       s.walls.backstop_stiffness, "expected 0 < backstop_stiffness < 1e4 (in F0)");
  need(s.repulsion.F0 > 0 && s.repulsion.F0 < inf, "forces.repulsion.F0", s.repulsion.F0, "expected a finite number > 0");
  need(s.attraction.alpha >= 0 && s.attraction.alpha < 1e3, "forces.attraction.alpha", s.attraction.alpha,
       "expected 0 <= alpha < 1e3");
  need(s.attraction.eps > 0 && s.attraction.eps <= 1, "forces.attraction.eps", s.attraction.eps,
       "expected 0 < eps <= 1 (in <R>)");
  need(s.viscous.b > 0 && s.viscous.b < inf, "forces.viscous.b", s.viscous.b, "expected a finite number > 0");
  need(s.viscous_extended.b > 0 && s.viscous_extended.b < inf, "forces.viscous_extended.b", s.viscous_extended.b,
       "expected a finite number > 0");
  need(s.viscous_extended.eta > 0 && s.viscous_extended.eta <= 10, "forces.viscous_extended.eta",
       s.viscous_extended.eta, "expected 0 < eta <= 10 (in <R>; the paper requires eta non-zero)");
  need(s.viscous_extended.eps_v >= 0 && s.viscous_extended.eps_v <= 1, "forces.viscous_extended.eps_v",
       s.viscous_extended.eps_v, "expected 0 <= eps_v <= 1 (in <R>)");
  need(s.drive.F_d >= 0 && s.drive.F_d < 1e6, "forces.drive.F_d", s.drive.F_d, "expected 0 <= F_d < 1e6");
  const double Lx = s.Lx();
  if (s.drive.H < 0) s.drive.H = 0.1 * Lx;  // default (parser rejects a given H <= 0)
  need(s.drive.H > 0 && s.drive.H <= Lx, "forces.drive.H", s.drive.H,
       "expected 0 < H <= Lx = " + num(Lx));
  need(s.dynamics.dt > 0 && s.dynamics.dt <= 1, "dynamics.dt", s.dynamics.dt, "expected 0 < dt <= 1 (in tau)");
  if (s.dynamics.integrator == "implicit_euler") {
    need(s.dynamics.mass >= 0 && s.dynamics.mass < 1e6, "dynamics.mass", s.dynamics.mass,
         "expected 0 <= mass < 1e6 (0: the massless overdamped limit)");
    need(s.dynamics.cg_tolerance > 0 && s.dynamics.cg_tolerance < 1, "dynamics.cg_tolerance", s.dynamics.cg_tolerance,
         "expected 0 < cg_tolerance < 1 (relative residual)");
    if (s.dynamics.cg_max_iterations < 1 || s.dynamics.cg_max_iterations > 100000000)
      throw InputError("dynamics.cg_max_iterations", std::to_string(s.dynamics.cg_max_iterations),
                       "expected an integer 1 <= cg_max_iterations <= 1e8");
  } else {
    if (s.dynamics.mass == 0)
      throw InputError("dynamics.mass", "0",
                       "the massless (overdamped) limit needs dynamics.integrator \"implicit_euler\"; expected mass > 0 with \"" +
                           s.dynamics.integrator + "\"");
    need(s.dynamics.mass > 0 && s.dynamics.mass < 1e6, "dynamics.mass", s.dynamics.mass, "expected 0 < mass < 1e6");
  }
  need(s.run.transient >= 0 && s.run.transient < 1e9, "run.transient", s.run.transient, "expected 0 <= transient < 1e9 (in tau)");
  need(s.run.measure >= 0 && s.run.measure < 1e9, "run.measure", s.run.measure, "expected 0 <= measure < 1e9 (in tau)");
  const double steps = (s.run.transient + s.run.measure) / s.dynamics.dt;
  need(steps <= 1e12, "run", steps, "transient + measure give more than 1e12 steps");
  if (s.output.checkpoint_every < 0)
    throw InputError("output.checkpoint_every", std::to_string(s.output.checkpoint_every), "expected >= 0 (steps; 0: no checkpoints)");
  if (s.output.frames_every < 0)
    throw InputError("output.frames_every", std::to_string(s.output.frames_every), "expected >= 0 (0: first and last frame only)");
  if (s.output.observables_every < 1)
    throw InputError("output.observables_every", std::to_string(s.output.observables_every), "expected >= 1");
  need(s.prepare.tolerance > 0 && s.prepare.tolerance < 1, "prepare.tolerance", s.prepare.tolerance,
       "expected 0 < tolerance < 1 (in <R>)");
  if (s.prepare.max_iterations < 0)
    throw InputError("prepare.max_iterations", std::to_string(s.prepare.max_iterations), "expected >= 0");
  need(s.neighbours.skin >= 0 && s.neighbours.skin <= 10, "neighbours.skin", s.neighbours.skin,
       "expected 0 <= skin <= 10 (in <R>)");
  if (s.neighbours.sort_every < 1 || s.neighbours.sort_every > 1000000)
    throw InputError("neighbours.sort_every", std::to_string(s.neighbours.sort_every), "expected an integer 1 <= sort_every <= 1000000");
  need(s.stability.v_max > 0, "stability.v_max", s.stability.v_max, "expected v_max > 0");
  need(s.stability.margin >= 1 && s.stability.margin < 100, "stability.margin", s.stability.margin,
       "expected 1 <= margin < 100");
  auto every = [](long v, const std::string& f) {
    if (v < 1) throw InputError(f, std::to_string(v), "expected >= 1 (steps between samples)");
  };
  auto xprimes = [&](const std::vector<double>& v, const std::string& f) {
    if (v.empty()) throw InputError(f, "[]", "expected at least one x' position in [0, 1]");
    for (std::size_t k = 0; k < v.size(); ++k)
      need(v[k] >= 0 && v[k] <= 1, f + "[" + std::to_string(k) + "]", v[k], "expected 0 <= x' <= 1");
  };
  const auto& an = s.analysis;
  if ((an.velocity_profile || an.centreline || an.flux) && !s.drive.on)
    throw InputError("analysis", "a channel measurement", "x' = (x - H)/(Lx - H) needs the drive's inlet: add forces.drive");
  if (an.velocity_profile) {
    const auto& v = *an.velocity_profile;
    if (v.bins < 1 || v.bins > 100000)
      throw InputError("analysis.velocity_profile.bins", std::to_string(v.bins), "expected 1 <= bins <= 1e5");
    need(v.x_from >= 0 && v.x_from < v.x_to && v.x_to <= 1, "analysis.velocity_profile.x_from", v.x_from,
         "expected 0 <= x_from < x_to <= 1 (x_to = " + num(v.x_to) + ")");
    every(v.every, "analysis.velocity_profile.every");
  }
  if (an.centreline) {
    const auto& c = *an.centreline;
    xprimes(c.x_prime, "analysis.centreline.x_prime");
    need(c.half_width > 0 && c.half_width <= 0.5, "analysis.centreline.half_width", c.half_width, "expected 0 < half_width <= 0.5");
    need(c.band > 0 && c.band <= 0.5, "analysis.centreline.band", c.band, "expected 0 < band <= 0.5 (fraction of Ly)");
    every(c.every, "analysis.centreline.every");
  }
  if (an.flux) {
    const auto& f = *an.flux;
    xprimes(f.x_prime, "analysis.flux.x_prime");
    need(f.half_width > 0 && f.half_width <= 0.5, "analysis.flux.half_width", f.half_width, "expected 0 < half_width <= 0.5");
    every(f.every, "analysis.flux.every");
  }
  if (an.contact_changes) every(an.contact_changes->every, "analysis.contact_changes.every");
  if (an.jam) {
    need(an.jam->window > 0 && an.jam->window < 1e9, "analysis.jam.window", an.jam->window, "expected window > 0 (in tau)");
    need(an.jam->threshold > 0, "analysis.jam.threshold", an.jam->threshold, "expected threshold > 0 (in <R>/tau)");
    every(an.jam->every, "analysis.jam.every");
  }
  if (an.autocorrelation) {
    every(an.autocorrelation->every, "analysis.autocorrelation.every");
    need(an.autocorrelation->max_lag > 0, "analysis.autocorrelation.max_lag", an.autocorrelation->max_lag,
         "expected max_lag > 0 (in tau)");
  }
  if (an.contact_network) {
    const auto& c = *an.contact_network;
    for (std::size_t k = 0; k < c.times.size(); ++k) {
      need(c.times[k] >= 0, "analysis.contact_network.times[" + std::to_string(k) + "]", c.times[k],
           "expected a time >= 0 (in tau)");
      if (k > 0) need(c.times[k] >= c.times[k - 1], "analysis.contact_network.times[" + std::to_string(k) + "]",
                      c.times[k], "expected times in increasing order");
    }
    need(c.min_overlap >= 0 && c.min_overlap < 1, "analysis.contact_network.min_overlap", c.min_overlap,
         "expected 0 <= min_overlap < 1 (fraction of R_i + R_j)");
  }
  if (an.stress) {
    for (const auto& [v, f] : {std::pair{an.stress->bins, "analysis.stress.bins"}, std::pair{an.stress->x_bins, "analysis.stress.x_bins"}})
      if (v < 1 || v > 100000) throw InputError(f, std::to_string(v), "expected 1 <= bins <= 1e5");
    every(an.stress->every, "analysis.stress.every");
  }
  if (an.spectrum && an.spectrum->of == "attractive_energy" && !s.attraction.on)
    throw InputError("analysis.spectrum.of", "\"attractive_energy\"", "needs forces.attraction");
}

std::vector<std::string> scene_warnings(const Scene& s) {
  std::vector<std::string> w;
  const bool dissipation = s.viscous.on || s.viscous_extended.on;
  if (s.attraction.on && !s.repulsion.on)
    w.push_back("forces: attraction without repulsion: nothing keeps bubbles from collapsing onto each other (add forces.repulsion)");
  if (!dissipation && (s.drive.on || s.attraction.on))
    w.push_back("forces: no viscous term: nothing dissipates the drive or the attraction's energy (add forces.viscous)");
  if (!s.repulsion.on && !s.attraction.on && !s.viscous.on && !s.viscous_extended.on)
    w.push_back("forces: no pair term at all: the bubbles do not interact");
  return w;
}

}  // namespace foamjam
