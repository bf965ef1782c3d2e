// Dispatch to the pair loop compiled for the scene's term set, over the
// neighbour list's coloured strips; per-strip partial sums are added in
// strip order, so totals are independent of the thread count (no
// reduction(+) on floats).
#include "foamjam/forces/force_field.hpp"

#include <array>
#include <cmath>
#include <utility>

#include "foamjam/core/parallel.hpp"
#include "forces/pair_loop.hpp"

namespace foamjam {
namespace {

using BlockFn = void (*)(const detail::LoopCtx&, std::size_t, std::size_t, PairSums*);

// The pair loop is compiled once per canonical mask (term_mask's values:
// no variant bit of a law that is off), with and without energies; a
// table indexed by any mask points at its canonical entry.
constexpr std::size_t kCanonicalCount = [] {
  std::size_t n = 0;
  for (unsigned m = 0; m < kTermMaskCount; ++m) n += canonical_mask(m) == m;
  return n;
}();
constexpr std::array<unsigned, kCanonicalCount> kCanonical = [] {
  std::array<unsigned, kCanonicalCount> a{};
  std::size_t n = 0;
  for (unsigned m = 0; m < kTermMaskCount; ++m)
    if (canonical_mask(m) == m) a[n++] = m;
  return a;
}();
template <bool E, std::size_t... K>
constexpr std::array<BlockFn, kTermMaskCount> make_table(std::index_sequence<K...>) {
  constexpr std::array<BlockFn, kCanonicalCount> fns = {&detail::pair_block<kCanonical[K], E>...};
  std::array<BlockFn, kTermMaskCount> t{};
  for (unsigned m = 0; m < kTermMaskCount; ++m)
    for (std::size_t k = 0; k < kCanonicalCount; ++k)
      if (kCanonical[k] == canonical_mask(m)) t[m] = fns[k];
  return t;
}
constexpr auto kPlain = make_table<false>(std::make_index_sequence<kCanonicalCount>{});
constexpr auto kWithEnergy = make_table<true>(std::make_index_sequence<kCanonicalCount>{});

}  // namespace

// One partial sum per strip, and one for the Lees-Edwards boundary pairs.
void ForceField::prepare(const NeighbourList& nl, bool energy) const {
  if (energy) partial_.assign(std::size_t(nl.strips()) + 1, PairSums{});
}

PairSums ForceField::energy_total() const {
  PairSums total;
  for (const auto& s : partial_) total.add(s);  // strip order: fixed
  return total;
}

PairSums ForceField::evaluate(Particles& p, const Domain& box, const NeighbourList& nl, const EvalRequest& rq) const {
  prepare(nl, rq.energy);
  team_run([&](const Team& tm) { evaluate_team(p, box, nl, rq, tm); });
  return rq.energy ? energy_total() : PairSums{};
}

void ForceField::evaluate_team(Particles& p, const Domain& box, const NeighbourList& nl, const EvalRequest& rq,
                               const Team& tm) const {
  detail::LoopCtx c{p.x.data(), p.y.data(), p.vx.data(), p.vy.data(), p.radius.data(),
                    nl.pair_i(), nl.pair_j(), p.fx.data(), p.fy.data(), p.n_mobile, box, &p_};
  const unsigned mask = rq.mask & (kTermMaskCount - 1);
  const BlockFn fn = rq.energy ? kWithEnergy[mask] : kPlain[mask];
  const std::size_t nm = p.n_mobile;
  const int ns = nl.strips();
  PairSums* part = rq.energy ? partial_.data() : nullptr;
  auto strip = [&](int s) { fn(c, nl.strip_begin(s), nl.strip_begin(s + 1), part ? part + s : nullptr); };
  // Lees-Edwards: the pairs across y join any two columns, so they come
  // after every strip's (a barrier), on thread 0, in the list's order.
  auto boundary = [&]() {
    if (nl.boundary_pairs() == 0) return;
    detail::LoopCtx cb = c;
    cb.pi = nl.boundary_i();
    cb.pj = nl.boundary_j();
    fn(cb, 0, nl.boundary_pairs(), part ? part + ns : nullptr);
  };
  // The order of the strips. Even strip 2u writes only strips 2u and
  // 2u+1, odd strip 2u+1 only 2u+1 and 2u+2 (mod the strip count). Every
  // bubble of an even strip 2u receives its own strip's pairs before those
  // of odd strip 2u-1, every bubble of an odd strip 2u+1 those of even
  // strip 2u before its own: that order, fixed by the strips alone, is
  // each force's summation order. A thread owning units [u0, u1) (unit u =
  // strips 2u, 2u+1) keeps it with the pipeline
  //   E(2u0), E(2u0+2), O(2u0+1), E(2u0+4), O(2u0+3), ..., O(2u1-3)
  // then, after a barrier (the next thread must have run its first even
  // strip, E(2u1)), O(2u1-1), its only strip writing the next thread's
  // bubbles. The pipeline touches each column of bubbles once (four
  // columns at a time), where all even strips then all odd ones read every
  // column twice, and has one barrier fewer (measured: 2-3 % faster at N =
  // 1e5 on one thread, no change at 1e4; BENCHMARKS.md). One thread runs
  // the same sequence (its Team owns everything and sync() is free), so
  // the bits do not depend on the thread count.
  // (A dynamic schedule over units is just as deterministic but measured
  // 2x slower at N = 1e4: contiguous runs keep each thread's bubbles in its
  // own cache; BENCHMARKS.md.)
  auto pipeline = [&](int u0, int u1) {
    for (int u = u0; u < u1; ++u) {
      strip(2 * u);
      if (u > u0) strip(2 * u - 1);
    }
  };
  if (ns == 1) {
    if (tm.t != 0) return;
    start_range(p, box, rq.drive, 0, nm);
    for (std::size_t i = nm; i < p.size(); ++i) { p.fx[i] = 0.0; p.fy[i] = 0.0; }
    strip(0);
    boundary();
    return;
  }
  const NeighbourList::Owned own = nl.owned(tm.t, tm.n);
  if (!rq.started) {
    start_team(p, box, nl, rq.drive, tm);
    tm.sync();
  }
  pipeline(own.u0, own.u1);
  tm.sync();
  if (own.u1 > own.u0) strip(2 * own.u1 - 1);
  if (nl.boundary_pairs() > 0) {
    tm.sync();
    if (tm.t == 0) boundary();
  }
}

// Every force starts from the drive (or zero), then receives its pair
// contributions: first from the even strips, then from the odd ones. The
// start values are set over index ranges (contiguous, vectorised): mobile
// bubbles [m0, m1) of this thread (NeighbourList::Owned) and its share of
// the fixed ones (start_fixed_team). With more than one thread a barrier
// then separates them from the pair phases, since an index range is not
// exactly the owned strips' bubbles between sorts.
void ForceField::start_range(Particles& p, const Domain& box, bool drive, std::size_t m0, std::size_t m1) const {
  double* fx = p.fx.data();
  double* fy = p.fy.data();
  const double* x = p.x.data();
  const double* y = p.y.data();
  const double* r = p.radius.data();
  const double* vx = p.vx.data();
  const double* vy = p.vy.data();
  const ForceStart st = start(box, drive);
  with_extras(st, [&](auto extras) {
    for (std::size_t i = m0; i < m1; ++i) st.set<decltype(extras)::value>(x[i], y[i], r[i], vx[i], vy[i], fx[i], fy[i]);
  });
}

void ForceField::start_fixed_team(Particles& p, const NeighbourList& nl, const Team& tm) const {
  if (nl.strips() == 1) return;  // evaluate_team's one-strip path sets them all
  const std::size_t nm = p.n_mobile;
  const auto [f0, f1] = tm.range(p.size() - nm);
  for (std::size_t i = nm + f0; i < nm + f1; ++i) { p.fx[i] = 0.0; p.fy[i] = 0.0; }
}

void ForceField::start_team(Particles& p, const Domain& box, const NeighbourList& nl, bool drive, const Team& tm) const {
  if (nl.strips() == 1) return;  // evaluate_team's one-strip path sets them all
  const NeighbourList::Owned own = nl.owned(tm.t, tm.n);
  start_range(p, box, drive, own.m0, own.m1);
  start_fixed_team(p, nl, tm);
}

double ForceField::drive_power(const Particles& p, const Domain& box) const {
  if (!p_.drive) return 0;
  double s = 0;  // serial: a fixed order (called only at observable cadence)
  for (std::size_t i = 0; i < p.n_mobile; ++i)
    if (box.wrap_x(p.x[i]) < p_.edge) s += p_.F_p * p.vx[i];
  return s;
}

long ForceField::driven_count(const Particles& p, const Domain& box) const {
  long n = 0;
  for (std::size_t i = 0; i < p.n_mobile; ++i) n += box.wrap_x(p.x[i]) < p_.edge;
  return n;
}

BackstopForce ForceField::backstop_force(const Particles& p, const Domain& box) const {
  BackstopForce s;  // serial: a fixed order (observables cadence)
  const BoundaryForces& bnd = p_.boundary;
  for (std::size_t i = 0; i < p.n_mobile; ++i) {
    bnd.walls.react(box, p.x[i], p.y[i], p.radius[i], s);
    bnd.for_each_bit([&](const auto& b) { if (b.on()) b.react(box, p.x[i], p.y[i], p.radius[i], s); });
  }
  return s;
}

std::array<double, kBodyTerms> ForceField::body_power(const Particles& p, const Domain& box) const {
  std::array<double, kBodyTerms> s{};
  if (!any_on(p_.body)) return s;
  for (std::size_t i = 0; i < p.n_mobile; ++i) {  // serial: a fixed order (observables cadence)
    const auto f = body_forces(p_.body, p.y[i] - box.mid_y(), p.vx[i], p.vy[i]);
    for (std::size_t k = 0; k < kBodyTerms; ++k) s[k] += f[k][0] * p.vx[i] + f[k][1] * p.vy[i];
  }
  return s;
}

long ForceField::inlet_count(const Particles& p, const Domain& box) const {
  long n = 0;
  for (std::size_t i = 0; i < p.n_mobile; ++i) n += box.wrap_x(p.x[i]) < p_.H;
  return n;
}

}  // namespace foamjam
