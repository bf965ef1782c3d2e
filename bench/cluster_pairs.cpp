// Would a cluster-pair walk (GROMACS's nbnxm scheme: Pall and Hess 2013)
// pay for soft discs in 2D? A prototype of it, measured on the benchmark
// channel's prepared, flowing packing against the engine's pair walk.
//
// Clusters: the bubbles in columns of width `--width` (default 2.8 <R> for
// clusters of four, 2.0 for two), sorted by y in each column, four (or two,
// `--cluster`) consecutive ones a cluster (the last of a column padded with
// masked lanes). Each cluster's x, y, vx, vy, R are stored contiguously.
// The cluster-pair list holds every pair of clusters (each once) whose
// bounding boxes come within the two clusters' largest radii, the
// interaction range and the skin (the engine's list criterion for discs,
// applied to boxes). The kernel computes all 4 x 4 i-j lanes of a
// cluster pair (2 x 2 for pairs of two) with the engine's pair formula in SIMD lanes (the upper
// triangle for a cluster with itself; fixed-fixed lanes and padding
// masked), sums each i's force over its lanes and each j's, and adds them
// to the clusters' force slots: no index loads per pair, no gathers.
//
// Printed per N: the clusters' lane use (pairs within reach / lanes
// computed), the time of one evaluation of the pair forces (every term) per
// bubble for the engine's walk of its own list (the same walk as
// micro_forces's layout 0) and for the cluster kernel, and the largest
// difference of the two forces relative to the largest force (summation
// orders differ, so equality is to rounding). Builds are not timed. Writes
// bench/results/cluster_pairs.csv (--out DIR to move it).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <string>
#include <vector>

#include "pair_walk.hpp"
#include "bench_scene.hpp"
#include "foamjam/sim/run.hpp"

using namespace foamjam;
using foamjam::bench::best_of;

