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
#include "foamjam/core/intrinsics.hpp"  // first: see there

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "foamjam/core/error.hpp"
#include "foamjam/core/format.hpp"
#include "foamjam/core/parallel.hpp"
#include "foamjam/integrators/integrator.hpp"
#include "integrators/executor.hpp"

namespace foamjam {
namespace {

using detail::bad_bubble;
using detail::end_step;
using detail::kBad;
using detail::StepState;
using detail::TeamStepper;

std::string fmt(double v) { return fmt_num(v, 4); }

// The explicit viscous bound dt*lambda_max/m < 2 of the schemes that treat
// the viscous coupling explicitly; `also` extends the advice.
StabilityCheck viscous_check(const System& sys, const Scene& s, double dt, const std::string& also = "") {
  const double m = sys.mass, margin = s.stability.margin;
  const double lam = sys.damping_lambda_max();
  StabilityCheck v;
  v.name = "viscous coupling: dt*lambda_max/m (lambda_max = " + fmt(lam) +
           ", largest eigenvalue of the viscous coupling of the prepared packing), times stability.margin = " +
           fmt(margin);
  v.value = dt * lam / m * margin;
  v.limit = 2.0;
  v.advice = "raise dynamics.mass to at least " + fmt(dt * lam * margin / 2.0) + " or lower dynamics.dt to at most " +
             fmt(2.0 * m / (lam * margin)) + also;
  return v;
}

// The paper's scheme as kernels (executor.hpp): the predictor, then the
// corrector, each followed by a force evaluation (at r*, then at r').
struct CrankNicolsonScheme {
  static constexpr int kStages = 2;
  double dt = 0, h = 0, hh = 0, hdt = 0;
  std::vector<double> ax, ay;  // a = v + dt/(2m) F(r, v) within a step
  std::size_t bytes() const { return 8 * (ax.capacity() + ay.capacity()); }
  void bind(const System& sys) {
    ax.resize(sys.p.n_mobile);
    ay.resize(sys.p.n_mobile);
    h = dt / sys.mass;
    hh = 0.5 * h;
    hdt = 0.5 * dt;
  }
  template <int S>
  auto kernel(const StepState& st) {
    double* x = st.x; double* y = st.y; double* vx = st.vx; double* vy = st.vy;
    const double* fx = st.fx; const double* fy = st.fy;
    double* a_x = ax.data();
    double* a_y = ay.data();
    const double h_ = h, hh_ = hh, hdt_ = hdt;
    if constexpr (S == 0) {
      // Predictor: a, v*, r*.
      return [=](std::size_t i) {
        a_x[i] = vx[i] + hh_ * fx[i];
        a_y[i] = vy[i] + hh_ * fy[i];
        const double vsx = vx[i] + h_ * fx[i], vsy = vy[i] + h_ * fy[i];
        x[i] += hdt_ * (vx[i] + vsx);
        y[i] += hdt_ * (vy[i] + vsy);
        vx[i] = vsx;
        vy[i] = vsy;
      };
    } else {
      // Corrector: v' = a + dt/(2m) F(r*, v*), r' = r* + dt/2 (v' - v*).
      return [=](std::size_t i) {
        const double vnx = a_x[i] + hh_ * fx[i], vny = a_y[i] + hh_ * fy[i];
        x[i] += hdt_ * (vnx - vx[i]);
        y[i] += hdt_ * (vny - vy[i]);
        vx[i] = vnx;
        vy[i] = vny;
      };
    }
  }
};

// An explicit scheme as an Integrator: its steps run by the executor.
// A scheme's class adds its name and its stability checks.
template <class Scheme>
class ExplicitIntegrator : public Integrator {
 public:
  ExplicitIntegrator(double dt, double v_max) : dt_(dt), v_max_(v_max) { scheme_.dt = dt; }
  int force_evaluations_per_step() const override { return Scheme::kStages; }
  std::size_t bytes() const override { return scheme_.bytes() + exec_.bytes(); }
  StepResult step(System& sys, bool energy_at_end) override {
    long done = 0;
    return exec_.run(sys, scheme_, 1, energy_at_end, done, v_max_);
  }
  StepResult advance(System& sys, long k, long& done) override { return exec_.run(sys, scheme_, k, false, done, v_max_); }

