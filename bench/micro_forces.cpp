// Where the time of a step goes, per bubble, on one prepared flowing
// packing (the benchmark channel: N = 1000 or --n N, the paper's model with
// the body drive at F_d = 0.3; or a scene file given as argv[1]), one thread unless
// OMP_NUM_THREADS says otherwise. Minimum over repeats.
//
// It times a force evaluation with every term and with none (the traversal
// alone: index loads, differences, the -f scatter), a list rebuild (sorted
// and in place), and a whole step, and counts the rebuilds of a step loop.
// A step of the reference integrator is two evaluations, the rebuilds it
// needs and the integrator's own loops, so the step splits into
//   traversal  = 2 x (evaluation with no term)
//   arithmetic = 2 x (evaluation with every term - with none)
//   rebuild    = rebuilds per step x a rebuild (sorted every sort_every)
//   integrator = the step - the three above (updates, displacement checks).
// Then the floor the arithmetic sets: the pair formula of the scene's terms
// alone, in SIMD lanes over the list's pair differences laid out
// contiguously (no index loads, no gathers, no scatter), per pair and per
// bubble-step, and the floor memory bandwidth sets: the bytes a step must
// stream (every array the step touches, once per evaluation) over the
// bandwidth bench/bandwidth measures (--bandwidth GB/s). Prints a table and appends a row to
// bench/results/micro_forces.csv (--out DIR to move it; the header is
// written when the file is new).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "pair_walk.hpp"
#include "bench_scene.hpp"
#include "foamjam/sim/run.hpp"

using namespace foamjam;
using foamjam::bench::best_of;
using foamjam::bench::Rec;
using foamjam::bench::traverse;

