#pragma once
// Channel box, cell grid and Verlet neighbour list.
//
// Domain: periodic in x with length Lx, open in y (walls are bubbles). The
// minimum-image difference uses std::nearbyint, which is odd-symmetric, so
// wrap(x_i - x_j) == -wrap(x_j - x_i) to the bit (Newton's third law holds
// exactly for every pair).
//
// Neighbour list: a half list (each pair once, at the bubble whose cell
// comes first in the forward stencil), pairs (i, j) grouped by i in cell
// order, built from a cell grid; a pair is listed when d < R_i + R_j +
// range + skin (tested in single precision with a tolerance that can only
// add pairs just beyond, docs/determinism.md). Fixed-fixed pairs are never
// listed. The list stays valid while the two largest displacements since
// the build add up to at most the skin.
//
// Strips: the grid's columns are grouped into an even number of x-strips.
// A pair listed at a bubble of strip s involves only strips s and s+1
// (mod nstrips), so strips of one colour (s even, or s odd) never write the
// same bubble and can run concurrently (ForceField::evaluate_team runs them
// as a pipeline that keeps each force's summation order). Every bubble's
// force is then summed in an order fixed by the strips and the list, never
// by the thread count (docs/determinism.md). Grids narrower than 4 columns
// form one strip.
#include <cmath>
#include <cstdint>
#include <vector>

#include "foamjam/core/parallel.hpp"
#include "foamjam/core/particles.hpp"
#include "foamjam/core/state_io.hpp"
#include "foamjam/geometry/domain.hpp"

namespace foamjam {

class NeighbourList {
 public:
  // Cell-sort the bubbles (mobile among mobile, fixed among fixed), wrap
  // mobile x into [0, Lx), and rebuild the list. Particle order changes.
  void rebuild_sorted(Particles& p, const Domain& box, double range, double skin);
  // Rebuild without reordering (used mid-step, when a state must not move).
  void rebuild(const Particles& p, const Domain& box, double range, double skin);
  // The two largest squared displacements of mobile bubbles since the last
  // build (squares: no square root per bubble; the order is the same).
  Top2 max_displacements2(const Particles& p) const;
  // Two bubbles that were not listed can come within their cutoff only if
  // their displacements since the build add up to more than the skin, so
  // the list is valid while the two largest displacements d1 + d2 <= skin.
  // With Lees-Edwards boundaries the images across y also slide past each
  // other: a pair across them moves by the offset's change since the build
  // on top of its bubbles' displacements (note_shear).
  bool valid_for(double d1, double d2) const { return built_ && d1 + d2 + shear_drift_ <= skin_; }
  bool valid_for_squared(const Top2& t2) const { return valid_for(std::sqrt(t2.a), std::sqrt(t2.b)); }
  bool needs_rebuild(const Particles& p) const;
  bool built() const { return built_; }
  // Moving fixed bubbles (sheared walls, all at the same speed |U/2|): the
  // list then also tracks their displacement since the build, through the
  // first fixed bubble's, and the validity checks include it as one more
  // candidate for the two largest (fixed-fixed pairs are never listed).
  // Sorted builds wrap the fixed bubbles' x into [0, Lx) too.
  void track_fixed(bool on) { track_fixed_ = on; }
  // Canonical sorts (output.frames_exact): within a cell, sorted builds
  // order the bubbles by id instead of by their previous order, so the
  // order after a sorted build depends on the positions and ids alone,
  // not on the run's history (a run started from a frame then continues
  // with the same summation order).
  void canonical_order(bool on) { canonical_ = on; }
  bool tracks_fixed() const { return track_fixed_; }
  double fixed_displacement2(const Particles& p) const {
    if (!track_fixed_ || p.size() == p.n_mobile) return 0.0;
    const double d = p.x[p.n_mobile] - fixed_ref_x_;
    return d * d;
  }
  // Lees-Edwards: the offset's change since the build (the domain's
  // le_offset now against the one the list was built with; less than Lx/2
  // as long as the list is valid).
  void note_shear(const Domain& box) {
    shear_drift_ = std::fabs(Domain::min_image(box.le_offset - shear_ref_, box.Lx, box.inv_Lx));
  }
  // Positions at the last build and the squared displacement that triggers
  // a rebuild, for loops that track displacement themselves.
  const double* ref_x() const { return x_ref_.data(); }
  const double* ref_y() const { return y_ref_.data(); }

  double skin() const { return skin_; }
  std::size_t pairs() const { return pj_.size(); }
  long builds() const { return builds_; }
  long builds_since_sort() const { return builds_ - sorted_at_; }

