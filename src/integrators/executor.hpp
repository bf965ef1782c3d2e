#pragma once
// Private: the executor of the explicit schemes. A scheme is a list of
// per-bubble kernels, each followed by one force evaluation; everything
// else a step needs is here, written once for every scheme: the team
// region across many steps, the start values of each evaluation's forces
// (set in the kernels' own loops), each bubble's displacement since the
// list was built, the bad-bubble check, the neighbour-list decisions
// (rebuild in place mid-step, or at the end of the step), the energy sums
// and the load balance between the team's threads.
//
// A scheme provides
//   static constexpr int kStages;            // kernels (= force evaluations) a step
//   void bind(const System& sys);            // before a run: scratch sized, constants set
//   std::size_t bytes() const;               // its scratch memory
//   template <int S> auto kernel(const StepState& st);
//     // a functor k(i) that updates mobile bubble i from the forces the
//     // previous evaluation left (and the scheme's scratch); it touches
//     // index i only, so the executor runs it in SIMD lanes.
// The last kernel ends the step: the bad-bubble check follows it and the
// list may be rebuilt (System::keeps_list). An earlier kernel's positions
// must stay within the list's skin (NeighbourList::valid_for_squared);
// when they do not, the list is rebuilt in place (no bubble moves, so the
// start values already set stay right) and the step resumes at that
// kernel's force evaluation.
//
// Why it is exact for any team and grouping: each bubble's update is its
// kernel's formula whichever thread runs it, the force evaluation has a
// fixed summation order (neighbours.hpp), and every decision is taken
// from values combined exactly (the two largest displacements), so every
// thread takes it alike.
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "foamjam/core/parallel.hpp"
#include "foamjam/integrators/integrator.hpp"

namespace foamjam::detail {

// A bad bubble (non-finite, escaped or faster than v_max) reports an
// infinite displacement from its step's fused loop: the largest value is
// exact, so the flag survives any reduction order.
inline constexpr double kBad = std::numeric_limits<double>::infinity();
// Written with comparisons only (|x| <= DBL_MAX is "x finite"), so that it
// vectorises in the update loops.
inline bool bad_bubble(double x, double y, double vx, double vy, double vmax2, const Domain& dom) {
  const double v2 = vx * vx + vy * vy;
  return !(v2 <= vmax2) | dom.escaped(y) | !(std::abs(x) <= std::numeric_limits<double>::max());
}

// The common end of a step outside a team: stop on a bad bubble, otherwise
// refresh the list (re-sorting when due) and evaluate forces at the new
// state.
inline StepResult end_step(System& sys, const Top2& disp2, bool energy) {
  StepResult r;
  r.bad = disp2.a == kBad;
  if (r.bad) return r;
  sys.refresh_neighbours_known(disp2);
  r.pair = sys.compute_forces(energy);
  return r;
}

// An update loop's post(i) (lane_top2): the start value of bubble i's force
// for the next evaluation (ForceStart). Built per thread by value inside the
// team's phase, so the loop vectorises. E: the extras of the force start
// (ForceStart::extras: the one-body terms, the acting boundaries); each
// step is compiled per mask and picks at run time, once per region. The
// boundaries pushed per chunk (BoundaryForces::kChunkBits) are left out of
// the per-bubble loop and added by chunk() (ForceStart::set_chunk).
template <unsigned E>
struct StartForce {
  static constexpr unsigned kPer = E & ~BoundaryForces::kChunkBits;
  ForceStart st;
  double *fx, *fy;
  const double *x, *y, *r, *vx, *vy;
  // Inlined always: a call left in the post loop keeps it scalar.
  __attribute__((always_inline)) void operator()(std::size_t i) const {
    st.set<kPer>(x[i], y[i], r[i], vx[i], vy[i], fx[i], fy[i]);
  }
  // After operator() over the chunk [i0, i0 + n).
  template <int n>
  __attribute__((always_inline)) void chunk(std::size_t i0) const {
    if constexpr ((E & BoundaryForces::kChunkBits) != 0) st.set_chunk<E, n>(i0, x, y, r, fx, fy);
  }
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
// pointers (it leaves the loop scalar when only unrolled).
// post(i) runs after body(i), in a SIMD loop of its own over the chunk
// (the executor sets the next evaluation's force start values there), then
// post.chunk<n>(first index) once per chunk of n.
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
    post.template chunk<LaneTop2::kW>(i);
    lt.add_all(d);
  }
  for (; i < m1; ++i) { lt.add(0, body(i)); post(i); post.template chunk<1>(i); }
  return lt.merge();
}