namespace {

// The pair formula over contiguous lanes: what the arithmetic costs when
// the data arrive as a cluster kernel would hold them.
template <unsigned M>
__attribute__((noinline)) double lanes(const detail::PairConsts& k, const std::vector<double>& dx,
                                       const std::vector<double>& dy, const std::vector<double>& Rs,
                                       const std::vector<double>& dvx, const std::vector<double>& dvy,
                                       std::vector<double>& fx, std::vector<double>& fy) {
  const std::size_t n = dx.size();
#pragma omp simd
  for (std::size_t t = 0; t < n; ++t) {
    const detail::PairOut o = detail::pair_force<M>(k, dx[t], dy[t], Rs[t], dvx[t], dvy[t]);
    fx[t] = o.fx;
    fy[t] = o.fy;
  }
  double s = 0;
  for (std::size_t t = 0; t < n; t += 97) s += fx[t] + fy[t];
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "bench/results", scene_path;
  long N = 1000;
  double bandwidth = 38.6;  // GB/s, one core: bench/bandwidth's triad on this project's machine (BENCHMARKS.md)
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--n") && i + 1 < argc) {
      std::vector<long> v;
      if (!bench::parse_counts(argv[++i], 100, v) || v.size() != 1) {
        std::fprintf(stderr, "micro_forces: --n: got %s; expected one integer >= 100\n", argv[i]);
        return 2;
      }
      N = v[0];
    }
    else if (!std::strcmp(argv[i], "--bandwidth") && i + 1 < argc) {
      char* end = nullptr;
      bandwidth = std::strtod(argv[++i], &end);
      if (*end || !(bandwidth > 0)) {
        std::fprintf(stderr, "micro_forces: --bandwidth: got %s; expected GB/s > 0 (bench/bandwidth measures it)\n", argv[i]);
        return 2;
      }
    }
    else if (argv[i][0] != '-' && scene_path.empty()) scene_path = argv[i];
    else { std::fprintf(stderr, "usage: micro_forces [SCENE.json | --n N] [--bandwidth GB/s] [--out DIR]\n"); return 2; }
  }
  Scene s;
  try {
    s = scene_path.empty() ? parse_scene_text(bench::scene_text(N, bench::kPaperBody), "micro_forces")
                           : load_scene_file(scene_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "micro_forces: %s\n", e.what());
    return 2;
  }
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  const std::string csv_path = out + "/micro_forces.csv";
  const bool fresh = !std::filesystem::exists(csv_path);
  std::FILE* csv = std::fopen(csv_path.c_str(), "a");
  if (!csv) { std::fprintf(stderr, "micro_forces: --out: cannot write to %s\n", out.c_str()); return 2; }
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  for (int k = 0; k < 1000; ++k) pr.integrator->step(sys, false);  // a flowing state
  const double n = double(sys.p.n_mobile);
  const unsigned mask = sys.ff.params().mask;
  const double tf = best_of([&] { sys.compute_forces(false); }, 200);
  const double t0 = best_of([&] { sys.compute_forces_masked(0, false, false); }, 200);
  const double te = best_of([&] { sys.compute_forces(true); }, 50);
  System scratch = sys;
  const double tr = best_of([&] { scratch.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now); }, 20);
  const double tn = best_of([&] { scratch.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now); }, 20);
  // The step loop's own rebuild rate, then its time from the same state.
  const long steps = 2000;
  System run = sys;
  const long b0 = run.nl.builds();
  const auto c0 = std::chrono::steady_clock::now();
  for (long k = 0; k < steps; ++k) pr.integrator->step(run, false);
  const double t_loop = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count() / double(steps);
  const double builds_per_step = double(run.nl.builds() - b0) / double(steps);
  const double ts = std::min(t_loop, best_of([&] { pr.integrator->step(sys, false); }, 200));
  const long sort_every = std::max(1L, sys.sort_every);
  const double t_rebuild = builds_per_step * (tn + (tr - tn) / double(sort_every));
  const double per = 1e9 / n;
  const double trav = 2 * t0 * per, arith = 2 * (tf - t0) * per, reb = t_rebuild * per;
  const double integ = ts * per - trav - arith - reb;
  // The arithmetic floor: the list's pairs as contiguous differences.
  detail::LoopCtx c{sys.p.x.data(), sys.p.y.data(), sys.p.vx.data(), sys.p.vy.data(), sys.p.radius.data(),
                    sys.nl.pair_i(), sys.nl.pair_j(), nullptr, nullptr, sys.p.n_mobile, sys.domain, &sys.ff.params()};
  const detail::PairConsts k(c);
  const std::size_t np = sys.nl.pairs();
  std::vector<double> dx(np), dy(np), Rs(np), dvx(np), dvy(np), fx(np), fy(np);
  for (std::size_t q = 0; q < np; ++q) {
    const std::uint32_t i = c.pi[q], j = c.pj[q];
    dx[q] = c.x[i] - c.x[j];
    dy[q] = c.y[i] - c.y[j];
    Rs[q] = c.R[i] + c.R[j];
    dvx[q] = c.vx[i] - c.vx[j];
    dvy[q] = c.vy[i] - c.vy[j];
  }
  constexpr unsigned kFull = kRepulsion | kAttraction | kViscous | kViscousExtended;
  double sink = 0;
  const bool paper_terms = mask == kFull;
  const double tl = paper_terms ? best_of([&] { sink += lanes<kFull>(k, dx, dy, Rs, dvx, dvy, fx, fy); }, 200) : 0.0;
  // The traversal layouts (channel scenes: no periodic y), all terms.
  double lay[3] = {0, 0, 0};
  bool same_bits = true;
  if (paper_terms && !sys.domain.periodic_y) {
    const std::size_t nb = sys.p.size();
    std::vector<Rec> rec(nb);
    for (std::size_t b2 = 0; b2 < nb; ++b2) rec[b2] = {c.x[b2], c.y[b2], c.vx[b2], c.vy[b2], c.R[b2], {0, 0, 0}};
    std::vector<std::uint32_t> ends;  // one past each group of pairs sharing i
    for (std::size_t q = 1; q <= np; ++q)
      if (q == np || c.pi[q] != c.pi[q - 1]) ends.push_back(std::uint32_t(q));
    std::vector<double> f[3][2];
    auto run = [&](int L) {
      f[L][0].assign(nb, 0.0); f[L][1].assign(nb, 0.0);
      if (L == 0) traverse<kFull, 0>(c, k, rec.data(), ends.data(), np, f[L][0].data(), f[L][1].data());
      if (L == 1) traverse<kFull, 1>(c, k, rec.data(), ends.data(), np, f[L][0].data(), f[L][1].data());
      if (L == 2) traverse<kFull, 2>(c, k, rec.data(), ends.data(), np, f[L][0].data(), f[L][1].data());
    };
    for (int r = 0; r < 7; ++r)  // the layouts alternate, best of 7 x 200
      for (int L = 0; L < 3; ++L) {
        const double t = best_of([&] { run(L); }, 200, 1);
        lay[L] = lay[L] == 0 ? t : std::min(lay[L], t);
      }
    for (int L = 1; L < 3; ++L) same_bits = same_bits && f[L][0] == f[0][0] && f[L][1] == f[0][1];
  }
  const double pairs_per_bubble = double(np) / n;
  const double floor_arith = paper_terms ? 2 * tl * per : 0.0;
  // Bytes a step must move at least once per evaluation: positions,
  // velocities, radii, forces and the list (two 4-byte indices a pair),
  // plus the integrator's state read and written once.
  const double list_b = 8.0 * double(np) / n;
  const double bytes_step = 2 * (7 * 8.0 + list_b) + 2.0 * double(pr.integrator->bytes()) / n;
  std::printf("micro_forces: N = %.0f mobile, %d thread(s), %.2f list pairs per mobile bubble, %.4f rebuilds per step\n", n,
              omp_get_max_threads(), pairs_per_bubble, builds_per_step);
  std::printf("  force evaluation, every term     %8.2f ns/bubble\n", tf * per);
  std::printf("  force evaluation, no term        %8.2f ns/bubble (the traversal alone)\n", t0 * per);
  std::printf("  force evaluation with energies   %8.2f ns/bubble\n", te * per);
  std::printf("  rebuild, sorted / in place       %8.2f / %.2f ns/bubble\n", tr * per, tn * per);
  std::printf("  step                             %8.2f ns/bubble-step (%.3g bubble-steps/s)\n", ts * per, 1.0 / (ts * per) * 1e9);
  std::printf("  where a step goes: traversal %.2f, arithmetic %.2f, rebuild %.2f, integrator %.2f ns/bubble-step\n", trav,
              arith, reb, integ);
  if (paper_terms)
    std::printf("  arithmetic floor: %.2f ns/pair in contiguous lanes, %.2f ns/bubble-step for the two evaluations\n",
                tl / double(np) * 1e9, floor_arith);
  if (lay[0] > 0)
    std::printf("  pair traversal by layout (ns/bubble per evaluation, forces %s): arrays %.2f, 64-byte records %.2f "
                "(x%.3f), i loaded once per group %.2f (x%.3f)\n",
                same_bits ? "bit-identical" : "DIFFER", lay[0] * per, lay[1] * per, lay[1] / lay[0], lay[2] * per,
                lay[2] / lay[0]);
  std::printf("  bytes a step streams: %.0f B/bubble-step (at %.1f GB/s, one core: a floor of %.2f ns/bubble-step)\n",
              bytes_step, bandwidth, bytes_step / bandwidth);
  if (fresh) std::fprintf(csv, "N,threads,pairs_per_bubble,rebuilds_per_step,eval_ns,eval_no_term_ns,eval_energy_ns,rebuild_sorted_ns,"
                    "rebuild_in_place_ns,step_ns,traversal_ns,arithmetic_ns,rebuild_ns,integrator_ns,arith_floor_ns_per_pair,"
                    "arith_floor_ns,bytes_per_step,bandwidth_floor_ns,layout_arrays_ns,layout_records_ns,layout_i_once_ns\n");
  std::fprintf(csv, "%.0f,%d,%.3f,%.5f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.4f,%.3f,%.0f,%.3f,%.3f,%.3f,%.3f\n", n,
               omp_get_max_threads(), pairs_per_bubble, builds_per_step, tf * per, t0 * per, te * per, tr * per, tn * per,
               ts * per, trav, arith, reb, integ, paper_terms ? tl / double(np) * 1e9 : 0.0, floor_arith, bytes_step,
               bytes_step / bandwidth, lay[0] * per, lay[1] * per, lay[2] * per);
  std::fclose(csv);
  if (!same_bits) { std::fprintf(stderr, "micro_forces: the traversal layouts gave different forces\n"); return 3; }
  return sink == 12345.678 ? 1 : 0;  // keeps the lanes' results alive
}
