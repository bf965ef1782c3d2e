// Long-run check (issue 6): steps a scene (default: the paper's,
// sweeps/scenes/paper.json) for many steps (default 1e6) and every
// `every` steps checks that no bubble is lost or duplicated (ids), that the
// walls have not moved by a bit, that the state is finite and inside the
// channel, and records the energies. Prints a summary, writes
// bench/results/long_run.json (or --out DIR), exits 1 if a check failed.
// A benchmark-style executable, not a ctest test (about a minute per 1e6
// steps of 1000 bubbles); ctest runs a 2e4-step version.
//
// Usage: long_run [--scene FILE] [--steps N] [--every K] [--out DIR]
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "foamjam/core/error.hpp"
#include "foamjam/sim/run.hpp"

using namespace foamjam;

int main(int argc, char** argv) {
  std::string scene_path = "sweeps/scenes/paper.json", out = "bench/results";
  long steps = 1000000, every = 10000;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--scene") && i + 1 < argc) scene_path = argv[++i];
    else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc) steps = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--every") && i + 1 < argc) every = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
    else { std::fprintf(stderr, "usage: long_run [--scene FILE] [--steps N] [--every K] [--out DIR]\n"); return 2; }
  }
  if (steps < 1 || every < 1) { std::fprintf(stderr, "long_run: --steps and --every must be >= 1\n"); return 2; }
  Scene s;
  try {
    s = load_scene_file(scene_path);
  } catch (const InputError& e) {
    std::fprintf(stderr, "long_run: %s\n", e.what());
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  const std::size_t n = sys.p.size(), nm = sys.p.n_mobile;
  std::vector<double> wx(n), wy(n);
  for (std::size_t k = nm; k < n; ++k) { wx[sys.p.id[k]] = sys.p.x[k]; wy[sys.p.id[k]] = sys.p.y[k]; }
  double e_max = 0, e_min = 1e300, ke_max = 0;
  long checks = 0, failures = 0;
  std::string first_failure;
  auto fail = [&](long step, const std::string& what) {
    if (failures++ == 0) first_failure = "step " + std::to_string(step) + ": " + what;
  };
  for (long k = 1; k <= steps; ++k) {
    const bool check = k % every == 0 || k == steps;
    StepResult r = pr.integrator->step(sys, check);
    if (r.bad) {
      std::string what;
      sys.find_bad_bubble(s.stability.v_max, what);
      fail(k, "bad state: " + what + r.error);
      break;
    }
    if (!check) continue;
    ++checks;
    if (sys.p.size() != n || sys.p.n_mobile != nm) fail(k, "bubble count changed");
    std::vector<int> seen(n, 0);
    for (std::size_t q = 0; q < sys.p.size(); ++q) if (sys.p.id[q] < n) ++seen[sys.p.id[q]];
    if (std::count(seen.begin(), seen.end(), 1) != long(n)) fail(k, "an id is missing or duplicated");
    for (std::size_t q = nm; q < sys.p.size(); ++q)
      if (sys.p.x[q] != wx[sys.p.id[q]] || sys.p.y[q] != wy[sys.p.id[q]]) { fail(k, "a wall bubble moved"); break; }
    const double ke = sys.kinetic_energy();
    const double e = ke + r.pair.elastic + r.pair.attractive;
    if (!std::isfinite(e)) fail(k, "non-finite energy");
    e_max = std::max(e_max, e);
    e_min = std::min(e_min, e);
    ke_max = std::max(ke_max, ke);
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %ld steps (%g tau) of %zu bubbles (%zu mobile), %d thread(s), %.1f s\n", scene_path.c_str(), steps,
              double(steps) * s.dynamics.dt, n, nm, omp_get_max_threads(), secs);
  std::printf("  %ld checks every %ld steps: %s\n", checks, every,
              failures ? ("FAILED (" + std::to_string(failures) + "): " + first_failure).c_str()
                       : "bubble count, ids, walls to the bit, finite state: all kept");
  std::printf("  energy (kinetic + elastic + attractive) at the checks: min %.6g, max %.6g; max kinetic %.6g\n", e_min,
              e_max, ke_max);
  const std::string path = out + "/long_run.json";
  if (std::FILE* f = std::fopen(path.c_str(), "w")) {
    std::fprintf(f,
                 "{\"scene\": \"%s\", \"steps\": %ld, \"tau\": %g, \"bubbles\": %zu, \"mobile\": %zu, \"threads\": %d, "
                 "\"seconds\": %.1f, \"checks\": %ld, \"every\": %ld, \"failures\": %ld, \"first_failure\": \"%s\", "
                 "\"energy_min\": %.6g, \"energy_max\": %.6g, \"kinetic_max\": %.6g}\n",
                 scene_path.c_str(), steps, double(steps) * s.dynamics.dt, n, nm, omp_get_max_threads(), secs, checks,
                 every, failures, first_failure.c_str(), e_min, e_max, ke_max);
    std::fclose(f);
    std::printf("wrote %s\n", path.c_str());
  }
  return failures ? 1 : 0;
}