// The arrays a kernel updates (the mobile bubbles come first).
struct StepState {
  double *x, *y, *vx, *vy, *fx, *fy;
};

// The executor, in named stages. A region of the team runs steps until one
// needs the serial machinery (run_region); each step folds over the
// scheme's kernels (one_step), and each kernel is
//   integrate           its update loop, which also sets the start values
//                       of the next evaluation's forces (ForceStart),
//   move_walls          the sheared walls' fixed bubbles, at the first kernel,
//   check_displacement  the team's two largest displacements against the
//                       list's skin (or, at the last kernel, the bad-bubble
//                       check and System::keeps_list),
//   evaluate            the force evaluation.
// Outside the region: rebuild_and_resume (a rebuild in place, then the
// step goes on at that kernel's evaluation) and end_step (a rebuild that
// may sort, and the evaluation at the new state).
template <class Scheme>
class TeamStepper {
 public:
  std::size_t bytes() const { return sizeof(Top2Slot) * slots_.capacity(); }

  // Up to k steps of the scheme, the same bits as k runs of one step;
  // done = the steps completed. Energy sums (energy_at_end) come from the
  // last step's final evaluation. A bad bubble ends it early.
  StepResult run(System& sys, Scheme& sc, long k, bool energy_at_end, long& done, double v_max) {
    static_assert(Scheme::kStages >= 1);
    sc.bind(sys);
    Context c{sys, sc, team_threads(), v_max * v_max, sys.domain, sys.force_start(), sys.nl.tracks_fixed(),
              sys.domain.lees_edwards, sys.p.n_mobile, sys.p.size() - sys.p.n_mobile, Top2{}, 0};
    slots_.resize(std::size_t(Scheme::kStages) * std::size_t(c.nt));
    done = 0;
    int first = 0;
    while (done < k) {
      const Stop stop = run_region(c, k, energy_at_end, done, first);
      first = 0;
      if (stop == Stop::kRebuild) {
        first = rebuild_and_resume(c);
      } else if (stop == Stop::kEndStep) {
        StepResult r = end_step(sys, c.disp_end, energy_at_end && done + 1 == k);
        if (r.bad) return r;
        if (++done == k) return r;
      }
    }
    StepResult r;
    if (energy_at_end) r.pair = sys.force_sums();
    return r;
  }

 private:
  // Where a team step left the region: finished, at a kernel whose
  // positions need a rebuild in place, or at a step end that needs the
  // serial machinery (a list rebuild, or a bad bubble).
  enum class Stop { kDone, kRebuild, kEndStep };

  // What every stage of a run reads, set once before its first region.
  struct Context {
    System& sys;
    Scheme& sc;
    int nt;             // the team's threads
    double vmax2;       // v_max^2 of the bad-bubble check
    Domain dom;
    ForceStart st0;     // the force start values' constants
    bool moving;        // fixed bubbles move (sheared walls)
    bool sheared;       // Lees-Edwards boundaries: the images' offset moves
    std::size_t nm, nfixed;
    // Written by thread 0 when a region stops, read after it.
    Top2 disp_end;      // with Stop::kEndStep: the step's displacements
    int stop_stage = 0; // with Stop::kRebuild: the kernel whose positions left the skin
  };