  // Pairs (pi[q], pj[q]) grouped by strip: strip s owns q in
  // [strip_begin(s), strip_begin(s+1)), in the order of its cells, their
  // bubbles and the forward stencil.
  const std::uint32_t* pair_i() const { return pi_.data(); }
  const std::uint32_t* pair_j() const { return pj_.data(); }
  int strips() const { return nstrips_; }
  // Lees-Edwards boundaries: the pairs across y = 0 (i in the grid's top
  // row of cells, j in its bottom row), listed apart from the strips
  // because they join any two columns; the force loop sums them after all
  // strips, on one thread, in this order (grouped by i in cell order).
  // Empty in every other domain.
  std::size_t boundary_pairs() const { return bpj_.size(); }
  const std::uint32_t* boundary_i() const { return bpi_.data(); }
  const std::uint32_t* boundary_j() const { return bpj_.data(); }
  std::uint32_t strip_begin(int s) const { return strip_pairs_[std::size_t(s)]; }
  // Bubbles of strip s: items()[strip_items_begin(s) .. strip_items_begin(s+1)).
  std::uint32_t strip_items_begin(int s) const { return strip_items_[std::size_t(s)]; }
  const std::uint32_t* items() const { return cell_items_.data(); }
  // Ownership in a team step: thread t of n owns a contiguous run of strip
  // units [u0, u1) (unit u = strips 2u, 2u+1), balanced by pairs plus
  // bubbles (in the shares set by the load balance below), and the bubbles
  // of those strips, items()[k0, k1). The force
  // evaluation and the integrators' loops use the same ownership, so a
  // thread updates the bubbles whose forces it sums: on this project's
  // machine a cache line moving between the two cores costs 50-300 ns, and
  // partitions that disagree made every phase at two threads as slow as
  // the whole phase at one. With one strip (or n = 1) thread 0 owns all.
  // [m0, m1) is the thread's share of the mobile bubbles as one index
  // range, for the integrators' contiguous (vectorised) loops: right after
  // a sorted build it is exactly the mobile bubbles of the owned strips,
  // and between sorts close to it (bubbles drift by less than a few skins).
  struct Owned { int u0, u1; std::uint32_t k0, k1, m0, m1; };
  Owned owned(int t, int n) const;
  // Load balance: the team steps add each thread's busy seconds to these
  // n slots (Team::busy); rebalance() moves the shares of the work weight
  // that owned() gives the threads towards equal busy times (the cores of
  // a virtual machine can run at different speeds, and another process on
  // one core slows one thread for as long as it runs; BENCHMARKS.md). A
  // decision waits for 20 ms of busy time and moves the cut only by more
  // than 2 %. Only the work moves, never a result. Every build calls it;
  // the reference integrator also calls it between steps (a list can last
  // seconds at N = 1e6), and
  // so may any caller at a point where no thread is in a step's phase: no
  // team running, or between two barriers of a team with no thread adding
  // to its slot (Team::sync_quiet).
  BusySlot* busy_slots(int n);
  void rebalance();
  // Thread 0's busy seconds since the last decision (read by thread 0 in a
  // team: its own slot): a decision can be due only from 20 ms on.
  bool rebalance_may_decide() const { return !busy_.empty() && busy_[0].seconds >= kRebalanceBusy; }
  static constexpr double kRebalanceBusy = 0.02;
  std::size_t bytes() const;
  // Everything a restart needs to continue with the same list (and so the
  // same summation order): checkpoints.
  void state(StateIO& a);

 private:
  void build_grid(const Particles& p, const Domain& box, double cell);
  void fill(const Particles& p, const Domain& box, double cutoff_extra);
  void fill_boundary(const Domain& box, float fextra);
  void finish_build(const Particles& p, const Domain& box, double range, double skin);

  std::vector<std::uint32_t> pi_, pj_, strip_pairs_;
  std::vector<std::uint32_t> bpi_, bpj_;  // Lees-Edwards boundary pairs
  double shear_ref_ = 0, shear_drift_ = 0;  // le_offset at the build; its change since
  // Build scratch: pairs per cell-item position, per-thread collected
  // pairs and their offsets, cell-ordered float copies of x, y and the
  // radius plus cutoff (the candidate test).
  std::vector<std::uint32_t> cnt_, totals_;
  std::vector<std::vector<std::uint32_t>> thread_pairs_;
  std::vector<float> fx_, fy_, fr_;
  std::vector<std::uint32_t> strip_items_; // per strip: first position in cell_items_
  std::vector<std::uint32_t> strip_mobile_; // per strip: mobile bubbles in the strips before it
  int nstrips_ = 1;
  std::vector<double> x_ref_, y_ref_;
  // Cell grid: cell_start_[c] .. cell_start_[c+1] index cell_items_.
  std::vector<std::uint32_t> cell_start_, cell_items_, cell_of_;
  std::vector<std::uint32_t> hist_;  // per-thread cell histograms (build scratch)
  std::vector<BusySlot> busy_;       // per thread: busy seconds since the last decision
  std::vector<double> cut_;          // n + 1 cumulative weight shares (0 .. 1) of owned()
  std::vector<std::uint32_t> scratch_u32_;
  std::vector<double> scratch_f64_;
  int ncx_ = 1, ncy_ = 1;
  double y0_ = 0, cwx_ = 1, cwy_ = 1;
  double skin_ = 0;
  bool track_fixed_ = false;
  bool canonical_ = false;
  double fixed_ref_x_ = 0;  // the first fixed bubble's x at the build (track_fixed)
  bool built_ = false;
  long builds_ = 0;
  long sorted_at_ = 0;  // builds_ after the last sorted build
};

}  // namespace foamjam
