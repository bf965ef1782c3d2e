// The paper's Crank-Nicolson predictor-corrector (the reference integrator):
//   predictor  v* = v + dt/m F(r, v),          r* = r + dt/2 (v + v*)
//   corrector  v' = v + dt/(2m) [F(r, v) + F(r*, v*)],  r' = r + dt/2 (v + v')
// Positions follow the Crank-Nicolson rule r' = r + dt/2 (v + v'); the
// velocities come from a Heun (trapezoidal) predictor-corrector: second
// order, two force evaluations per step. Its real-axis stability interval is
// dt*lambda < 2, so the explicit viscous coupling needs dt*lambda_max/m < 2,
// lambda_max the largest eigenvalue of the viscous coupling matrix (about
// b z for z viscous neighbours).
// Storage: only a = v + dt/(2m) F(r, v) per mobile bubble within a step;
// r' = r* + dt/2 (v' - v*), so the old position need not be kept.
#include <cmath>
#include <limits>
#include <sstream>

#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/core/parallel.hpp"
#include "foamjam/integrators/integrator.hpp"

namespace foamjam {
namespace {

std::string fmt(double v) { return fmt_num(v, 4); }

class CrankNicolsonPC final : public Integrator {
 public:
  CrankNicolsonPC(double dt, double v_max) : dt_(dt), v_max_(v_max) {}
  std::string name() const override { return "crank_nicolson_pc"; }
  int force_evaluations_per_step() const override { return 2; }
  std::size_t bytes() const override { return 8 * (ax_.capacity() + ay_.capacity()); }

  std::vector<StabilityCheck> stability(const System& sys, const Scene& s) const override {
    std::vector<StabilityCheck> out;
    const double m = sys.mass, margin = s.stability.margin;
    const double lam = sys.damping_lambda_max();
    StabilityCheck v;
    v.name = "viscous coupling: dt*lambda_max/m (lambda_max = " + fmt(lam) +
             ", largest eigenvalue of the viscous coupling of the prepared packing), times stability.margin = " +
             fmt(margin);
    v.value = dt_ * lam / m * margin;
    v.limit = 2.0;
    v.advice = "raise dynamics.mass to at least " + fmt(dt_ * lam * margin / 2.0) +
               " or lower dynamics.dt to at most " + fmt(2.0 * m / (lam * margin));
    out.push_back(v);
    const double kb = sys.stiffness_bound();
    StabilityCheck k;
    k.name = "elastic stiffness: dt*sqrt(K/m) (K = " + fmt(kb) +
             ", Gershgorin bound of the stiffness of the prepared packing), times stability.margin = " + fmt(margin);
    k.value = dt_ * std::sqrt(kb / m) * margin;
    k.limit = 2.0;
    k.advice = "raise dynamics.mass to at least " + fmt(kb * std::pow(dt_ * margin / 2.0, 2)) +
               " or lower dynamics.dt to at most " + fmt(2.0 / (margin * std::sqrt(kb / m)));
    out.push_back(k);
    return out;
  }

  StepResult step(System& sys, bool energy_at_end) override {
    auto& p = sys.p;
    const std::size_t nm = p.n_mobile;
    ax_.resize(nm);
    ay_.resize(nm);
    const double dt = dt_, h = dt / sys.mass, hh = 0.5 * h, hdt = 0.5 * dt;
    double* x = p.x.data(); double* y = p.y.data();
    double* vx = p.vx.data(); double* vy = p.vy.data();
    double* fx = p.fx.data(); double* fy = p.fy.data();
    double* ax = ax_.data(); double* ay = ay_.data();
    // Predictor, tracking the (squared) displacement since the last list build.
    const double* xr = sys.nl.ref_x();
    const double* yr = sys.nl.ref_y();
    const Top2 disp_pred = parallel_top2(nm, [&](std::size_t i) {
      ax[i] = vx[i] + hh * fx[i];
      ay[i] = vy[i] + hh * fy[i];
      const double vsx = vx[i] + h * fx[i], vsy = vy[i] + h * fy[i];
      x[i] += hdt * (vx[i] + vsx);
      y[i] += hdt * (vy[i] + vsy);
      vx[i] = vsx;
      vy[i] = vsy;
      const double ddx = x[i] - xr[i], ddy = y[i] - yr[i];
      return ddx * ddx + ddy * ddy;
    });
    // The list must cover r* too: rebuild in place (no reordering) if not.
    if (sys.refresh_neighbours_known(false, disp_pred)) { xr = sys.nl.ref_x(); yr = sys.nl.ref_y(); }
    sys.compute_forces(false);
    // Corrector, with the state checks fused in.
    const double vmax2 = v_max_ * v_max_, Ly = sys.box.Ly;
    // A bad bubble reports an infinite displacement (the largest value is
    // exact, so the flag survives any reduction order).
    constexpr double kBad = std::numeric_limits<double>::infinity();
    const Top2 disp = parallel_top2(nm, [&](std::size_t i) {
      const double vnx = ax[i] + hh * fx[i], vny = ay[i] + hh * fy[i];
      x[i] += hdt * (vnx - vx[i]);
      y[i] += hdt * (vny - vy[i]);
      vx[i] = vnx;
      vy[i] = vny;
      const double v2 = vnx * vnx + vny * vny;
      const bool bad = !(v2 <= vmax2) | !(y[i] > 0 && y[i] < Ly) | !std::isfinite(x[i]);
      const double ddx = x[i] - xr[i], ddy = y[i] - yr[i];
      return bad ? kBad : ddx * ddx + ddy * ddy;
    });
    StepResult r;
    r.bad = disp.a == kBad;
    if (r.bad) return r;
    sys.refresh_neighbours_known(true, disp);
    r.pair = sys.compute_forces(energy_at_end);
    return r;
  }

 private:
  double dt_, v_max_;
  std::vector<double> ax_, ay_;
};

}  // namespace

std::unique_ptr<Integrator> make_integrator(const Scene& s) {
  if (s.dynamics.integrator == "crank_nicolson_pc")
    return std::make_unique<CrankNicolsonPC>(s.dynamics.dt, s.stability.v_max);
  throw InputError("dynamics.integrator", "\"" + s.dynamics.integrator + "\"", "expected \"crank_nicolson_pc\"");
}

}  // namespace foamjam
