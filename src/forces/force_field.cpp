// Dispatch to the pair loop compiled for the scene's term set, over fixed
// blocks of bubbles; per-block partial sums are added in block order, so
// totals are independent of the thread count (no reduction(+) on floats).
#include "foamjam/forces/force_field.hpp"

#include <array>
#include <utility>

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
                    nl.offsets(), nl.indices(), p.fx.data(), p.fy.data(), p.n_mobile, box, &p_};
  unsigned mask = rq.mask & (kTermMaskCount - 1);
  if (!(mask & kAttraction)) mask &= ~kAttractionSmooth;
  const BlockFn fn = rq.energy ? kWithEnergy[mask] : kPlain[mask];
  const std::size_t nm = p.n_mobile;
  const std::size_t nblocks = (nm + kBlock - 1) / kBlock;
  if (rq.energy) partial_.assign(nblocks, PairSums{});
  PairSums* part = rq.energy ? partial_.data() : nullptr;
  const bool drive = rq.drive && p_.drive;
  const double Fp = p_.F_p, H = p_.H;
  double* fx = p.fx.data();
  const double* x = p.x.data();
#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < nblocks; ++b) {
    const std::size_t i0 = b * kBlock, i1 = std::min(nm, i0 + kBlock);
    fn(c, i0, i1, part ? part + b : nullptr);
    if (drive)
      for (std::size_t i = i0; i < i1; ++i)
        if (box.wrap_x(x[i]) < H) fx[i] += Fp;
  }
  if (rq.fixed && p.size() > nm) {
    const std::size_t nf = p.size() - nm;
    const std::size_t fb = (nf + kBlock - 1) / kBlock;
#pragma omp parallel for schedule(static)
    for (std::size_t b = 0; b < fb; ++b) {
      const std::size_t i0 = nm + b * kBlock, i1 = std::min(p.size(), i0 + kBlock);
      kPlain[mask](c, i0, i1, nullptr);
    }
  }
  PairSums total;
  if (rq.energy) {
    for (const auto& s : partial_) total.add(s);
    total.contacts /= 2;
    total.band_pairs /= 2;
  }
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