 protected:
  double dt_, v_max_;
  Scheme scheme_;
  TeamStepper<Scheme> exec_;
};

class CrankNicolsonPC final : public ExplicitIntegrator<CrankNicolsonScheme> {
 public:
  using ExplicitIntegrator::ExplicitIntegrator;
  std::string name() const override { return "crank_nicolson_pc"; }

  std::vector<StabilityCheck> stability(const System& sys, const Scene& s) const override {
    std::vector<StabilityCheck> out = {viscous_check(sys, s, dt_)};
    const double m = sys.mass, margin = s.stability.margin;
    const double k_bound = sys.stiffness_bound();
    StabilityCheck k;
    k.name = "elastic stiffness: dt*sqrt(K/m) (K = " + fmt(k_bound) +
             ", Gershgorin bound of the stiffness of the prepared packing), times stability.margin = " + fmt(margin);
    k.value = dt_ * std::sqrt(k_bound / m) * margin;
    k.limit = 2.0;
    k.advice = "raise dynamics.mass to at least " + fmt(k_bound * std::pow(dt_ * margin / 2.0, 2)) +
               " or lower dynamics.dt to at most " + fmt(2.0 / (margin * std::sqrt(k_bound / m)));
    out.push_back(k);
    return out;
  }
};

// Forward Euler as one kernel (executor.hpp).
struct EulerScheme {
  static constexpr int kStages = 1;
  double dt = 0, h = 0;
  std::size_t bytes() const { return 0; }
  void bind(const System& sys) { h = dt / sys.mass; }
  template <int S>
  auto kernel(const StepState& st) const {
    double* x = st.x; double* y = st.y; double* vx = st.vx; double* vy = st.vy;
    const double* fx = st.fx; const double* fy = st.fy;
    const double dt_ = dt, h_ = h;
    return [=](std::size_t i) {
      x[i] += dt_ * vx[i];
      y[i] += dt_ * vy[i];
      vx[i] += h_ * fx[i];
      vy[i] += h_ * fy[i];
    };
  }
};

// Explicit (forward) Euler, the cheap baseline: one force evaluation a step,
//   r' = r + dt v,   v' = v + dt/m F(r, v).
// First order. Its stability region is the disc |1 + dt lambda| < 1: the
// viscous coupling needs dt*lambda_max/m < 2 as for the reference, and an
// underdamped contact mode (stiffness k, damping c) needs dt < c/k, checked
// per bubble as dt*K_i/B_ii < 1. A contact with no damping at all is
// unstable at any dt.
class ExplicitEuler final : public ExplicitIntegrator<EulerScheme> {
 public:
  using ExplicitIntegrator::ExplicitIntegrator;
  std::string name() const override { return "euler"; }

