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

namespace foamjam {
namespace {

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

// A bad bubble (non-finite, escaped or faster than v_max) reports an
// infinite displacement from its step's fused loop: the largest value is
// exact, so the flag survives any reduction order.
constexpr double kBad = std::numeric_limits<double>::infinity();
// Written with comparisons only (|x| <= DBL_MAX is "x finite"), so that it
// vectorises in the integrators' loops.
inline bool bad_bubble(double x, double y, double vx, double vy, double vmax2, const Domain& dom) {
  const double v2 = vx * vx + vy * vy;
  return !(v2 <= vmax2) | dom.escaped(y) | !(std::abs(x) <= std::numeric_limits<double>::max());
}

// The common end of a step: stop on a bad bubble, otherwise refresh the
// list (re-sorting when due) and evaluate forces at the new state.
StepResult end_step(System& sys, const Top2& disp2, bool energy) {
  StepResult r;
  r.bad = disp2.a == kBad;
  if (r.bad) return r;
  sys.refresh_neighbours_known(disp2);
  r.pair = sys.compute_forces(energy);
  return r;
}

// An update loop's post(i) (lane_top2): the start value of bubble i's force
// for the next evaluation (ForceStart). Built per thread by value inside the
// team's phase, so the loop vectorises.
// Body: the scene has one-body terms (ForceStart::body_on); each scheme's
// step is compiled both ways and picks at run time, once per region.
template <bool Body>
struct StartForce {
  ForceStart st;
  double *fx, *fy;
  const double *x, *y, *r, *vx, *vy;
  void operator()(std::size_t i) const { st.set<Body>(x[i], y[i], r[i], vx[i], vy[i], fx[i], fy[i]); }
};

// Per-thread partial results of a team step, one cache line each (two
// threads writing neighbouring slots would share a line).
struct alignas(64) Top2Slot { Top2 v; };

// The two largest values over the team's slots [k0, k0 + n): exact in any
// order, so every thread computes the same result.
inline Top2 combine(const std::vector<Top2Slot>& slots, int k0, int n) {
  Top2 all;
  for (int k = k0; k < k0 + n; ++k) { all.add(slots[std::size_t(k)].v.a); all.add(slots[std::size_t(k)].v.b); }
  return all;
}

// Top2 of a contiguous loop kept in 8 lanes (value k goes to lane k mod 8),
// so the loop body vectorises: each lane keeps the two largest of its
// values, branch-free, and merge() gives the two largest of all (the
// two largest of a set are among the two largest of the lane that holds
// them). A NaN counts as 0, as Top2::add ignores it.
struct LaneTop2 {
  static constexpr int kW = 8;
  alignas(64) double a[kW] = {}, b[kW] = {};
  void add(int l, double v) {
    v = v > 0 ? v : 0.0;
    const double lo = v < a[l] ? v : a[l];
    b[l] = lo > b[l] ? lo : b[l];
    a[l] = v > a[l] ? v : a[l];
  }
  void add_all(const double* v) {
#pragma omp simd
    for (int l = 0; l < kW; ++l) add(l, v[l]);
  }
  Top2 merge() const {
    Top2 t;
    for (int l = 0; l < kW; ++l) { t.add(a[l]); t.add(b[l]); }
    return t;
  }
};

// Runs body(i) -> squared displacement over the mobile range [m0, m1) in
// lanes of 8 and returns the two largest values. Each chunk of 8 is a SIMD
// loop: a body touches only its own index i, so its iterations are
// independent, which the compiler cannot prove through the arrays'
// pointers (it left this loop scalar when only unrolled: the predictor and
// corrector took 20 % of a step at N = 1e3).
// post(i) runs after body(i), in a SIMD loop of its own over the chunk
// (the integrators set the next evaluation's force start values there).
template <class F, class G>
inline Top2 lane_top2(std::size_t m0, std::size_t m1, F&& body, G&& post) {
  LaneTop2 lt;
  std::size_t i = m0;
  for (; i + LaneTop2::kW <= m1; i += LaneTop2::kW) {
    alignas(64) double d[LaneTop2::kW];
#pragma omp simd
    for (int l = 0; l < LaneTop2::kW; ++l) d[l] = body(i + std::size_t(l));
#pragma omp simd
    for (int l = 0; l < LaneTop2::kW; ++l) post(i + std::size_t(l));
    lt.add_all(d);
  }
  for (; i < m1; ++i) { lt.add(0, body(i)); post(i); }
  return lt.merge();
}

// Where a team step left the region: finished, or at a point that needs
// the serial machinery (a list rebuild, or a bad bubble).
enum class Stop { kDone, kRebuildPredicted, kEndStep };

class CrankNicolsonPC final : public Integrator {
 public:
  CrankNicolsonPC(double dt, double v_max) : dt_(dt), v_max_(v_max) {}
  std::string name() const override { return "crank_nicolson_pc"; }
  int force_evaluations_per_step() const override { return 2; }
  std::size_t bytes() const override { return 8 * (ax_.capacity() + ay_.capacity()) + sizeof(Top2Slot) * slots_.capacity(); }

