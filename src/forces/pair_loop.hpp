#pragma once
// Private: the one neighbour loop. It walks a strip's pairs in order,
// evaluates the enabled terms (template mask M) and applies each pair's
// force to both bubbles.
//
// The laws are the evaluators of forces/terms.hpp, called through their
// sums (normal_force, viscous_coefficient, pair_energy) on a local copy
// that carries their derived constants (PairConsts), so the loop has no
// formula of its own.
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

// The step's constants: a local copy of the laws (evaluators with their
// derived constants) and the box, so nothing in the loop is reloaded
// through a pointer the force stores might alias.
struct PairConsts {
  PairLaws laws;
  double range, Lx, inv_Lx;
  explicit PairConsts(const LoopCtx& c) : laws(*c.p), range(c.p->range), Lx(c.box.Lx), inv_Lx(c.box.inv_Lx) {}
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
  // The laws: the evaluators' sums with the compile-time mask M, so only
  // the scene's terms are compiled in.
  const double fn = normal_force(k.laws, M, delta, o.inv_Rs);
  const double g = viscous_coefficient(k.laws, M, delta);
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

// The y-boundary: kChannel (none), kPeriodic (the y-difference takes its
// minimum image here) or kLeesEdwards (the image k periods up, shifted by
// k le_offset in x and by k le_U in v_x: Domain::pair_delta and
// image_dvx, the same operations). The x-difference takes its minimum
// image in pair_force.
enum YBoundary { kChannel, kPeriodic, kLeesEdwards };
template <bool kVel, int kY>
__attribute__((optimize("no-tree-vectorize"))) inline void load_chunk(const LoopCtx& c, std::size_t a, std::size_t n,
                                                                       Chunk& ch) {
  for (std::size_t t = 0; t < n; ++t) {
    const std::uint32_t i = c.pi[a + t], j = c.pj[a + t];
    ch.Rs[t] = c.R[i] + c.R[j];
    if constexpr (kY == kLeesEdwards) {
      const double dy = c.y[i] - c.y[j], k = Domain::periods(dy, c.box.inv_Ly);
      ch.dx[t] = (c.x[i] - c.x[j]) - c.box.le_offset * k;
      ch.dy[t] = dy - c.box.Ly * k;
      ch.dvx[t] = kVel ? (c.vx[i] - c.vx[j]) - c.box.le_U * k : 0.0;
    } else {
      ch.dx[t] = c.x[i] - c.x[j];
      ch.dy[t] = kY == kPeriodic ? Domain::min_image(c.y[i] - c.y[j], c.box.Ly, c.box.inv_Ly) : c.y[i] - c.y[j];
      ch.dvx[t] = kVel ? c.vx[i] - c.vx[j] : 0.0;
    }
    ch.dvy[t] = kVel ? c.vy[i] - c.vy[j] : 0.0;
  }
}

// Phase 2: the pair formula over lanes 0..n of a chunk.
template <unsigned M, bool E>
__attribute__((always_inline)) inline void eval_lanes(const PairConsts& k, Chunk& ch, std::size_t n) {
#pragma omp simd
  for (std::size_t t = 0; t < n; ++t) {
    const PairOut o = pair_force<M>(k, ch.dx[t], ch.dy[t], ch.Rs[t], ch.dvx[t], ch.dvy[t]);
    ch.fx[t] = o.fx;
    ch.fy[t] = o.fy;
    if constexpr (E) {
      ch.delta[t] = o.delta; ch.inv_Rs[t] = o.inv_Rs; ch.g[t] = o.g; ch.in[t] = o.in ? 1.0 : 0.0;
    }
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
  constexpr bool kVel = (M & kViscousTerms) != 0;
  const PairConsts k(c);
  double* fx = c.fx;
  double* fy = c.fy;
  PairSums s;
  Chunk ch;
  std::uint32_t ci = c.pi[q0];
  double sx = 0, sy = 0;
  for (std::size_t a = q0; a < q1; a += Chunk::kSize) {
    const std::size_t n = std::min(Chunk::kSize, q1 - a);
    if (c.box.lees_edwards) load_chunk<kVel, kLeesEdwards>(c, a, n, ch);
    else if (c.box.periodic_y) load_chunk<kVel, kPeriodic>(c, a, n, ch);
    else load_chunk<kVel, kChannel>(c, a, n, ch);
    // Full chunks with the trip count known at compile time (no epilogue).
    if (n == Chunk::kSize) eval_lanes<M, E>(k, ch, Chunk::kSize);
    else eval_lanes<M, E>(k, ch, n);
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
        const PairEnergy pe = pair_energy(k.laws, M, ch.delta[t], ch.inv_Rs[t]);
        if (pe.contact) {
          s.elastic += pe.elastic;
          ++s.contacts;
        }
        if (pe.band) {
          s.attractive += pe.attractive;
          s.well += pe.well;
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
