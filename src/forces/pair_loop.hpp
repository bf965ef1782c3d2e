#pragma once
// Private: the one neighbour loop. For each bubble i of a block it walks i's
// neighbour list in order, evaluates the enabled terms (template mask M) and
// writes only fx[i], fy[i].
//
// Why it is exact: each pair is evaluated from both sides from differences
// with an odd-symmetric wrap, so the two evaluations are exact negations
// (Newton's third law to the bit). Why it is deterministic: the per-pair
// force is one branch-free formula (pair_force) used by every path; the
// compiler may evaluate it for several pairs at once in SIMD lanes (IEEE
// add, mul, div, sqrt, round give the same bits in any lane, and FMA
// contraction is off), and the contributions are then added to f_i one by
// one in list order. The sum order never depends on vector width or threads.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "foamjam/forces/force_field.hpp"

namespace foamjam::detail {

struct LoopCtx {
  const double *x, *y, *vx, *vy, *R;
  const std::uint32_t* id;
  const std::uint32_t *off, *nb;
  double *fx, *fy;
  std::size_t n_mobile;
  Box box;
  const ForceParams* p;
};

// Constants of the enabled terms, hoisted out of the loop.
struct PairConsts {
  double range, F0, ka0, eps, inv_eps2, bc, be, eta, eps_v, Lx, inv_Lx;
  explicit PairConsts(const LoopCtx& c) {
    const ForceParams& p = *c.p;
    range = p.range;
    F0 = p.repulsion.F0;
    ka0 = p.attraction.alpha * p.attraction.F0;
    eps = p.attraction.eps; inv_eps2 = 1.0 / (eps * eps);
    bc = p.viscous.b;
    be = p.viscous_extended.b; eta = p.viscous_extended.eta; eps_v = p.viscous_extended.eps_v;
    Lx = c.box.Lx; inv_Lx = c.box.inv_Lx;
  }
};

// Pair geometry and force on i from j, branch-free. `sgn` gives the
// direction for coincident centres (d = 0): +1 or -1, antisymmetric in (i, j).
struct PairOut {
  double fx, fy;        // force on i
  double delta, inv_Rs; // for the energy path
  double g, dvx, dvy;   // viscous coefficient and relative velocity
  bool in;              // within reach (delta >= -range)
};

template <unsigned M>
inline PairOut pair_force(const PairConsts& k, double dx, double dy, double Rs, double dvx, double dvy, double sgn) {
  constexpr bool kRep = M & kRepulsion, kAtt = M & kAttraction, kSmooth = M & kAttractionSmooth;
  constexpr bool kVis = M & kViscous, kExt = M & kViscousExtended;
  PairOut o;
  dx -= k.Lx * std::nearbyint(dx * k.inv_Lx);
  const double r2 = dx * dx + dy * dy;
  const double reach = Rs + k.range;
  o.in = r2 <= reach * reach;
  const double d = std::sqrt(r2);
  const bool pos = d > 0;
  const double ds = pos ? d : 1.0;
  const double q = 1.0 / (Rs * ds);   // one division gives both reciprocals
  const double inv_d = Rs * q;
  o.inv_Rs = ds * q;
  const double delta = Rs - d;
  o.delta = delta;
  const double nx = pos ? dx * inv_d : sgn;
  const double ny = pos ? dy * inv_d : 0.0;
  double fn = 0;
  if constexpr (kRep) fn += delta > 0 ? k.F0 * o.inv_Rs * delta : 0.0;
  if constexpr (kAtt) {
    const bool band = delta <= 0 && delta >= -k.eps;
    double fa = k.ka0 * o.inv_Rs * delta;
    if constexpr (kSmooth) fa *= 1.0 - delta * delta * k.inv_eps2;
    fn += band ? fa : 0.0;
  }
  double g = 0;
  if constexpr (kVis) g = delta > 0 ? k.bc : 0.0;
  if constexpr (kExt) {
    const bool band = delta <= 0 && delta >= -k.eps_v;
    const double ge = k.be * k.eta / (k.eta - std::min(delta, 0.0));
    g = band ? ge : g;
  }
  o.g = g; o.dvx = dvx; o.dvy = dvy;
  const double fx = fn * nx - g * dvx;
  const double fy = fn * ny - g * dvy;
  o.fx = o.in ? fx : 0.0;
  o.fy = o.in ? fy : 0.0;
  return o;
}

template <unsigned M, bool E>
void pair_block(const LoopCtx& c, std::size_t i0, std::size_t i1, PairSums* acc) {
  constexpr bool kAtt = M & kAttraction, kSmooth = M & kAttractionSmooth;
  constexpr bool kVel = (M & kViscous) || (M & kViscousExtended);
  const PairConsts k(c);
  const double w_att = kSmooth ? 0.25 : 0.5;
  constexpr std::uint32_t kChunk = 16;
  PairSums s;
  for (std::size_t i = i0; i < i1; ++i) {
    const double xi = c.x[i], yi = c.y[i], Ri = c.R[i];
    double vxi = 0, vyi = 0;
    if constexpr (kVel) { vxi = c.vx[i]; vyi = c.vy[i]; }
    double fxi = 0, fyi = 0;
    const std::uint32_t kb = c.off[i], ke = c.off[i + 1];
    if constexpr (false) {
      // Chunks of pair forces (vectorisable), then an in-order sum.
      alignas(64) double px[kChunk], py[kChunk];
      for (std::uint32_t k0 = kb; k0 < ke; k0 += kChunk) {
        const std::uint32_t n = std::min(kChunk, ke - k0);
        const std::uint32_t* nb = c.nb + k0;
#pragma GCC ivdep
        for (std::uint32_t t = 0; t < n; ++t) {
          const std::uint32_t j = nb[t];
          const double dvx = kVel ? vxi - c.vx[j] : 0.0, dvy = kVel ? vyi - c.vy[j] : 0.0;
          const PairOut o = pair_force<M>(k, xi - c.x[j], yi - c.y[j], Ri + c.R[j], dvx, dvy,
                                          i < j ? 1.0 : -1.0);
          px[t] = o.fx;
          py[t] = o.fy;
        }
        for (std::uint32_t t = 0; t < n; ++t) { fxi += px[t]; fyi += py[t]; }
      }
    } else {
      for (std::uint32_t kk = kb; kk < ke; ++kk) {
        const std::uint32_t j = c.nb[kk];
        const double dvx = kVel ? vxi - c.vx[j] : 0.0, dvy = kVel ? vyi - c.vy[j] : 0.0;
        const PairOut o = pair_force<M>(k, xi - c.x[j], yi - c.y[j], Ri + c.R[j], dvx, dvy, i < j ? 1.0 : -1.0);
        fxi += o.fx;
        fyi += o.fy;
        if (!o.in) continue;
        // Each pair is met twice when both are mobile: count half each time
        // (contacts and band pairs in half-pairs; evaluate() halves them).
        const bool fixed_j = j >= c.n_mobile;
        const double half = fixed_j ? 1.0 : 0.5;
        const long cnt = fixed_j ? 2 : 1;
        const double delta = o.delta;
        if ((M & kRepulsion) && delta > 0) {
          s.elastic += half * 0.5 * k.F0 * o.inv_Rs * delta * delta;
          s.contacts += cnt;
        }
        if (kAtt && delta <= 0 && delta >= -k.eps) {
          const double ka = k.ka0 * o.inv_Rs, d2 = delta * delta;
          s.attractive += half * (kSmooth ? ka * (0.5 * d2 - 0.25 * d2 * d2 * k.inv_eps2) : 0.5 * ka * d2);
          s.well += half * w_att * ka * k.eps * k.eps;
          s.band_pairs += cnt;
        }
        if (kVel) s.dissipation += half * o.g * (o.dvx * o.dvx + o.dvy * o.dvy);
      }
    }
    c.fx[i] = fxi;
    c.fy[i] = fyi;
  }
  if constexpr (E) acc->add(s);
}

}  // namespace foamjam::detail