  std::vector<StabilityCheck> stability(const System& sys, const Scene& s) const override {
    std::vector<StabilityCheck> out = {viscous_check(sys, s, dt_)};
    const double m = sys.mass, margin = s.stability.margin;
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
    long done = 0;
    return run_steps(sys, 1, energy_at_end, done);
  }
  StepResult advance(System& sys, long k, long& done) override { return run_steps(sys, k, false, done); }

 private:
  // k steps in as few parallel regions (Team) as the list allows: in each
  // step predictor, barrier, force evaluation at r*, corrector, barrier,
  // force evaluation at r', and a barrier before the next step. A region is
  // left only when the list must be rebuilt (or a bubble is bad); the
  // rebuild runs outside, then the steps continue. One region for many
  // steps saves a fork and a join per step (measured 3-5 us on this VM
  // when its cores are far apart). Each bubble's update is the same formula
  // whichever thread runs it, so the bits depend neither on the team nor on
  // how the steps are grouped. Energy sums (energy_at_end) come from the
  // last step's final evaluation.
  StepResult run_steps(System& sys, long k, bool energy_at_end, long& done) {
    auto& p = sys.p;
    const std::size_t nm = p.n_mobile;
    ax_.resize(nm);
    ay_.resize(nm);
    const int nt = team_threads();
    slots_.resize(2 * std::size_t(nt));
    const double dt = dt_, h = dt / sys.mass, hh = 0.5 * h, hdt = 0.5 * dt;
    const double vmax2 = v_max_ * v_max_;
    const Domain dom = sys.domain;
    Top2 disp_end;
    const ForceStart st0 = sys.force_start();
    // One step on this thread, from its predictor (or, with !predict, from
    // the force evaluation at r* after a rebuild in place). Every thread
    // returns the same Stop: it is decided from the team's combined slots.
    auto phases = [&](const Team& tm, bool predict, bool energy, auto body) -> Stop {
      double* x = p.x.data(); double* y = p.y.data();
      double* vx = p.vx.data(); double* vy = p.vy.data();
      double* fx = p.fx.data(); double* fy = p.fy.data();
      double* ax = ax_.data(); double* ay = ay_.data();
      const double* xr = sys.nl.ref_x();
      const double* yr = sys.nl.ref_y();
      // The mobile bubbles this thread owns (a contiguous index range,
      // close to those whose forces it sums).
      const NeighbourList::Owned own = sys.nl.owned(tm.t, tm.n);
      // Each update loop also sets the start values of the next
      // evaluation's forces, before the barrier it needs anyway (so the
      // evaluation has none of its own; EvalRequest::started).
      const double* rad = p.radius.data();
      const StartForce<decltype(body)::value> start{st0, fx, fy, x, y, rad, vx, vy};
      if (predict) {
        // Predictor, tracking the (squared) displacement since the last build.
        const Top2 mine = lane_top2(own.m0, own.m1, [&](std::size_t i) {
          ax[i] = vx[i] + hh * fx[i];
          ay[i] = vy[i] + hh * fy[i];
          const double vsx = vx[i] + h * fx[i], vsy = vy[i] + h * fy[i];
          x[i] += hdt * (vx[i] + vsx);
          y[i] += hdt * (vy[i] + vsy);
          vx[i] = vsx;
          vy[i] = vsy;
          const double ddx = x[i] - xr[i], ddy = y[i] - yr[i];
          return ddx * ddx + ddy * ddy;
        }, start);
        sys.start_fixed_team(tm);
        slots_[std::size_t(tm.t)].v = mine;
        tm.sync();
        // The list must cover r* too.
        if (!sys.nl.valid_for_squared(combine(slots_, 0, tm.n))) return Stop::kRebuildPredicted;
      }
      sys.compute_forces_team(tm, false, true);
      tm.sync();
      // Corrector, with the state checks fused in.
      const Top2 mine = lane_top2(own.m0, own.m1, [&](std::size_t i) {
        const double vnx = ax[i] + hh * fx[i], vny = ay[i] + hh * fy[i];
        x[i] += hdt * (vnx - vx[i]);
        y[i] += hdt * (vny - vy[i]);
        vx[i] = vnx;
        vy[i] = vny;
        const double ddx = x[i] - xr[i], ddy = y[i] - yr[i];
        return bad_bubble(x[i], y[i], vnx, vny, vmax2, dom) ? kBad : ddx * ddx + ddy * ddy;
      }, start);
      sys.start_fixed_team(tm);
      slots_[std::size_t(nt + tm.t)].v = mine;
      tm.sync();
      const Top2 disp = combine(slots_, nt, tm.n);
      // Rebuilds mid-step (at r*) cannot reorder the bubbles; when they have
      // kept the sort from happening, the step ends with a sorted rebuild
      // (System::keeps_list).
      if (disp.a == kBad || !sys.keeps_list(disp)) {
        if (tm.t == 0) disp_end = disp;
        return Stop::kEndStep;
      }
      sys.compute_forces_team(tm, energy, true);
      return Stop::kDone;
    };
    BusySlot* busy = sys.nl.busy_slots(nt);
    done = 0;
    bool predict = true;  // false: resume the step at r* after a rebuild in place
    // Set by thread 0 before the barrier between two steps, read by all
    // after it: the load balance may decide there (NeighbourList::rebalance),
    // so a thread slowed by the host loses work within a few steps instead
    // of at the next build.
    bool decide = false;
    while (done < k) {
      Stop stop = Stop::kDone;
      long made = done;
      sys.prepare_forces(energy_at_end);
      team_run([&](const Team& tm) {
        long d = done;  // steps completed; every thread counts the same
        bool pr = predict;
        for (;;) {
          const bool e = energy_at_end && d + 1 == k;
          const Stop s = st0.body_on ? phases(tm, pr, e, std::true_type{}) : phases(tm, pr, e, std::false_type{});
          if (s != Stop::kDone) { if (tm.t == 0) stop = s; break; }
          pr = true;
          if (++d == k) break;
          if (tm.t == 0) decide = tm.n > 1 && sys.nl.rebalance_may_decide();
          tm.sync();  // the next predictor reads forces that other threads' strips summed
          if (decide) {
            // Every slot is final until the next sync(): thread 0 reads them
            // all, maybe moves the cut, and the next step runs with it.
            if (tm.t == 0) sys.nl.rebalance();
            tm.sync_quiet();
          }
        }
        if (tm.t == 0) made = d;
      }, busy);
      done = made;
      predict = true;
      if (stop == Stop::kRebuildPredicted) {
        // Rebuild in place (no reordering), then continue from the force
        // evaluation at r*; the forces keep the start values the predictor
        // set (an in-place build moves no bubble).
        sys.refresh_neighbours(false, true);
        predict = false;
      } else if (stop == Stop::kEndStep) {
        StepResult r = end_step(sys, disp_end, energy_at_end && done + 1 == k);
        if (r.bad) return r;
        if (++done == k) return r;
      }
    }
    StepResult r;
    if (energy_at_end) r.pair = sys.force_sums();
    return r;
  }