namespace {

constexpr unsigned kFull = kRepulsion | kAttraction | kViscous | kViscousExtended;
constexpr std::uint32_t kPad = 0xffffffffu;

struct Clusters {
  int cs = 4;                                   // bubbles per cluster
  std::vector<std::uint32_t> member;            // cs per cluster: bubble index or kPad
  std::vector<double> x, y, vx, vy, R, mobile, real;  // cs per cluster (padding: far away, R = 0, real = 0)
  std::vector<double> xlo, xhi, ylo, yhi;       // bounding boxes of the members' centres
  std::vector<double> rmax;                     // the members' largest radius
  std::vector<std::uint32_t> ci, cj;            // the cluster-pair list, ci <= cj, grouped by ci
  std::size_t size() const { return xlo.size(); }
};

// A cluster pair is listed when the boxes come within the two clusters'
// largest radii plus `extra` (the interaction range and the skin).
Clusters make_clusters(const System& sys, int cs, double width, double extra) {
  const Particles& p = sys.p;
  const std::size_t n = p.size();
  const double Lx = sys.domain.Lx;
  const int ncol = std::max(1, int(std::floor(Lx / width)));
  const double cw = Lx / ncol;
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  auto col = [&](std::uint32_t i) {
    const double xw = p.x[i] - Lx * std::floor(p.x[i] / Lx);
    return std::min(ncol - 1, int(xw / cw));
  };
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    const int ca = col(a), cb = col(b);
    return ca != cb ? ca < cb : (p.y[a] != p.y[b] ? p.y[a] < p.y[b] : a < b);
  });
  Clusters c;
  c.cs = cs;
  for (std::size_t a = 0; a < n;) {
    const int cc = col(order[a]);
    std::size_t b = a;
    while (b < n && col(order[b]) == cc) ++b;
    for (std::size_t s = a; s < b; s += std::size_t(cs)) {
      double xl = 1e300, xh = -1e300, yl = 1e300, yh = -1e300, rm = 0;
      for (std::size_t t = s; t < s + std::size_t(cs); ++t) {
        const bool real = t < b;
        const std::uint32_t i = real ? order[t] : kPad;
        c.member.push_back(i);
        // Padding sits far outside the box (no lane of it is ever within reach).
        c.x.push_back(real ? p.x[i] : 1e9);
        c.y.push_back(real ? p.y[i] : 1e9);
        c.vx.push_back(real ? p.vx[i] : 0.0);
        c.vy.push_back(real ? p.vy[i] : 0.0);
        c.R.push_back(real ? p.radius[i] : 0.0);
        c.mobile.push_back(real && i < p.n_mobile ? 1.0 : 0.0);
        c.real.push_back(real ? 1.0 : 0.0);
        if (real) {
          const double xw = p.x[i] - Lx * std::floor(p.x[i] / Lx);
          xl = std::min(xl, xw); xh = std::max(xh, xw); yl = std::min(yl, p.y[i]); yh = std::max(yh, p.y[i]);
          rm = std::max(rm, p.radius[i]);
        }
      }
      c.xlo.push_back(xl); c.xhi.push_back(xh); c.ylo.push_back(yl); c.yhi.push_back(yh); c.rmax.push_back(rm);
    }
    a = b;
  }
  // Cluster pairs whose boxes come within reach (x periodic: the nearer
  // image of the gap). All-pairs over clusters: a prototype's build.
  const std::size_t nc = c.size();
  for (std::size_t a = 0; a < nc; ++a)
    for (std::size_t b = a; b < nc; ++b) {
      const double reach = c.rmax[a] + c.rmax[b] + extra;
      const double gy = std::max(0.0, std::max(c.ylo[b] - c.yhi[a], c.ylo[a] - c.yhi[b]));
      if (gy > reach) continue;
      double gx = std::max(0.0, std::max(c.xlo[b] - c.xhi[a], c.xlo[a] - c.xhi[b]));
      const double wrap = std::max(0.0, Lx - std::max(c.xhi[a], c.xhi[b]) + std::min(c.xlo[a], c.xlo[b]));
      gx = std::min(gx, wrap);
      if (gx * gx + gy * gy > reach * reach) continue;
      c.ci.push_back(std::uint32_t(a));
      c.cj.push_back(std::uint32_t(b));
    }
  return c;
}

// One evaluation of the pair forces by cluster pairs into fx, fy (CS slots
// per cluster): 64 lanes at a time (64 / CS^2 cluster pairs) through the
// engine's chunk evaluation (eval_lanes), then each pair's CS x CS lanes
// summed into its i and j slots. Returns the lanes within reach.
template <unsigned M, int CS>
__attribute__((noinline)) long cluster_forces(const Clusters& c, const detail::PairConsts& k, double* fx, double* fy) {
  constexpr std::size_t kLanes = std::size_t(CS) * CS, kPer = detail::Chunk::kSize / kLanes;
  std::fill(fx, fx + CS * c.size(), 0.0);
  std::fill(fy, fy + CS * c.size(), 0.0);
  long in = 0;
  detail::Chunk ch;
  alignas(64) double use[detail::Chunk::kSize];
  const std::size_t ncp = c.ci.size();
  for (std::size_t q0 = 0; q0 < ncp; q0 += kPer) {
    const std::size_t nq = std::min(kPer, ncp - q0);
    for (std::size_t u = 0; u < nq; ++u) {
      const std::size_t a = CS * std::size_t(c.ci[q0 + u]), b = CS * std::size_t(c.cj[q0 + u]);
      const bool self = a == b;
      for (int s2 = 0; s2 < CS; ++s2)
        for (int t = 0; t < CS; ++t) {
          const std::size_t l = kLanes * u + CS * s2 + t;
          ch.dx[l] = c.x[a + s2] - c.x[b + t];
          ch.dy[l] = c.y[a + s2] - c.y[b + t];
          ch.Rs[l] = c.R[a + s2] + c.R[b + t];
          ch.dvx[l] = c.vx[a + s2] - c.vx[b + t];
          ch.dvy[l] = c.vy[a + s2] - c.vy[b + t];
          // A lane counts once (the upper triangle of a self pair), never
          // for two fixed bubbles or padding.
          use[l] = ((!self || t > s2) && (c.mobile[a + s2] + c.mobile[b + t]) > 0 && c.real[a + s2] * c.real[b + t] > 0)
                       ? 1.0 : 0.0;
        }
    }
    detail::eval_lanes<M, true>(k, ch, kLanes * nq);
    for (std::size_t u = 0; u < nq; ++u) {
      const std::size_t a = CS * std::size_t(c.ci[q0 + u]), b = CS * std::size_t(c.cj[q0 + u]);
      const std::size_t o = kLanes * u;
      for (std::size_t l = 0; l < kLanes; ++l) {
        ch.fx[o + l] *= use[o + l];
        ch.fy[o + l] *= use[o + l];
        in += (use[o + l] > 0 && ch.in[o + l] > 0) ? 1 : 0;
      }
      for (int s2 = 0; s2 < CS; ++s2) {
        double sx = 0, sy = 0;
        for (int t = 0; t < CS; ++t) { sx += ch.fx[o + CS * s2 + t]; sy += ch.fy[o + CS * s2 + t]; }
        fx[a + s2] += sx; fy[a + s2] += sy;
      }
      for (int t = 0; t < CS; ++t) {
        double sx = 0, sy = 0;
        for (int s2 = 0; s2 < CS; ++s2) { sx += ch.fx[o + CS * s2 + t]; sy += ch.fy[o + CS * s2 + t]; }
        fx[b + t] -= sx; fy[b + t] -= sy;
      }
    }
  }
  return in;
}