  std::vector<StabilityCheck> stability(const System& sys, const Scene& s) const override {
    std::vector<StabilityCheck> out = {viscous_check(sys, s, dt_, ", or use dynamics.integrator \"implicit_euler\"")};
    const double margin = s.stability.margin;
    const LocalRates lr = sys.local_rates();
    double worst = 0;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i)
      if (lr.K[i] > 0) worst = std::max(worst, lr.B[i] > 0 ? lr.K[i] / lr.B[i] : std::numeric_limits<double>::infinity());
    StabilityCheck k;
    k.name = "damped contacts: dt*max_i K_i/B_ii (stiffness over viscous coupling per bubble, max = " + fmt(worst) +
             "), times stability.margin = " + fmt(margin);
    k.value = dt_ * worst * margin;
    k.limit = 1.0;
    k.advice = std::isfinite(worst) ? "lower dynamics.dt to at most " + fmt(1.0 / (worst * margin)) +
                                          " or use dynamics.integrator \"crank_nicolson_pc\""
                                    : "a bubble has elastic contacts without viscous damping: forward Euler grows "
                                      "such a mode at any dt; use dynamics.integrator \"crank_nicolson_pc\"";
    out.push_back(k);
    return out;
  }
};

// Implicit viscous coupling, explicit conservative forces (semi-implicit
// Euler, first order), one force evaluation and one sparse solve a step:
//   (m/dt I + B(r)) v' = m/dt v + F_c(r),   r' = r + dt v',
// where B is the viscous coupling matrix (B v)_i = sum_j g_ij (v_i - v_j),
// v_j = 0 for fixed j, and F_c the conservative forces plus the drive. B is
// a weighted graph Laplacian, the same for x and y, so the two components
// are two n_mobile x n_mobile symmetric positive (semi)definite systems,
// solved by Eigen's conjugate gradient (Jacobi preconditioner), warm-started
// from the current velocities. F_c is not evaluated separately: the total
// force at the start of the step, left by the previous step, is
// F_c - B v, so F_c = F + B v with the same pairs and coefficients.
// Stable for any m/dt in the viscous coupling; m = 0 is Durian's massless
// overdamped model, B v' = F_c. The conservative part stays explicit: a mode
// of stiffness k, damping c is stable for dt^2 k < 2 (2 m + c dt), checked
// per bubble with K_i and B_ii. With m = 0 a bubble or cluster that touches
// nothing viscous has no defined velocity: the solve then fails and the run
// stops saying so.
class ImplicitEuler final : public Integrator {
 public:
  ImplicitEuler(double dt, double v_max, double tol, long max_iter)
      : dt_(dt), v_max_(v_max), tol_(tol), max_iter_(max_iter) {}
  std::string name() const override { return "implicit_euler"; }
  int force_evaluations_per_step() const override { return 1; }
  std::size_t bytes() const override {
    return std::size_t(A_.nonZeros()) * (8 + 4) + std::size_t(A_.outerSize() + 1) * 4 +
           8 * std::size_t(bx_.size() + by_.size() + sx_.size() + sy_.size() + g_.capacity()) +
           4 * (slot_ij_.capacity() + slot_ji_.capacity() + diag_.capacity());
  }

  std::vector<StabilityCheck> stability(const System& sys, const Scene& s) const override {
    const double m = sys.mass, margin = s.stability.margin;
    const LocalRates lr = sys.local_rates();
    double worst = 0;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
      const double den = 2 * (2 * m + dt_ * lr.B[i]);
      if (lr.K[i] > 0) worst = std::max(worst, den > 0 ? dt_ * dt_ * lr.K[i] / den : std::numeric_limits<double>::infinity());
    }
    StabilityCheck k;
    k.name = "explicit conservative forces: max_i dt^2 K_i / (2 (2 m + dt B_ii)) (K_i stiffness bound, B_ii viscous "
             "coupling of bubble i), times stability.margin = " + fmt(margin);
    k.value = worst * margin;
    k.limit = 1.0;
    k.advice = std::isfinite(worst) ? "lower dynamics.dt (the number scales between dt and dt^2) or raise dynamics.mass"
                                    : "with mass 0 a bubble has elastic contacts but no viscous coupling; raise "
                                      "dynamics.mass above 0";
    return {k};
  }

