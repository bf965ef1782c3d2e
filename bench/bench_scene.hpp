#pragma once
// What the stepping benchmarks (bench_engine, bench_balance, lammps_packing)
// share: the benchmark channel, N mobile bubbles at phi = 0.95, w = 0.75,
// aspect 3, walls, the given force terms, dt = 0.01, m = 0.1, prepared by
// FIRE to 1e-4 <R> (looser than a run's 1e-10: benchmarks measure
// stepping, not preparation); the timed stepping of a copy of it; and the
// parsing of an N,N,.. list.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "foamjam/sim/run.hpp"
#include "foamjam/sim/time_loop.hpp"

namespace foamjam::bench {

inline std::string scene_text(long N, const std::string& forces) {
  return R"({"seed": 1, "geometry": {"N": )" + std::to_string(N) +
         R"(, "phi": 0.95, "aspect": 3, "w": 0.75}, "forces": )" + forces +
         R"(, "dynamics": {"dt": 0.01, "mass": 0.1}, "prepare": {"tolerance": 1e-4}})";
}
// The paper's model: every term, hard attraction alpha = 1, the paper's
// inlet drive at F_d = 0.5 (which saturates: the driven bubbles leave the
// inlet and the list is rebuilt every few steps, REPRODUCTION.md).
inline const char* kPaper =
    R"({"repulsion": {}, "attraction": {"alpha": 1.0}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.5}})";
// The same model with the body-force drive at F_d = 0.3, which holds its
// total: a foam flowing steadily at ~6 F_d^u (v_c ~ 0.25), the engine
// benchmark's main rows.
inline const char* kPaperBody =
    R"({"repulsion": {}, "attraction": {"alpha": 1.0}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.3, "mode": "body"}})";

// `steps` steps from a copy of `prepared` at `threads` threads, in as few
// parallel regions as the list allows (Integrator::advance), timed from
// the first step; no output. The stepped state comes back for its hash and
// list counts. A bad step ends the benchmark (exit 3, naming `who`).
struct Timed {
  double seconds;
  System sys;
  std::size_t integrator_bytes;
};
inline Timed time_advance(const Scene& s, const System& prepared, long steps, int threads, const char* who) {
  omp_set_num_threads(threads);
  Timed r{0, prepared, 0};
  auto integ = make_integrator(s);
  r.sys.compute_forces(false);
  const auto t0 = std::chrono::steady_clock::now();
  long done = 0;
  if (r.sys.domain.outlet.mode != OutletMode::none) {
    // A hopper's outlet acts between steps: the run's loop, no observers.
    LoopSpec spec;
    spec.to = steps;
    spec.dt = s.dynamics.dt;
    spec.v_max = s.stability.v_max;
    try {
      run_loop(r.sys, *integ, {}, spec);
    } catch (const StepFailure& e) {
      std::fprintf(stderr, "%s: %s\n", who, e.what());
      std::exit(3);
    }
  } else if (integ->advance(r.sys, steps, done).bad) {
    std::fprintf(stderr, "%s: unstable\n", who);
    std::exit(3);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.integrator_bytes = integ->bytes();
  return r;
}

// The least time per call of f over `rounds` rounds of `reps` calls.
template <class F>
double best_of(F&& f, int reps, int rounds = 7) {
  double b = 1e30;
  for (int r = 0; r < rounds; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < reps; ++k) f();
    b = std::min(b, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps);
  }
  return b;
}

// "A,B,.." into integers >= least; false (out unspecified) on anything else.
inline bool parse_counts(const std::string& arg, long least, std::vector<long>& out) {
  out.clear();
  std::size_t a = 0;
  while (a < arg.size()) {
    std::size_t b = arg.find(',', a);
    if (b == std::string::npos) b = arg.size();
    const std::string tok = arg.substr(a, b - a);
    char* end = nullptr;
    const long v = std::strtol(tok.c_str(), &end, 10);
    if (tok.empty() || *end || v < least) return false;
    out.push_back(v);
    a = b + 1;
  }
  return !out.empty();
}

}  // namespace foamjam::bench
