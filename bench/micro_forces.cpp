// Micro-benchmark: one force evaluation and one neighbour-list rebuild on
// the prepared paper packing (or a scene given as argv[1]). Prints ns per
// bubble for each; keeps the minimum over repeats.
#include <omp.h>

#include <chrono>
#include <cstdio>

#include "foamjam/sim/run.hpp"

using namespace foamjam;
int main(int argc, char** argv) {
  Scene s = load_scene_file(argc > 1 ? argv[1] : "sweeps/scenes/paper.json");
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  // Move a little so the state is a flowing one.
  for (int k = 0; k < 200; ++k) pr.integrator->step(sys, false);
  const double n = double(sys.p.n_mobile);
  auto best = [&](auto&& f, int reps) {
    double b = 1e30;
    for (int r = 0; r < 7; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < reps; ++k) f();
      b = std::min(b, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps);
    }
    return b;
  };
  const double tf = best([&] { sys.compute_forces(false); }, 200);
  const double t0m = best([&] { sys.compute_forces_masked(0, false, false); }, 200);
  const double trep = best([&] { sys.compute_forces_masked(kRepulsion, false, false); }, 200);
  std::printf("no terms (loop overhead) %8.2f ns/bubble, repulsion only %8.2f ns/bubble\n", t0m / n * 1e9, trep / n * 1e9);
  const double te = best([&] { sys.compute_forces(true); }, 50);
  const double tr = best([&] { sys.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now); }, 20);
  const double tn = best([&] { sys.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now); }, 20);
  const double ts = best([&] { pr.integrator->step(sys, false); }, 200);
  std::printf("threads %d  N %.0f  list entries/bubble %.2f  builds so far %ld\n", omp_get_max_threads(), n,
              double(sys.nl.pairs()) / double(sys.p.size()), sys.nl.builds());
  std::printf("force eval        %8.2f ns/bubble\n", tf / n * 1e9);
  std::printf("force eval+energy %8.2f ns/bubble\n", te / n * 1e9);
  std::printf("rebuild sorted    %8.2f ns/bubble\n", tr / n * 1e9);
  std::printf("rebuild in place  %8.2f ns/bubble\n", tn / n * 1e9);
  std::printf("full step         %8.2f ns/bubble  (%.3g bubble-steps/s)\n", ts / n * 1e9, n / ts);
}
