#pragma once
// Private to the benchmarks: the engine's pair walk (src/forces/pair_loop.hpp)
// written out with three data layouts, for micro_forces and cluster_pairs.
#include <algorithm>
#include <cstdint>

#include "../src/forces/pair_loop.hpp"  // the engine's pair formula (private to the engine)

namespace foamjam::bench {

// The traversal with three data layouts, the arithmetic and the summation
// order the engine's (pair_loop.hpp): chunks of 64 pairs, differences
// loaded, the formula in SIMD lanes, +f summed for i in registers, -f
// scattered to j. Layout 0: the engine's separate arrays (five loads per
// bubble). Layout 1: one 64-byte record per bubble (x, y, vx, vy, R), one
// cache line per bubble. Layout 2: the engine's arrays with i's values
// loaded once per group of its pairs (a per-i, CSR-like walk). The three
// give the same forces to the bit (checked), so they differ only in memory
// traffic and instructions.
struct alignas(64) Rec { double x, y, vx, vy, R, pad[3]; };

template <unsigned M, int L>
__attribute__((noinline)) void traverse(const detail::LoopCtx& c, const detail::PairConsts& k, const Rec* rec,
                                        const std::uint32_t* group_end, std::size_t np, double* fx, double* fy) {
  detail::Chunk ch;
  std::uint32_t ci = c.pi[0];
  double sx = 0, sy = 0;
  std::size_t g = 0;  // layout 2: the group of pair a
  double xi = 0, yi = 0, vxi = 0, vyi = 0, Ri = 0;
  for (std::size_t a = 0; a < np; a += detail::Chunk::kSize) {
    const std::size_t n = std::min(detail::Chunk::kSize, np - a);
    if constexpr (L == 2) {
      for (std::size_t t = 0; t < n;) {
        const std::size_t q = a + t;
        while (group_end[g] <= q) ++g;
        const std::uint32_t i = c.pi[q];
        xi = c.x[i]; yi = c.y[i]; vxi = c.vx[i]; vyi = c.vy[i]; Ri = c.R[i];
        const std::size_t stop = std::min<std::size_t>(group_end[g] - a, n);
        for (; t < stop; ++t) {
          const std::uint32_t j = c.pj[a + t];
          ch.dx[t] = xi - c.x[j]; ch.dy[t] = yi - c.y[j]; ch.Rs[t] = Ri + c.R[j];
          ch.dvx[t] = vxi - c.vx[j]; ch.dvy[t] = vyi - c.vy[j];
        }
      }
    } else {
      for (std::size_t t = 0; t < n; ++t) {
        const std::uint32_t i = c.pi[a + t], j = c.pj[a + t];
        if constexpr (L == 1) {
          const Rec &ri = rec[i], &rj = rec[j];
          ch.dx[t] = ri.x - rj.x; ch.dy[t] = ri.y - rj.y; ch.Rs[t] = ri.R + rj.R;
          ch.dvx[t] = ri.vx - rj.vx; ch.dvy[t] = ri.vy - rj.vy;
        } else {
          ch.dx[t] = c.x[i] - c.x[j]; ch.dy[t] = c.y[i] - c.y[j]; ch.Rs[t] = c.R[i] + c.R[j];
          ch.dvx[t] = c.vx[i] - c.vx[j]; ch.dvy[t] = c.vy[i] - c.vy[j];
        }
      }
    }
    if (n == detail::Chunk::kSize) detail::eval_lanes<M, false>(k, ch, detail::Chunk::kSize);
    else detail::eval_lanes<M, false>(k, ch, n);
    for (std::size_t t = 0; t < n; ++t) {
      const std::uint32_t i = c.pi[a + t], j = c.pj[a + t];
      if (i != ci) { fx[ci] += sx; fy[ci] += sy; sx = sy = 0; ci = i; }
      sx += ch.fx[t]; sy += ch.fy[t];
      fx[j] -= ch.fx[t]; fy[j] -= ch.fy[t];
    }
  }
  fx[ci] += sx; fy[ci] += sy;
}

}  // namespace foamjam::bench