  double dt_, v_max_;
  std::vector<double> ax_, ay_;
  std::vector<Top2Slot> slots_;
};


// Explicit (forward) Euler, the cheap baseline: one force evaluation a step,
//   r' = r + dt v,   v' = v + dt/m F(r, v).
// First order. Its stability region is the disc |1 + dt lambda| < 1: the
// viscous coupling needs dt*lambda_max/m < 2 as for the reference, and an
// underdamped contact mode (stiffness k, damping c) needs dt < c/k, checked
// per bubble as dt*K_i/B_ii < 1. A contact with no damping at all is
// unstable at any dt.
class ExplicitEuler final : public Integrator {
 public:
  ExplicitEuler(double dt, double v_max) : dt_(dt), v_max_(v_max) {}
  std::string name() const override { return "euler"; }
  int force_evaluations_per_step() const override { return 1; }
  std::size_t bytes() const override { return 0; }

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

  // One parallel region per step (as CrankNicolsonPC): update, barrier,
  // force evaluation; left early only for a rebuild or a bad bubble.
  StepResult step(System& sys, bool energy_at_end) override {
    auto& p = sys.p;
    const double dt = dt_, h = dt / sys.mass;
    const int nt = team_threads();
    slots_.resize(std::size_t(nt));
    const double vmax2 = v_max_ * v_max_;
    const Domain dom = sys.domain;
    Stop stop = Stop::kDone;
    Top2 disp_end;
    const ForceStart st0 = sys.force_start();
    sys.prepare_forces(energy_at_end);
    BusySlot* busy = sys.nl.busy_slots(nt);
    sys.nl.rebalance();  // between steps (no team running): cheap until 20 ms of busy time
    auto update = [&](const Team& tm, auto body) {
      double* x = p.x.data(); double* y = p.y.data();
      double* vx = p.vx.data(); double* vy = p.vy.data();
      double* fx = p.fx.data(); double* fy = p.fy.data();
      const double* xr = sys.nl.ref_x(); const double* yr = sys.nl.ref_y();
      const NeighbourList::Owned own = sys.nl.owned(tm.t, tm.n);
      const double* rad = p.radius.data();
      const StartForce<decltype(body)::value> start{st0, fx, fy, x, y, rad, vx, vy};
      const Top2 mine = lane_top2(own.m0, own.m1, [&](std::size_t i) {
        x[i] += dt * vx[i];
        y[i] += dt * vy[i];
        vx[i] += h * fx[i];
        vy[i] += h * fy[i];
        const double ddx = x[i] - xr[i], ddy = y[i] - yr[i];
        return bad_bubble(x[i], y[i], vx[i], vy[i], vmax2, dom) ? kBad : ddx * ddx + ddy * ddy;
      }, start);
      sys.start_fixed_team(tm);
      slots_[std::size_t(tm.t)].v = mine;
      tm.sync();
      const Top2 disp = combine(slots_, 0, tm.n);
      if (disp.a == kBad || !sys.keeps_list(disp)) {
        if (tm.t == 0) { stop = Stop::kEndStep; disp_end = disp; }
        return;
      }
      sys.compute_forces_team(tm, energy_at_end, true);
    };
    team_run([&](const Team& tm) { st0.body_on ? update(tm, std::true_type{}) : update(tm, std::false_type{}); }, busy);
    if (stop == Stop::kEndStep) return end_step(sys, disp_end, energy_at_end);
    StepResult r;
    if (energy_at_end) r.pair = sys.force_sums();
    return r;
  }

 private:
  double dt_, v_max_;
  std::vector<Top2Slot> slots_;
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
      const double dx = sys.domain.wrap_dx(p.x[i] - p.x[j]), dy = p.y[i] - p.y[j];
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
  const std::string& n = s.dynamics.integrator;
  if (n == "crank_nicolson_pc") return std::make_unique<CrankNicolsonPC>(s.dynamics.dt, s.stability.v_max);
  if (n == "euler") return std::make_unique<ExplicitEuler>(s.dynamics.dt, s.stability.v_max);
  if (n == "implicit_euler")
    return std::make_unique<ImplicitEuler>(s.dynamics.dt, s.stability.v_max, s.dynamics.cg_tolerance, s.dynamics.cg_max_iterations);
  throw InputError("dynamics.integrator", "\"" + n + "\"", "expected \"crank_nicolson_pc\", \"euler\" or \"implicit_euler\"");
}

}  // namespace foamjam