  // What one thread's step reads: the arrays, the list's reference
  // positions, its own mobile range and its force start functor.
  template <unsigned E>
  struct ThreadStep {
    StepState st;
    const double *xr, *yr;
    NeighbourList::Owned own;
    StartForce<E> start;
  };

  // Steps from `done` (the first from kernel `first`) until k are done or
  // one stops; done = the steps completed.
  Stop run_region(Context& c, long k, bool energy_at_end, long& done, int first) {
    Stop stop = Stop::kDone;
    long made = done;
    // Set by thread 0 before the barrier between two steps, read by all
    // after it: the load balance may decide there (NeighbourList::rebalance),
    // so a thread slowed by the host loses work within a few steps instead
    // of at the next build.
    bool decide = false;
    c.sys.prepare_forces(energy_at_end);
    team_run([&](const Team& tm) {
      long d = done;  // steps completed; every thread counts the same
      int f = first;
      for (;;) {
        const bool e = energy_at_end && d + 1 == k;
        const Stop s = with_extras(c.st0, [&](auto extras) { return one_step<decltype(extras)::value>(c, tm, f, e); });
        if (s != Stop::kDone) { if (tm.t == 0) stop = s; break; }
        f = 0;
        if (++d == k) break;
        if (tm.t == 0) decide = tm.n > 1 && c.sys.nl.rebalance_may_decide();
        tm.sync();  // the next kernel reads forces that other threads' strips summed
        if (decide) {
          // Every slot is final until the next sync(): thread 0 reads them
          // all, maybe moves the cut, and the next step runs with it.
          if (tm.t == 0) c.sys.nl.rebalance();
          tm.sync_quiet();
        }
      }
      if (tm.t == 0) made = d;
    }, c.sys.nl.busy_slots(c.nt));
    done = made;
    return stop;
  }

  // One step on this thread from kernel `first` (0; after a rebuild in
  // place at kernel R, R + 1: kernels up to R are done, R's evaluation
  // is next). Every thread returns the same Stop: it is decided from the
  // team's combined slots.
  template <unsigned E>
  Stop one_step(Context& c, const Team& tm, int first, bool energy) {
    Particles& p = c.sys.p;
    const StepState st{p.x.data(), p.y.data(), p.vx.data(), p.vy.data(), p.fx.data(), p.fy.data()};
    // Each kernel's loop also sets the start values of the next
    // evaluation's forces, before the barrier it needs anyway (so the
    // evaluation has none of its own; EvalRequest::started). The mobile
    // bubbles this thread owns are a contiguous index range, close to
    // those whose forces it sums.
    const ThreadStep<E> ts{st, c.sys.nl.ref_x(), c.sys.nl.ref_y(), c.sys.nl.owned(tm.t, tm.n),
                           StartForce<E>{c.st0, st.fx, st.fy, st.x, st.y, p.radius.data(), st.vx, st.vy}};
    Stop s = Stop::kDone;
    [&]<int... S>(std::integer_sequence<int, S...>) {
      (kernel_stage<S>(c, tm, ts, first, energy, s) && ...);
    }(std::make_integer_sequence<int, Scheme::kStages>{});
    return s;
  }

  // Kernel S of a step and its force evaluation; false when the step stops
  // here (s says why).
  template <int S, unsigned E>
  bool kernel_stage(Context& c, const Team& tm, const ThreadStep<E>& ts, int first, bool energy, Stop& s) {
    constexpr bool last = S + 1 == Scheme::kStages;
    if (S >= first) {
      const Top2 mine = integrate<S>(c, ts);
      c.sys.start_fixed_team(tm);
      if (c.moving && S == 0) move_walls(c, tm, ts.st);
      // The images' offset, like the walls, at the time of the step's
      // evaluations (t + dt); the evaluations' loops read it after the
      // barrier below, the list's validity check too.
      if (c.sheared && S == 0 && tm.t == 0) c.sys.advance_shear(c.sc.dt);
      slots_[std::size_t(S * c.nt + tm.t)].v = mine;
      tm.sync();
      if (!check_displacement<S>(c, tm, s)) return false;
    } else if (S + 1 != first) {
      return true;  // done before the rebuild
    }
    c.sys.compute_forces_team(tm, last && energy, true);
    if constexpr (!last) tm.sync();  // the next kernel reads forces that other threads' strips summed
    return true;
  }

