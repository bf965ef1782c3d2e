#pragma once
// Private: the one neighbour loop. It walks a strip's pairs in order,
// evaluates the enabled terms (template mask M) and applies each pair's
// force to both bubbles.
//
// The laws here are the evaluators of forces/terms.hpp written out inline
// with the constants hoisted (PairConsts): calling the evaluators from this
// loop measured 4-9 % slower per step (bench_engine, interleaved runs;
// GCC 12 schedules the inlined calls worse), so this is the one copy kept,
// and tests/test_forces.cpp pins it to the evaluators for every term set
// ("the pair loop computes the evaluators' laws").
//
// Why it is exact: each pair is evaluated once and applied as +f and -f
// (Newton's third law to the bit); the difference uses an odd-symmetric
// wrap, so the formula is the same whichever bubble lists the pair. Why it
// is deterministic: the per-pair force is one formula (pair_force) used by
// the plain and the energy path alike, and each bubble's contributions
// arrive in an order fixed by the strips and the list (neighbours.hpp),
// independent of the thread count.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "foamjam/forces/force_field.hpp"

namespace foamjam::detail {

struct LoopCtx {
  const double *x, *y, *vx, *vy, *R;
  const std::uint32_t *pi, *pj;
  double *fx, *fy;
  std::size_t n_mobile;
  Domain box;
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

// Pair force on i from j given the difference r_i - r_j (wrapped here),
// branch-free. Coincident centres (d = 0) get the direction +x for the
// listed bubble i (each pair is evaluated once, so -x for j).
struct PairOut {
  double fx, fy;        // force on i
  double delta, inv_Rs; // for the energy path
  double g;             // viscous coefficient
  bool in;              // within reach (delta >= -range)
};

template <unsigned M>
inline PairOut pair_force(const PairConsts& k, double dx, double dy, double Rs, double dvx, double dvy) {
  constexpr bool kRep = M & kRepulsion, kAtt = M & kAttraction, kSmooth = M & kAttractionSmooth;
  constexpr bool kVis = M & kViscous, kExt = M & kViscousExtended;
  PairOut o;
  dx = Domain::min_image(dx, k.Lx, k.inv_Lx);
  const double r2 = dx * dx + dy * dy;
  const double reach = Rs + k.range;
  o.in = r2 <= reach * reach;
  const double d = std::sqrt(r2);
  const bool pos = d > 0;
  const double ds = pos ? d : 1.0;
  const double delta = Rs - d;
  o.delta = delta;
  // One division gives 1/d and 1/Rs.
  const double q = 1.0 / (Rs * ds);
  const double inv_d = Rs * q;
  o.inv_Rs = ds * q;
  const double nx = pos ? dx * inv_d : 1.0;
  const double ny = pos ? dy * inv_d : 0.0;
  double fn = 0;
  if constexpr (kRep) fn += delta > 0 ? k.F0 * o.inv_Rs * delta : 0.0;
  if constexpr (kAtt) {
    const bool band = (delta <= 0) & (delta >= -k.eps);
    double fa = k.ka0 * o.inv_Rs * delta;
    if constexpr (kSmooth) fa *= 1.0 - delta * delta * k.inv_eps2;
    fn += band ? fa : 0.0;
  }
  double g = 0;
  if constexpr (kVis) g = delta > 0 ? k.bc : 0.0;
  if constexpr (kExt) {
    const bool band = (delta <= 0) & (delta >= -k.eps_v);
    const double ge = k.be * k.eta / (k.eta - std::min(delta, 0.0));
    g = band ? ge : g;
  }
  o.g = g;
  const double fx = fn * nx - g * dvx;
  const double fy = fn * ny - g * dvy;
  o.fx = o.in ? fx : 0.0;
  o.fy = o.in ? fy : 0.0;
  return o;
}

// Phase 1 of a chunk: pair differences into contiguous arrays (plain
// scalar loads; a vector gather is slower here than the loads it replaces).
struct Chunk {
  static constexpr std::size_t kSize = 64;
  alignas(64) double dx[kSize], dy[kSize], Rs[kSize], dvx[kSize], dvy[kSize];
  alignas(64) double fx[kSize], fy[kSize];
  alignas(64) double delta[kSize], inv_Rs[kSize], g[kSize], in[kSize];
};

template <bool kVel>
__attribute__((optimize("no-tree-vectorize"))) inline void load_chunk(const LoopCtx& c, std::size_t a, std::size_t n,
                                                                       Chunk& ch) {
  for (std::size_t t = 0; t < n; ++t) {
    const std::uint32_t i = c.pi[a + t], j = c.pj[a + t];
    ch.dx[t] = c.x[i] - c.x[j];
    ch.dy[t] = c.y[i] - c.y[j];
    ch.Rs[t] = c.R[i] + c.R[j];
    ch.dvx[t] = kVel ? c.vx[i] - c.vx[j] : 0.0;
    ch.dvy[t] = kVel ? c.vy[i] - c.vy[j] : 0.0;
  }
}

template <unsigned M, bool E>
void pair_block(const LoopCtx& c, std::size_t q0, std::size_t q1, PairSums* acc) {
  // Pairs q0..q1 of one strip, grouped by i, in chunks: (1) differences
  // loaded, (2) the branch-free pair formula over the chunk in SIMD lanes,
  // (3) in pair order, +f summed for i in registers and added to f[i] when
  // its group ends, -f added to f[j]. The plain and the energy path share
  // all three phases, so forces have the same bits whether or not energies
  // are sampled. Strips of one colour never share a bubble (neighbours.hpp).
  if (q0 >= q1) return;
  constexpr bool kAtt = M & kAttraction, kSmooth = M & kAttractionSmooth;
  constexpr bool kVel = (M & kViscous) || (M & kViscousExtended);
  const PairConsts k(c);
  const double w_att = kSmooth ? 0.25 : 0.5;
  double* fx = c.fx;
  double* fy = c.fy;
  PairSums s;
  Chunk ch;
  std::uint32_t ci = c.pi[q0];
  double sx = 0, sy = 0;
  for (std::size_t a = q0; a < q1; a += Chunk::kSize) {
    const std::size_t n = std::min(Chunk::kSize, q1 - a);
    load_chunk<kVel>(c, a, n, ch);
#pragma omp simd
    for (std::size_t t = 0; t < n; ++t) {
      const PairOut o = pair_force<M>(k, ch.dx[t], ch.dy[t], ch.Rs[t], ch.dvx[t], ch.dvy[t]);
      ch.fx[t] = o.fx;
      ch.fy[t] = o.fy;
      if constexpr (E) {
        ch.delta[t] = o.delta; ch.inv_Rs[t] = o.inv_Rs; ch.g[t] = o.g; ch.in[t] = o.in ? 1.0 : 0.0;
      }
    }
    for (std::size_t t = 0; t < n; ++t) {
      const std::uint32_t i = c.pi[a + t], j = c.pj[a + t];
      if (i != ci) {
        fx[ci] += sx; fy[ci] += sy;
        sx = sy = 0;
        ci = i;
      }
      sx += ch.fx[t]; sy += ch.fy[t];
      fx[j] -= ch.fx[t]; fy[j] -= ch.fy[t];
      if constexpr (E) {
        if (ch.in[t] == 0.0) continue;
        const double delta = ch.delta[t], inv_Rs = ch.inv_Rs[t];
        if ((M & kRepulsion) && delta > 0) {
          s.elastic += 0.5 * k.F0 * inv_Rs * delta * delta;
          ++s.contacts;
        }
        if (kAtt && delta <= 0 && delta >= -k.eps) {
          const double ka = k.ka0 * inv_Rs, d2 = delta * delta;
          s.attractive += kSmooth ? ka * (0.5 * d2 - 0.25 * d2 * d2 * k.inv_eps2) : 0.5 * ka * d2;
          s.well += w_att * ka * k.eps * k.eps;
          ++s.band_pairs;
        }
        if (kVel) s.dissipation += ch.g[t] * (ch.dvx[t] * ch.dvx[t] + ch.dvy[t] * ch.dvy[t]);
      }
    }
  }
  fx[ci] += sx; fy[ci] += sy;
  if constexpr (E) acc->add(s);
}

}  // namespace foamjam::detail
