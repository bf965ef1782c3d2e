// Dispatch to the pair loop compiled for the scene's term set, over the
// neighbour list's coloured strips; per-strip partial sums are added in
// strip order, so totals are independent of the thread count (no
// reduction(+) on floats).
#include "foamjam/forces/force_field.hpp"

#include <array>
#include <utility>

#include "foamjam/core/parallel.hpp"
#include "forces/pair_loop.hpp"

namespace foamjam {
namespace {

using BlockFn = void (*)(const detail::LoopCtx&, std::size_t, std::size_t, PairSums*);

template <std::size_t... M>
constexpr std::array<BlockFn, sizeof...(M)> make_table(std::index_sequence<M...>, std::false_type) {
  return {&detail::pair_block<unsigned(M), false>...};
}
template <std::size_t... M>
constexpr std::array<BlockFn, sizeof...(M)> make_table(std::index_sequence<M...>, std::true_type) {
  return {&detail::pair_block<unsigned(M), true>...};
}
constexpr auto kPlain = make_table(std::make_index_sequence<kTermMaskCount>{}, std::false_type{});
constexpr auto kWithEnergy = make_table(std::make_index_sequence<kTermMaskCount>{}, std::true_type{});

}  // namespace

PairSums ForceField::evaluate(Particles& p, const Box& box, const NeighbourList& nl,
                              const EvalRequest& rq) const {
  detail::LoopCtx c{p.x.data(), p.y.data(), p.vx.data(), p.vy.data(), p.radius.data(), p.id.data(),
                    nl.pair_i(), nl.pair_j(), p.fx.data(), p.fy.data(), p.n_mobile, box, &p_};
  unsigned mask = rq.mask & (kTermMaskCount - 1);
  if (!(mask & kAttraction)) mask &= ~kAttractionSmooth;
  const BlockFn fn = rq.energy ? kWithEnergy[mask] : kPlain[mask];
  const std::size_t n = p.size(), nm = p.n_mobile;
  const int ns = nl.strips();
  if (rq.energy) partial_.assign(std::size_t(ns), PairSums{});
  PairSums* part = rq.energy ? partial_.data() : nullptr;
  const bool drive = rq.drive && p_.drive;
  const double Fp = p_.F_p, H = p_.H;
  double* fx = p.fx.data();
  double* fy = p.fy.data();
  const double* x = p.x.data();
  auto strip = [&](int s) {
    fn(c, nl.strip_begin(s), nl.strip_begin(s + 1), part ? part + s : nullptr);
  };
  if (ns == 1 || one_thread()) {
    // Serial: the same strips in the same colour order as below.
    std::fill(fx, fx + n, 0.0);
    std::fill(fy, fy + n, 0.0);
    for (int colour = 0; colour < std::min(ns, 2); ++colour)
      for (int s = colour; s < ns; s += (ns == 1 ? 1 : 2)) strip(s);
    if (drive)
      for (std::size_t i = 0; i < nm; ++i)
        if (box.wrap_x(x[i]) < H) fx[i] += Fp;
    PairSums total;
    if (rq.energy)
      for (const auto& s : partial_) total.add(s);
    return total;
  }
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) fx[i] = fy[i] = 0.0;
    // Even strips, then odd strips: within a colour no two strips write
    // the same bubble (implicit barrier after each loop).
    for (int colour = 0; colour < 2; ++colour) {
#pragma omp for schedule(static)
      for (int s = colour; s < ns; s += 2) strip(s);
    }
    if (drive) {
#pragma omp for schedule(static)
      for (std::size_t i = 0; i < nm; ++i)
        if (box.wrap_x(x[i]) < H) fx[i] += Fp;
    }
  }
  PairSums total;
  if (rq.energy)
    for (const auto& s : partial_) total.add(s);  // strip order: fixed
  return total;
}

double ForceField::drive_power(const Particles& p, const Box& box) const {
  if (!p_.drive) return 0;
  double s = 0;  // serial: a fixed order (called only at observable cadence)
  for (std::size_t i = 0; i < p.n_mobile; ++i)
    if (box.wrap_x(p.x[i]) < p_.H) s += p_.F_p * p.vx[i];
  return s;
}

long ForceField::driven_count(const Particles& p, const Box& box) const {
  long n = 0;
  for (std::size_t i = 0; i < p.n_mobile; ++i) n += box.wrap_x(p.x[i]) < p_.H;
  return n;
}

}  // namespace foamjam