  StepResult step(System& sys, bool energy_at_end) override {
    auto& p = sys.p;
    const std::size_t nm = p.n_mobile;
    StepResult r;
    if (nm == 0) { r.pair = sys.compute_forces(energy_at_end); return r; }
    if (sys.nl.builds() != pattern_build_ || std::size_t(A_.rows()) != nm) build_pattern(sys);
    assemble(sys);
    // Right-hand side m/dt v + F_c with F_c = F + B v: since A v = m/dt v +
    // B v, it is F + A v.
    Eigen::Map<const Eigen::VectorXd> mvx(p.vx.data(), Eigen::Index(nm)), mvy(p.vy.data(), Eigen::Index(nm));
    Eigen::Map<const Eigen::VectorXd> mfx(p.fx.data(), Eigen::Index(nm)), mfy(p.fy.data(), Eigen::Index(nm));
    bx_ = mfx + A_ * mvx;
    by_ = mfy + A_ * mvy;
    cg_.setTolerance(tol_);
    cg_.setMaxIterations(Eigen::Index(max_iter_));
    cg_.compute(A_);
    sx_ = cg_.solveWithGuess(bx_, mvx);
    const bool okx = cg_.info() == Eigen::Success;
    sy_ = cg_.solveWithGuess(by_, mvy);
    const bool oky = cg_.info() == Eigen::Success;
    if (!okx || !oky) {
      r.bad = true;
      r.error = "the implicit viscous solve did not converge in " + std::to_string(max_iter_) +
                " conjugate-gradient iterations to relative residual " + fmt(tol_) +
                (sys.mass == 0 ? " (with mass 0, a bubble or cluster without viscous contact to the walls has no "
                                 "defined velocity: give dynamics.mass > 0)"
                               : " (raise dynamics.cg_max_iterations or dynamics.cg_tolerance)");
      return r;
    }
    double* x = p.x.data(); double* y = p.y.data();
    double* wx = p.vx.data(); double* wy = p.vy.data();
    const double* xr = sys.nl.ref_x(); const double* yr = sys.nl.ref_y();
    const double dt = dt_, vmax2 = v_max_ * v_max_;
    const Domain dom = sys.domain;
    const double* sx = sx_.data(); const double* sy = sy_.data();
    const Top2 disp = parallel_top2(nm, [&](std::size_t i) {
      wx[i] = sx[i];
      wy[i] = sy[i];
      x[i] += dt * wx[i];
      y[i] += dt * wy[i];
      const double ddx = x[i] - xr[i], ddy = y[i] - yr[i];
      return bad_bubble(x[i], y[i], wx[i], wy[i], vmax2, dom) ? kBad : ddx * ddx + ddy * ddy;
    });
    return end_step(sys, disp, energy_at_end);
  }

 private:
  using SpMat = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

  // Sparsity of A for the current list: the diagonal and every listed
  // mobile-mobile pair, both ways. Rebuilt with the list (bubbles may be
  // re-sorted then); values are refilled every step.
  void build_pattern(const System& sys) {
    const std::size_t nm = sys.p.n_mobile, np = sys.nl.pairs();
    const auto* pi = sys.nl.pair_i();
    const auto* pj = sys.nl.pair_j();
    std::vector<Eigen::Triplet<double, int>> t;
    t.reserve(nm + 2 * np);
    for (std::size_t i = 0; i < nm; ++i) t.emplace_back(int(i), int(i), 0.0);
    for (std::size_t q = 0; q < np; ++q)
      if (pi[q] < nm && pj[q] < nm) { t.emplace_back(int(pi[q]), int(pj[q]), 0.0); t.emplace_back(int(pj[q]), int(pi[q]), 0.0); }
    A_.resize(Eigen::Index(nm), Eigen::Index(nm));
    A_.setFromTriplets(t.begin(), t.end());
    A_.makeCompressed();
    auto slot = [&](std::uint32_t row, std::uint32_t col) {
      const int* idx = A_.innerIndexPtr();
      const int a = A_.outerIndexPtr()[row], b = A_.outerIndexPtr()[row + 1];
      return std::uint32_t(std::lower_bound(idx + a, idx + b, int(col)) - idx);
    };
    diag_.resize(nm);
    for (std::size_t i = 0; i < nm; ++i) diag_[i] = slot(std::uint32_t(i), std::uint32_t(i));
    slot_ij_.assign(np, kNone);
    slot_ji_.assign(np, kNone);
    for (std::size_t q = 0; q < np; ++q)
      if (pi[q] < nm && pj[q] < nm) { slot_ij_[q] = slot(pi[q], pj[q]); slot_ji_[q] = slot(pj[q], pi[q]); }
    g_.resize(np);
    pattern_build_ = sys.nl.builds();
  }

