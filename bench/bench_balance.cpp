// Load balance under a competing process: what two threads gain over one
// when another process takes a share of the second core (a cluster node's
// other job, this VM's host). The engine's threads are pinned to cores 0
// and 1; a child process pinned to core 1 spins for ON ms and sleeps for
// OFF ms, over and over, while the two threads step. The threads' shares
// of the work follow their measured busy times (NeighbourList::rebalance,
// which the reference integrator runs between steps), so the thread on
// the shared core should lose work within a few steps.
//
// Rows, alternating in rounds so that all three see the same spells of the
// machine, best of 3 each: one thread (core 0), two threads, two threads
// with the competitor. "t0 share" is the fraction of the bubbles thread 0
// owns at the end of the run (0.5 = the even split of the weights).
// The paper's model as in bench_engine (bench_scene.hpp), reference
// integrator, warm-up 300 steps.
//
// Usage: bench_balance [--sizes N,N,..] [--duty ON,OFF] [--out DIR]
//   defaults: N = 10000,100000; duty 3,7 (the competitor runs 30 % of the
//   time); writes DIR/balance.csv (default bench/results).
#include <omp.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "bench_scene.hpp"
#include "foamjam/sim/run.hpp"

using namespace foamjam;
using Clock = std::chrono::steady_clock;

namespace {

bool pin_to(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  return sched_setaffinity(0, sizeof(set), &set) == 0;
}

// A child process on `cpu`: ON ms spinning, OFF ms asleep, until killed.
pid_t start_competitor(int cpu, int on_ms, int off_ms) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  pin_to(cpu);
  volatile double x = 0;
  for (;;) {
    const auto t0 = Clock::now();
    while (Clock::now() - t0 < std::chrono::milliseconds(on_ms)) x = x + 1.0;
    std::this_thread::sleep_for(std::chrono::milliseconds(off_ms));
  }
}

struct Run { double seconds; double share; };

Run time_run(const Scene& s, const System& prepared, long steps, int threads) {
  const bench::Timed t = bench::time_advance(s, prepared, steps, threads, "bench_balance");
  const double share = threads == 2 ? double(t.sys.nl.owned(0, 2).k1) / double(t.sys.p.size()) : 1.0;
  return {t.seconds, share};
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<long> sizes = {10000, 100000}, duty = {3, 7};
  std::string out = "bench/results";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--sizes") && i + 1 < argc) {
      if (!bench::parse_counts(argv[++i], 1, sizes)) { std::fprintf(stderr, "bench_balance: --sizes: got %s; expected N,N,.. (integers >= 1)\n", argv[i]); return 2; }
    } else if (!std::strcmp(argv[i], "--duty") && i + 1 < argc) {
      if (!bench::parse_counts(argv[++i], 1, duty) || duty.size() != 2) { std::fprintf(stderr, "bench_balance: --duty: got %s; expected ON,OFF (milliseconds >= 1)\n", argv[i]); return 2; }
    } else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) {
      out = argv[++i];
    } else {
      std::fprintf(stderr, "usage: bench_balance [--sizes N,N,..] [--duty ON,OFF] [--out DIR]\n");
      return 2;
    }
  }
  if (omp_get_num_procs() < 2) { std::fprintf(stderr, "bench_balance: needs 2 cores, found %d\n", omp_get_num_procs()); return 2; }
  // The team's threads pinned: thread t to core t (the main thread, and so
  // every one-thread run, to core 0).
  bool pinned = true;
#pragma omp parallel num_threads(2) reduction(&& : pinned)
  pinned = pin_to(omp_get_thread_num());
  if (!pinned) { std::fprintf(stderr, "bench_balance: cannot pin threads to cores 0 and 1\n"); return 2; }
  std::FILE* csv = std::fopen((out + "/balance.csv").c_str(), "w");
  if (!csv) { std::fprintf(stderr, "bench_balance: cannot write to %s (does it exist?)\n", out.c_str()); return 2; }
  std::fprintf(csv, "N,mode,threads,steps,seconds,ns_per_bubble_step,speedup_vs_1,thread0_share,duty_on_ms,duty_off_ms\n");
  std::printf("competitor on core 1: %ld ms on, %ld ms off\n", duty[0], duty[1]);
  std::printf("%9s  %-22s %8s %10s %8s %9s\n", "N", "run", "steps", "ns/b-step", "speedup", "t0 share");
  for (long N : sizes) {
    Scene s = parse_scene_text(bench::scene_text(N, bench::kPaper), "bench");
    omp_set_num_threads(2);
    Prepared pr = prepare_scene(s);
    for (int k = 0; k < 300; ++k) pr.integrator->step(pr.sys, false);
    // About 2 s of one-thread stepping per run.
    const long steps = std::max(50L, long(2.0 / (40e-9 * double(N))));
    Run best[3] = {{1e300, 0}, {1e300, 0}, {1e300, 0}};
    for (int round = 0; round < 3; ++round)
      for (int mode = 0; mode < 3; ++mode) {
        const pid_t comp = mode == 2 ? start_competitor(1, int(duty[0]), int(duty[1])) : 0;
        const Run r = time_run(s, pr.sys, steps, mode == 0 ? 1 : 2);
        if (comp > 0) { kill(comp, SIGKILL); waitpid(comp, nullptr, 0); }
        if (r.seconds < best[mode].seconds) best[mode] = r;
      }
    const char* names[3] = {"1 thread", "2 threads", "2 threads + competitor"};
    for (int mode = 0; mode < 3; ++mode) {
      const double ns = best[mode].seconds / double(steps) / double(N) * 1e9;
      const double sp = best[0].seconds / best[mode].seconds;
      std::printf("%9ld  %-22s %8ld %10.2f %8.2f %9.3f\n", N, names[mode], steps, ns, sp, best[mode].share);
      std::fprintf(csv, "%ld,%s,%d,%ld,%.6g,%.4g,%.4g,%.4f,%ld,%ld\n", N, mode == 0 ? "one" : mode == 1 ? "two" : "two_competitor",
                   mode == 0 ? 1 : 2, steps, best[mode].seconds, ns, sp, best[mode].share, duty[0], duty[1]);
    }
    std::fflush(stdout);
  }
  std::fclose(csv);
  std::printf("\nwrote %s/balance.csv\n", out.c_str());
  return 0;
}
