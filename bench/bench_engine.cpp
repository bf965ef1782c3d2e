// Engine throughput: bubble-steps per second and bytes per bubble for the
// paper's model (all terms, alpha = 1, crank_nicolson_pc, two force
// evaluations per step) driven by the body force at F_d = 0.3 (a steadily
// flowing foam) at N = 1e3 .. 1e6 and 1, 2 threads, and one row at
// N = 1e4 with the paper's inlet drive at F_d = 0.5 (it saturates, and its
// list is rebuilt every few steps: a drive artefact, labelled); then the
// cost of each physics term in one force evaluation at N = 1e4. Prints tables with the final state
// hash (equal across thread counts) and writes CSV and JSON.
//
// Method: the packing is prepared once per N (FIRE to 1e-4 <R>, looser than
// a run's 1e-10: this measures stepping, not preparation), driven for a
// warm-up so the flow and the neighbour-list rebuild rate are those of a
// flowing foam, then timed over a fixed number of steps, best of 5 at each
// thread count, the one- and two-thread runs alternating. No output or
// observables are written in the timed loop.
//
// Then what a domain costs: the channel with an obstacle against the plain
// channel (docs/geometries.md).
//
// Usage: bench_engine [--quick] [--out DIR] [--only engine|terms|analysis|geometry]
//                     [--sizes N,N,..] [--warm STEPS]
//   --quick: N <= 1e5; --only: one part (its CSV only, no JSON);
//   --sizes A,B,..: engine rows for these N only (for profiling; writes
//   into --out like any run); --warm: warm-up steps before timing
//   (default 1000, 300 at N >= 1e5): a long warm-up times a foam that has
//   flowed far from its prepared order (memory order, list re-sorts).
#include <omp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <thread>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bench_scene.hpp"
#include "foamjam/sim/run.hpp"

using namespace foamjam;
using foamjam::bench::kPaper;
using foamjam::bench::kPaperBody;
using foamjam::bench::scene_text;
using Clock = std::chrono::steady_clock;