// The engine's walk of its own list (micro_forces's layout 0), pair forces only.
template <unsigned M>
void list_forces(const detail::LoopCtx& c, const detail::PairConsts& k, std::size_t np, std::size_t nb, double* fx,
                 double* fy) {
  std::fill(fx, fx + nb, 0.0);
  std::fill(fy, fy + nb, 0.0);
  bench::traverse<M, 0>(c, k, nullptr, nullptr, np, fx, fy);
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "bench/results";
  std::vector<long> sizes = {1000, 10000, 100000};
  double width = 0;  // 0: the default per cluster size
  std::vector<int> sizes_c = {2, 4};
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--sizes") && i + 1 < argc) {
      if (!bench::parse_counts(argv[++i], 100, sizes)) {
        std::fprintf(stderr, "cluster_pairs: --sizes: got %s; expected integers >= 100 separated by commas\n", argv[i]);
        return 2;
      }
    } else if (!std::strcmp(argv[i], "--width") && i + 1 < argc) {
      char* end = nullptr;
      width = std::strtod(argv[++i], &end);
      if (*end || !(width >= 1.0 && width <= 20.0)) {
        std::fprintf(stderr, "cluster_pairs: --width: got %s; expected a column width in [1, 20] <R>\n", argv[i]);
        return 2;
      }
    } else if (!std::strcmp(argv[i], "--cluster") && i + 1 < argc) {
      const std::string v = argv[++i];
      if (v == "2") sizes_c = {2};
      else if (v == "4") sizes_c = {4};
      else { std::fprintf(stderr, "cluster_pairs: --cluster: got %s; expected 2 or 4\n", v.c_str()); return 2; }
    } else {
      std::fprintf(stderr, "usage: cluster_pairs [--sizes N,N,..] [--cluster 2|4] [--width W] [--out DIR]\n");
      return 2;
    }
  }
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  std::FILE* csv = std::fopen((out + "/cluster_pairs.csv").c_str(), "w");
  if (!csv) { std::fprintf(stderr, "cluster_pairs: --out: cannot write to %s\n", out.c_str()); return 2; }
  std::fprintf(csv, "N,cluster,width,clusters,cluster_pairs_per_cluster,list_pairs_per_bubble,lane_use,list_walk_ns,cluster_walk_ns,ratio,max_rel_diff\n");
  std::printf("%8s %4s %6s %9s %12s %11s %8s %12s %12s %7s %12s\n", "N", "size", "width", "clusters", "cpairs/clus", "pairs/bub",
              "lane use", "list ns/bub", "clust ns/bub", "ratio", "max rel diff");
  for (long N : sizes) {
    Scene s = parse_scene_text(bench::scene_text(N, bench::kPaperBody), "cluster_pairs");
    omp_set_num_threads(1);
    Prepared pr = prepare_scene(s);
    System& sys = pr.sys;
    for (int k = 0; k < 1000; ++k) pr.integrator->step(sys, false);
    const ForceParams& fp = sys.ff.params();
    if (fp.mask != kFull) { std::fprintf(stderr, "cluster_pairs: the scene's terms are not the paper's\n"); return 3; }
    detail::LoopCtx lc{sys.p.x.data(), sys.p.y.data(), sys.p.vx.data(), sys.p.vy.data(), sys.p.radius.data(),
                       sys.nl.pair_i(), sys.nl.pair_j(), nullptr, nullptr, sys.p.n_mobile, sys.domain, &fp};
    const detail::PairConsts k(lc);
    for (int cs : sizes_c) {
    // Columns about one cluster's footprint wide: four discs' area at
    // phi = 0.95 is a square of 3.8 <R>, two discs' 2.8 (measured best of
    // 2-5 for four).
    const double w = width > 0 ? width : (cs == 4 ? 2.8 : 2.0);
    const Clusters c = make_clusters(sys, cs, w, fp.range + sys.nl.skin());
    const std::size_t nb = sys.p.size(), np = sys.nl.pairs();
    std::vector<double> lfx(nb), lfy(nb), cfx(cs * c.size()), cfy(cs * c.size());
    long in = 0;
    double tl = 1e30, tc = 1e30;
    for (int r = 0; r < 7; ++r) {  // the two walks alternate
      tl = std::min(tl, best_of([&] { list_forces<kFull>(lc, k, np, nb, lfx.data(), lfy.data()); }, 100, 1));
      tc = std::min(tc, best_of([&] {
        in = cs == 4 ? cluster_forces<kFull, 4>(c, k, cfx.data(), cfy.data()) : cluster_forces<kFull, 2>(c, k, cfx.data(), cfy.data());
      }, 100, 1));
    }
    double fmax = 0, dmax = 0;
    for (std::size_t i = 0; i < nb; ++i) fmax = std::max({fmax, std::abs(lfx[i]), std::abs(lfy[i])});
    for (std::size_t q = 0; q < c.member.size(); ++q) {
      const std::uint32_t i = c.member[q];
      if (i == kPad || i >= sys.p.n_mobile) continue;  // fixed bubbles' forces are not used
      dmax = std::max({dmax, std::abs(cfx[q] - lfx[i]), std::abs(cfy[q] - lfy[i])});
    }
    const double n = double(sys.p.n_mobile), per = 1e9 / n;
    const double lanes = double(cs * cs) * double(c.ci.size());
    const double cpc = double(c.ci.size()) / double(c.size());
    std::printf("%8ld %4d %6.2f %9zu %12.2f %11.2f %8.3f %12.2f %12.2f %7.3f %12.2e\n", N, cs, w, c.size(), cpc,
                double(np) / n, double(in) / lanes, tl * per, tc * per, tc / tl, dmax / fmax);
    std::fprintf(csv, "%ld,%d,%.3f,%zu,%.4f,%.4f,%.5f,%.4f,%.4f,%.4f,%.3e\n", N, cs, w, c.size(), cpc, double(np) / n,
                 double(in) / lanes, tl * per, tc * per, tc / tl, dmax / fmax);
    std::fflush(stdout);
    if (!(dmax <= 1e-12 * fmax)) { std::fprintf(stderr, "cluster_pairs: the cluster forces differ from the list's\n"); return 3; }
    }
  }
  std::fclose(csv);
  return 0;
}