  bool implicit_viscous_force(System& sys, const std::vector<double>& vx, const std::vector<double>& vy,
                              std::vector<double>& fx, std::vector<double>& fy) override {
    const std::size_t nm = sys.p.n_mobile;
    if (sys.nl.builds() != pattern_build_ || std::size_t(A_.rows()) != nm) build_pattern(sys);
    assemble(sys);
    const Eigen::Map<const Eigen::VectorXd> ux(vx.data(), Eigen::Index(nm)), uy(vy.data(), Eigen::Index(nm));
    const double md = sys.mass / dt_;  // A = m/dt I + B
    const Eigen::VectorXd bx = A_ * ux - md * ux, by = A_ * uy - md * uy;
    fx.assign(nm, 0.0);
    fy.assign(nm, 0.0);
    for (std::size_t i = 0; i < nm; ++i) { fx[i] = -bx[Eigen::Index(i)]; fy[i] = -by[Eigen::Index(i)]; }
    return true;
  }

  // Values of A = m/dt I + B at the current positions. The coefficients
  // are computed per pair in parallel (each pair its own slot); the sums
  // into the diagonal run serially in list order (a fixed order).
  void assemble(const System& sys) {
    const std::size_t nm = sys.p.n_mobile, np = sys.nl.pairs();
    const auto* pi = sys.nl.pair_i();
    const auto* pj = sys.nl.pair_j();
    const auto& fp = sys.ff.params();
    const auto& p = sys.p;
    double* g = g_.data();
    parallel_for(np, [&](std::size_t q) {
      const std::uint32_t i = pi[q], j = pj[q];
      const double dx = sys.domain.wrap_dx(p.x[i] - p.x[j]), dy = sys.domain.wrap_dy(p.y[i] - p.y[j]);
      const double delta = p.radius[i] + p.radius[j] - std::sqrt(dx * dx + dy * dy);
      g[q] = viscous_coefficient(fp, delta);
    });
    double* val = A_.valuePtr();
    std::fill(val, val + A_.nonZeros(), 0.0);
    const double md = sys.mass / dt_, d0 = md + body_coefficient(fp.body);  // one-body viscous terms on the diagonal
    for (std::size_t i = 0; i < nm; ++i) val[diag_[i]] = d0;
    for (std::size_t q = 0; q < np; ++q) {
      const std::uint32_t i = pi[q], j = pj[q];
      if (i < nm) val[diag_[i]] += g[q];
      if (j < nm) val[diag_[j]] += g[q];
      if (slot_ij_[q] != kNone) { val[slot_ij_[q]] -= g[q]; val[slot_ji_[q]] -= g[q]; }
    }
  }

  static constexpr std::uint32_t kNone = 0xffffffffu;
  double dt_, v_max_, tol_;
  long max_iter_;
  SpMat A_;
  Eigen::ConjugateGradient<SpMat, Eigen::Lower | Eigen::Upper, Eigen::DiagonalPreconditioner<double>> cg_;
  Eigen::VectorXd bx_, by_, sx_, sy_;
  std::vector<double> g_;
  std::vector<std::uint32_t> slot_ij_, slot_ji_, diag_;
  long pattern_build_ = -1;
};

}  // namespace

std::unique_ptr<Integrator> make_integrator(const Scene& s) {
  switch (s.dynamics.scheme()) {
    case IntegratorChoice::crank_nicolson_pc: return std::make_unique<CrankNicolsonPC>(s.dynamics.dt, s.stability.v_max);
    case IntegratorChoice::euler: return std::make_unique<ExplicitEuler>(s.dynamics.dt, s.stability.v_max);
    case IntegratorChoice::implicit_euler: break;
  }
  return std::make_unique<ImplicitEuler>(s.dynamics.dt, s.stability.v_max, s.dynamics.cg_tolerance,
                                         s.dynamics.cg_max_iterations);
}

}  // namespace foamjam
