// What recording the realised drive and the holding drive modes cost, on
// the prepared paper packing (or the scene given as argv[1]) at the
// current OMP_NUM_THREADS: for each drive mode, the time of one step, of
// one DriveSample (what a run adds at every observables sample: the driven
// count and the wall-force sum) and, for the plug, of the edge selection it
// runs before each force evaluation. Best of 7 repeats. Prints a table and
// writes bench/results/drive_cost.json (or argv[2]).
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "foamjam/sim/run.hpp"

using namespace foamjam;

int main(int argc, char** argv) {
  const std::string scene = argc > 1 ? argv[1] : "sweeps/scenes/paper.json";
  const std::string out = argc > 2 ? argv[2] : "bench/results/drive_cost.json";
  std::FILE* js = std::fopen(out.c_str(), "w");
  if (!js) {
    std::fprintf(stderr, "drive_cost: cannot write %s (run from the repository root)\n", out.c_str());
    return 2;
  }
  auto best = [](auto&& f, int reps) {
    double b = 1e30;
    for (int r = 0; r < 7; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < reps; ++k) f();
      b = std::min(b, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps);
    }
    return b;
  };
  std::printf("%s, %d threads\n%-6s %12s %14s %10s %16s %10s\n", scene.c_str(), omp_get_max_threads(), "mode",
              "step [us]", "sample [us]", "sample/10 steps", "plug edge [us]", "edge/eval");
  std::fprintf(js, "{\"scene\": \"%s\", \"threads\": %d, \"modes\": [", scene.c_str(), omp_get_max_threads());
  bool first = true;
  for (const char* mode : {"inlet", "body", "plug"}) {
    Scene s = load_scene_file(scene);
    s.drive.mode = mode;
    s.drive.F_d = 0.1;
    Prepared pr = prepare_scene(s);
    System& sys = pr.sys;
    for (int k = 0; k < 200; ++k) pr.integrator->step(sys, false);  // a flowing state
    const double ts = best([&] { pr.integrator->step(sys, false); }, 200);
    volatile double sink = 0;
    const double td = best([&] { sink = sink + sys.drive_sample().force; }, 2000);
    const double te = std::string(mode) == "plug" ? best([&] { sys.update_drive(); }, 2000) : 0.0;
    // Per observables sample (every 10 steps by default) against 10 steps;
    // the plug's selection runs at each of a step's 2 force evaluations.
    std::printf("%-6s %12.2f %14.3f %9.2f %% %16.3f %9.2f %%\n", mode, ts * 1e6, td * 1e6, 100 * td / (10 * ts),
                te * 1e6, 100 * 2 * te / ts);
    std::fprintf(js, "%s{\"mode\": \"%s\", \"step_s\": %.6g, \"drive_sample_s\": %.6g, \"plug_edge_s\": %.6g}",
                 first ? "" : ", ", mode, ts, td, te);
    first = false;
  }
  std::fprintf(js, "]}\n");
  std::fclose(js);
  return 0;
}