  // Kernel S over this thread's mobile bubbles, setting the next
  // evaluation's start values; the two largest squared displacements since
  // the list was built (kBad for a bad bubble at the last kernel).
  // Never inlined: in a function of its own the loops stay within the
  // inliner's budget, and every mask's loops vectorise (folded into the
  // step, the obstacle's did not).
  template <int S, unsigned E>
  __attribute__((noinline)) Top2 integrate(const Context& c, const ThreadStep<E>& ts) {
    constexpr bool last = S + 1 == Scheme::kStages;
    // Local copies (the kernel, the start values' pointers), which the
    // compiler keeps in registers: through a reference they would be
    // reloaded each iteration and the loop left scalar.
    const auto kern = c.sc.template kernel<S>(ts.st);
    const auto post = ts.start;
    const double *x = ts.st.x, *y = ts.st.y, *vx = ts.st.vx, *vy = ts.st.vy;
    const double *xr = ts.xr, *yr = ts.yr;
    const double vmax2 = c.vmax2;
    const Domain dom = c.dom;
    return lane_top2(ts.own.m0, ts.own.m1, [&](std::size_t i) {
      kern(i);
      const double ddx = x[i] - xr[i], ddy = y[i] - yr[i];
      const double d2 = ddx * ddx + ddy * ddy;
      if constexpr (last) return bad_bubble(x[i], y[i], vx[i], vy[i], vmax2, dom) ? kBad : d2;
      else return d2;
    }, post);
  }

  // Sheared walls: the first kernel moves the fixed bubbles to the time of
  // the step's evaluations (t + dt for both schemes), each thread its
  // share; their displacement joins the mobile ones' after the barrier.
  void move_walls(const Context& c, const Team& tm, const StepState& st) {
    const auto [f0, f1] = tm.range(c.nfixed);
    for (std::size_t i = c.nm + f0; i < c.nm + f1; ++i) st.x[i] += c.sc.dt * st.vx[i];
  }

  // After kernel S's barrier: the team's displacements decide alike on
  // every thread whether the step goes on (true), or stops for a rebuild in
  // place (an earlier kernel out of the skin) or for the serial step end
  // (the last kernel: a bad bubble, or a list that must be rebuilt).
  template <int S>
  bool check_displacement(Context& c, const Team& tm, Stop& s) {
    Top2 disp = combine(slots_, S * c.nt, tm.n);
    if (c.moving) disp.add(c.sys.nl.fixed_displacement2(c.sys.p));
    if constexpr (S + 1 != Scheme::kStages) {
      if (!c.sys.nl.valid_for_squared(disp)) {
        if (tm.t == 0) c.stop_stage = S;
        s = Stop::kRebuild;
        return false;
      }
    } else if (disp.a == kBad || !c.sys.keeps_list(disp)) {
      // Rebuilds mid-step cannot reorder the bubbles; when they have kept
      // the sort from happening, the step ends with a sorted rebuild
      // (System::keeps_list).
      if (tm.t == 0) c.disp_end = disp;
      s = Stop::kEndStep;
      return false;
    }
    return true;
  }

  // Rebuild in place (no reordering); the step continues from the stopped
  // kernel's force evaluation (the returned first kernel), and the forces
  // keep the start values its loop set (an in-place build moves no bubble).
  static int rebuild_and_resume(Context& c) {
    c.sys.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now);
    return c.stop_stage + 1;
  }

  std::vector<Top2Slot> slots_;
};

}  // namespace foamjam::detail