namespace {

std::uint64_t state_hash(const System& sys) {
  std::uint64_t h = 1469598103934665603ULL;
  std::vector<double> v(2 * sys.p.size());
  for (std::size_t k = 0; k < sys.p.size(); ++k) { v[2 * sys.p.id[k]] = sys.p.x[k]; v[2 * sys.p.id[k] + 1] = sys.p.y[k]; }
  const auto* c = reinterpret_cast<const unsigned char*>(v.data());
  for (std::size_t k = 0; k < v.size() * 8; ++k) { h ^= c[k]; h *= 1099511628211ULL; }
  return h;
}

struct Timing { double seconds; long steps; std::uint64_t hash; long rebuilds; std::size_t bytes; };

// Time `steps` steps from a copy of the prepared state at 1 and 2 threads,
// best of `reps` each. The two thread counts alternate (1, 2, 1, 2, ...),
// so that both see the same spells of this shared machine: a block of
// one-thread runs followed by a block of two-thread runs compared two
// different machines whenever the host changed in between.
std::array<Timing, 2> time_steps(const Scene& s, const System& prepared, long steps, int reps) {
  std::array<Timing, 2> best{Timing{1e300, steps, 0, 0, 0}, Timing{1e300, steps, 0, 0, 0}};
  for (int r = 0; r < reps; ++r)
    for (int threads : {1, 2}) {
      Timing& b = best[std::size_t(threads - 1)];
      const long b0 = prepared.nl.builds();
      const bench::Timed t = bench::time_advance(s, prepared, steps, threads, "bench_engine");
      if (t.seconds < b.seconds) {
        b.seconds = t.seconds;
        b.hash = state_hash(t.sys);
        b.rebuilds = t.sys.nl.builds() - b0;
        b.bytes = t.sys.bytes() + t.integrator_bytes;
      }
    }
  return best;
}

// Core-to-core latency: two threads hand one cache line back and forth;
// half a round trip is one line transfer. On a VM this moves with where the
// host places the two vCPUs (measured 50-230 ns on this project's machine)
// and it sets what two threads can gain on small scenes: every barrier and
// every bubble at a thread boundary costs a few transfers per step.
// The two threads are an OpenMP team, so that OMP_PROC_BIND puts them on
// two cores (a std::thread would inherit the main thread's one-core
// binding, and two spinning threads on one core hang); each yields after a
// while, in case they share a core anyway.
double line_transfer_ns() {
  alignas(64) static std::atomic<int> flag{0};
  flag.store(0);
  const int iters = 100000;
  auto wait_for = [](int v) {
    for (int spins = 0; flag.load(std::memory_order_acquire) != v; ++spins)
      if (spins > 100000) std::this_thread::yield();
  };
  double dt = 0;
  int team = 0;
#pragma omp parallel num_threads(2)
  {
#pragma omp single
    team = omp_get_num_threads();
    if (team == 2) {
      if (omp_get_thread_num() == 1) {
        for (int k = 0; k < iters; ++k) {
          wait_for(2 * k + 1);
          flag.store(2 * k + 2, std::memory_order_release);
        }
      } else {
        const auto t0 = Clock::now();
        for (int k = 0; k < iters; ++k) {
          flag.store(2 * k + 1, std::memory_order_release);
          wait_for(2 * k + 2);
        }
        dt = std::chrono::duration<double>(Clock::now() - t0).count();
      }
    }
  }
  return team == 2 ? dt / iters / 2 * 1e9 : 0.0;
}

long rss_kib() {
  std::ifstream f("/proc/self/status");
  std::string k;
  while (f >> k) {
    if (k == "VmRSS:") { long v; f >> v; return v; }
  }
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string out = "bench/results", only, sizes_arg;
  long warm_arg = -1;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else if (!std::strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
    else if (!std::strcmp(argv[i], "--sizes") && i + 1 < argc) sizes_arg = argv[++i];
    else if (!std::strcmp(argv[i], "--warm") && i + 1 < argc) {
      char* end = nullptr;
      warm_arg = std::strtol(argv[++i], &end, 10);
      if (*end || warm_arg < 0) { std::fprintf(stderr, "bench_engine: --warm: got %s; expected an integer >= 0\n", argv[i]); return 2; }
    }
    else { std::fprintf(stderr, "usage: bench_engine [--quick] [--out DIR] [--only engine|terms|analysis|geometry] [--sizes N,N,..] [--warm STEPS]\n"); return 2; }
  }
  if (!only.empty() && only != "engine" && only != "terms" && only != "analysis" && only != "geometry") {
    std::fprintf(stderr, "bench_engine: --only: got %s; expected engine, terms, analysis or geometry\n", only.c_str());
    return 2;
  }
  auto want = [&](const char* part) { return only.empty() || only == part; };
  std::vector<long> sizes = {1000, 10000, 100000, 1000000};
  if (quick) sizes.pop_back();
  if (!sizes_arg.empty() && !bench::parse_counts(sizes_arg, 100, sizes)) {
    std::fprintf(stderr, "bench_engine: --sizes: got %s; expected integers >= 100 separated by commas\n", sizes_arg.c_str());
    return 2;
  }
  // The analysis part's scenes, read before anything is written (paths
  // relative to the repository root, where the README runs this from).
  Scene plain, all;
  if (want("analysis")) {
    try {
      plain = load_scene_file("sweeps/scenes/paper.json");
      all = load_scene_file("sweeps/scenes/paper_measure.json");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_engine: %s (run it from the repository root: ./build/bench/bench_engine)\n", e.what());
      return 2;
    }
  }
  {
    std::error_code ec;
    std::filesystem::create_directories(out, ec);
    if (ec) { std::fprintf(stderr, "bench_engine: --out: got %s; cannot create it (%s)\n", out.c_str(), ec.message().c_str()); return 2; }
  }
  // Each part writes its CSV; the JSON (all parts) only on a full run.
  std::FILE* devnull = std::fopen("/dev/null", "w");
  std::FILE* csv = want("engine") ? std::fopen((out + "/engine.csv").c_str(), "w") : devnull;
  std::FILE* js = only.empty() ? std::fopen((out + "/engine.json").c_str(), "w") : devnull;
  if (!csv || !js || !devnull) { std::fprintf(stderr, "bench_engine: cannot write to %s (does it exist?)\n", out.c_str()); return 2; }
  std::fprintf(csv, "N,threads,steps,seconds,bubble_steps_per_s,ns_per_bubble_step,speedup_vs_1,bytes_per_bubble,rss_bytes_per_bubble,rebuild_every,state_hash,line_transfer_ns,drive\n");
  const double lt_ns = line_transfer_ns();
  std::printf("core-to-core cache-line transfer: %.0f ns (two threads handing one line back and forth)\n", lt_ns);
  std::fprintf(js, "{\n  \"model\": \"paper (alpha=1, all terms), crank_nicolson_pc, dt=0.01, m=0.1, neighbours.skin=0.5 (default); drive per row\",\n  \"line_transfer_ns\": %.1f,\n  \"rows\": [\n", lt_ns);
  std::printf("%9s %3s %8s %14s %10s %8s %9s %9s %8s  %-16s %7s %s\n", "N", "thr", "steps", "bubble-steps/s", "ns/b-step",
              "speedup", "B/bubble", "RSS B/b", "rebuild", "state hash", "xfer ns", "drive");
  bool first_row = true;
  if (!want("engine")) sizes.clear();
  // The body-drive rows, then the labelled inlet row at N = 1e4 (when 1e4
  // is among the sizes).
  struct EngineRow { long N; const char* drive; const char* forces; };
  std::vector<EngineRow> engine_rows;
  for (long N : sizes) engine_rows.push_back({N, "body F_d=0.3", kPaperBody});
  if (std::find(sizes.begin(), sizes.end(), 10000L) != sizes.end())
    engine_rows.push_back({10000, "inlet F_d=0.5 (saturated)", kPaper});
  for (const EngineRow& row : engine_rows) {
    const long N = row.N;
    const long rss0 = rss_kib();
    Scene s = parse_scene_text(scene_text(N, row.forces), "bench");
    omp_set_num_threads(2);
    Prepared pr = prepare_scene(s);
    const long warm = warm_arg >= 0 ? warm_arg : N >= 100000 ? 300 : 1000;
    for (long k = 0; k < warm; ++k) pr.integrator->step(pr.sys, false);
    const long steps = N >= 1000000 ? 150 : N >= 100000 ? 200 : N >= 10000 ? 1000 : 5000;
    const double lt = line_transfer_ns();  // at this row's time
    const std::array<Timing, 2> both = time_steps(s, pr.sys, steps, 5);
    const long rss = rss_kib();
    double t1 = 0;
    for (int threads : {1, 2}) {
      const Timing& t = both[std::size_t(threads - 1)];
      const double rate = double(N) * double(steps) / t.seconds;
      if (threads == 1) t1 = t.seconds;
      const double speedup = t1 / t.seconds;
      const double bpb = double(t.bytes) / double(N);
      const double rss_bpb = double(rss - rss0) * 1024.0 / double(N);
      const double every = t.rebuilds > 0 ? double(steps) / double(t.rebuilds) : 0.0;
      std::printf("%9ld %3d %8ld %14.4g %10.2f %8.2f %9.1f %9.1f %8.1f  %016llx %7.0f %s\n", N, threads, steps, rate,
                  1e9 / rate, speedup, bpb, rss_bpb, every, (unsigned long long)t.hash, lt, row.drive);
      std::fflush(stdout);
      std::fprintf(csv, "%ld,%d,%ld,%.6g,%.6g,%.4g,%.4g,%.1f,%.1f,%.2f,%016llx,%.1f,%s\n", N, threads, steps, t.seconds,
                   rate, 1e9 / rate, speedup, bpb, rss_bpb, every, (unsigned long long)t.hash, lt, row.drive);
      std::fprintf(js, "%s    {\"N\": %ld, \"threads\": %d, \"drive\": \"%s\", \"bubble_steps_per_s\": %.6g, \"speedup_vs_1\": %.4g, "
                   "\"bytes_per_bubble\": %.1f, \"state_hash\": \"%016llx\", \"line_transfer_ns\": %.1f}", first_row ? "" : ",\n",
                   N, threads, row.drive, rate, speedup, bpb, (unsigned long long)t.hash, lt);
      first_row = false;
    }
  }
  std::fprintf(js, "\n  ],\n  \"terms\": [\n");
  // Cost of each term: one force evaluation of one prepared, flowing
  // packing (N = 1e4, the paper's model) with a chosen term set, so every
  // row sees the same geometry and neighbour list. Best of 15 x 100.
  struct Set { const char* name; unsigned mask; bool drive; };
  const Set sets[] = {
      {"none (loop, list, scatter)", 0u, false},
      {"repulsion", kRepulsion, false},
      {"viscous", kViscous, false},
      {"viscous_extended", kViscousExtended, false},
      {"attraction (hard)", kAttraction, false},
      {"attraction (smooth)", kAttraction | kAttractionSmooth, false},
      {"drive", 0u, true},
      {"Durian: repulsion + viscous", kRepulsion | kViscous, false},
      {"paper: all terms + drive", kRepulsion | kAttraction | kViscous | kViscousExtended, true},
  };
  const long NT = 10000;
  std::FILE* tcsv = nullptr;
  if (want("terms")) {
  std::printf("\nterm cost: one force evaluation, N = %ld, 1 thread, same packing and list\n", NT);
  tcsv = std::fopen((out + "/terms.csv").c_str(), "w");
  std::fprintf(tcsv, "terms,ns_per_bubble_per_evaluation\n");
  Scene ts = parse_scene_text(scene_text(NT, kPaper), "bench");
  omp_set_num_threads(2);
  Prepared tp = prepare_scene(ts);
  for (int k = 0; k < 500; ++k) tp.integrator->step(tp.sys, false);
  omp_set_num_threads(1);
  bool first = true;
  for (const Set& set : sets) {
    double bestt = 1e300;
    for (int r = 0; r < 15; ++r) {
      const auto t0 = Clock::now();
      for (int k = 0; k < 100; ++k) tp.sys.compute_forces_masked(set.mask, set.drive, false);
      bestt = std::min(bestt, std::chrono::duration<double>(Clock::now() - t0).count() / 100);
    }
    const double ns = bestt / double(NT) * 1e9;
    std::printf("  %-30s %8.2f ns per bubble per evaluation\n", set.name, ns);
    std::fprintf(tcsv, "\"%s\",%.4g\n", set.name, ns);
    std::fprintf(js, "%s    {\"terms\": \"%s\", \"ns_per_bubble_per_evaluation\": %.4g}", first ? "" : ",\n", set.name, ns);
    first = false;
  }
  }
  std::fprintf(js, "\n  ],\n");
  // What a domain costs per step: the channel with a centred obstacle
  // (radius 6, its ring and backstop) against the same channel without,
  // What a domain costs per mobile bubble-step against the straight
  // channel: N = 1000, alpha = 0.5, one thread; the driven domains (the
  // hopper's drive is its gravity) with the
  // body drive at F_d = 0.3 (all flow), the periodic box, plane Couette
  // and the Lees-Edwards box (its rate gives Couette's U/Ly) undriven; prepared, warmed 1000 steps, then best of 5 x 5000 steps,
  // the rows alternating.
  if (want("geometry")) {
    const char* forces = R"({"repulsion": {}, "attraction": {"alpha": 0.5}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.3, "mode": "body"}})";
    const char* no_drive = R"({"repulsion": {}, "attraction": {"alpha": 0.5}, "viscous": {}, "viscous_extended": {}})";
    const std::string plain_t = scene_text(1000, forces);
    auto with = [&](std::string t, const char* extra) { t.insert(t.size() - 1, extra); return t; };
    struct Row { const char* key; const char* label; std::string text; };
    const std::vector<Row> rows = {
        {"channel", "channel", plain_t},
        {"obstacle", "channel with obstacle (radius 6)", with(plain_t, R"(, "domain": {"kind": "obstacle", "x": 0.5, "y": 0.5, "radius": 6.0})")},
        {"constriction", "constriction (half width, tapered)",
         with(plain_t, R"(, "domain": {"kind": "constriction", "x": 0.5, "width_ratio": 0.5, "length": 0.3, "taper": 0.1})")},
        {"periodic_box", "periodic box (no drive)", with(scene_text(1000, no_drive), R"(, "domain": {"kind": "periodic_box"})")},
        {"couette", "plane Couette (U = 0.2, no drive)", with(scene_text(1000, no_drive), R"(, "domain": {"kind": "couette", "speed": 0.2}, "walls": {"backstop": true})")},
        {"hopper", "hopper (exit 10, angle 30)", with(plain_t, R"(, "domain": {"kind": "hopper", "x": 0.75, "exit_width": 10, "angle": 30})")},
        {"hopper_reinsert", "hopper, reinsert outlet (every 10)",
         with(plain_t, R"(, "domain": {"kind": "hopper", "x": 0.75, "exit_width": 10, "angle": 30, "outlet": "reinsert"})")},
        {"hopper_sink", "hopper, sink (every 10)",
         with(plain_t, R"(, "domain": {"kind": "hopper", "x": 0.75, "exit_width": 10, "angle": 30, "outlet": "sink"})")},
        {"lees_edwards", "Lees-Edwards (rate 0.005, no drive)",
         with(scene_text(1000, no_drive), R"(, "domain": {"kind": "lees_edwards", "shear_rate": 0.005}, "prepare": {"velocities": "affine_shear", "shear_rate": 0.005})")},
    };
    std::vector<Scene> sc;
    for (const Row& r : rows) sc.push_back(parse_scene_text(r.text, std::string("bench ") + r.key));
    std::vector<System> ready;
    for (const Scene& s : sc) {
      omp_set_num_threads(2);
      Prepared pr = prepare_scene(s);
      // Warmed as timed (a hopper's outlet acting), so a reinsert outlet's
      // start (the bubbles below the exit queued) is behind it.
      ready.push_back(bench::time_advance(s, pr.sys, 1000, 2, "bench_engine").sys);
    }
    std::vector<double> best(rows.size(), 1e300), mobile(rows.size(), 0);
    for (int r = 0; r < 5; ++r)
      for (std::size_t k = 0; k < rows.size(); ++k) {
        const bench::Timed t = bench::time_advance(sc[k], ready[k], 5000, 1, "bench_engine");
        if (t.seconds < best[k]) {
          best[k] = t.seconds;
          // The mean of the start's and the end's (an outlet may queue or place bubbles meanwhile).
          mobile[k] = 0.5 * double(ready[k].p.n_mobile + t.sys.p.n_mobile);
        }
      }
    std::printf("\ndomain cost: N = 1000 mobile, alpha = 0.5, 1 thread (the channel, obstacle and constriction with the\n"
                "body drive at F_d = 0.3; ratios to the channel per mobile bubble-step; best of 5 x 5000 steps, the rows alternating;\n"
                "the reinsert outlet per its mean mobile count over the 5000 steps)\n");
    std::FILE* g = std::fopen((out + "/geometry.csv").c_str(), "w");
    if (g) std::fprintf(g, "domain,ns_per_bubble_step,ratio_to_channel\n");
    std::fprintf(js, "  \"domain_cost\": {");
    for (std::size_t k = 0; k < rows.size(); ++k) {
      const double ns = best[k] / (5000.0 * mobile[k]) * 1e9, ratio = ns / (best[0] / (5000.0 * mobile[0]) * 1e9);
      std::printf("  %-36s %8.2f ns per bubble-step (x%.3f)\n", rows[k].label, ns, ratio);
      if (g) std::fprintf(g, "%s,%.4g,%.4g\n", rows[k].key, ns, ratio);
      std::fprintf(js, "%s\"%s_ns\": %.4g", k ? ", " : "", rows[k].key, ns);
    }
    std::fprintf(js, "},\n");
    if (g) std::fclose(g);
  } else {
    std::fprintf(js, "  \"domain_cost\": null,\n");
  }
  if (!want("analysis")) std::fprintf(js, "  \"analysis_cost\": null\n}\n");
  // What analyses cost: the paper scene run (5000 steps, output as in the
  // scene) without analyses, with the cheap ones, and with every one;
  // interleaved, best of 3 each.
  if (want("analysis")) {
    plain.run.transient = all.run.transient = 0;  // measure from the first step
    Scene cheap = all;
    cheap.analysis.contact_changes.reset();
    // Each way of counting neighbour changes alone, at the same cadence
    // (every 10 steps): the overlap contacts and the power triangulation.
    Scene contacts = plain, t1 = plain;
    contacts.analysis.contact_changes = ContactChangesSpec{};
    contacts.analysis.contact_changes->every = 10;
    t1.analysis.neighbour_changes = NeighbourChangesSpec{};
    t1.analysis.neighbour_changes->every = 10;
    // The contact number (rattlers removed) and the MSD (its defaults:
    // every 10 steps, lags to 50 tau), each alone.
    Scene zc = plain, msd = plain;
    zc.analysis.contact_number = ContactNumberSpec{};
    msd.analysis.msd = MsdSpec{};
    const std::string tmp = out + "/.bench_run.h5";
    constexpr int kVariants = 7;
    const Scene* variants[kVariants] = {&plain, &cheap, &all, &contacts, &t1, &zc, &msd};
    const char* labels[kVariants] = {"none", "paper_measure.json less contact_changes", "paper_measure.json (contact_changes every step)",
                                     "contact_changes every 10 alone", "neighbour_changes every 10 alone",
                                     "contact_number every 10 alone", "msd every 10 (max_lag 50) alone"};
    double best[kVariants];
    for (double& b : best) b = 1e300;
    omp_set_num_threads(1);
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < kVariants; ++k) {
        RunOptions o;
        o.output = tmp;
        o.overwrite = true;
        o.steps = 5000;
        best[k] = std::min(best[k], run_scene(*variants[k], o).step_seconds);
      }
    std::remove(tmp.c_str());
    const double n = 5000.0 * 1000.0;
    std::printf("\nanalysis cost: paper scene, 5000 steps, 1 thread, with observables and frames as in the scene\n");
    std::FILE* a = std::fopen((out + "/analysis.csv").c_str(), "w");
    if (a) std::fprintf(a, "analyses,ns_per_bubble_step,ratio_to_none\n");
    for (int k = 0; k < kVariants; ++k) {
      std::printf("  %-40s %8.2f ns per bubble-step (x%.3f)\n", labels[k], best[k] / n * 1e9, best[k] / best[0]);
      if (a) std::fprintf(a, "%s,%.4g,%.4g\n", labels[k], best[k] / n * 1e9, best[k] / best[0]);
    }
    if (a) std::fclose(a);
    std::fprintf(js, "  \"analysis_cost\": {\"none_ns\": %.4g, \"cheap_ns\": %.4g, \"all_ns\": %.4g, \"contacts10_ns\": %.4g, "
                 "\"neighbours10_ns\": %.4g, \"contact_number10_ns\": %.4g, \"msd10_ns\": %.4g}\n}\n",
                 best[0] / n * 1e9, best[1] / n * 1e9, best[2] / n * 1e9, best[3] / n * 1e9, best[4] / n * 1e9,
                 best[5] / n * 1e9, best[6] / n * 1e9);
  }
  if (csv != devnull) std::fclose(csv);
  if (js != devnull) std::fclose(js);
  std::fclose(devnull);
  if (tcsv) std::fclose(tcsv);
  if (only.empty()) std::printf("\nwrote engine.csv, terms.csv, geometry.csv, analysis.csv and engine.json in %s\n", out.c_str());
  else std::printf("\nwrote %s.csv in %s\n", only.c_str(), out.c_str());
  return 0;
}
