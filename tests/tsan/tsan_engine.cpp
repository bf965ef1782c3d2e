// ThreadSanitizer driver for the parallel engine (scripts/tsan.sh): a
// flowing 3000-bubble channel with every term, stepped at 2 OpenMP threads
// through force evaluations, list rebuilds (sorted and not) and the three
// integrators; each result must equal the 1-thread run to the bit. Built
// with clang -fsanitize=thread against LLVM's libomp with the Archer tool,
// so OpenMP's own synchronisation is understood and any report is a real
// race in foamjam's loops.
#include <omp.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "foamjam/integrators/integrator.hpp"
#include "foamjam/model/prepare.hpp"
#include "foamjam/model/system.hpp"
#include "foamjam/scene/scene.hpp"
#include "../state_hash.hpp"

using namespace foamjam;

namespace {

std::uint64_t run(const std::string& integrator, double mass, int threads) {
  omp_set_num_threads(threads);
  Scene s = parse_scene_text(
      R"({"seed": 3, "geometry": {"N": 3000, "phi": 0.95, "aspect": 3}, "forces": {"repulsion": {}, "attraction": {"alpha": 1},
          "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.8}}, "neighbours": {"sort_every": 3},
          "dynamics": {"integrator": ")" + integrator + R"(", "mass": )" + std::to_string(mass) + R"(}, "prepare": {"tolerance": 1e-3}})",
      "tsan");
  System sys = build_system(s);
  minimize_fire(sys, 1e-3, 20000);
  set_drive_from_count(sys, s);
  sys.refresh_neighbours(foamjam::System::ListOrder::sort_when_due, foamjam::System::ListRebuild::now);
  sys.compute_forces(false);
  auto integ = make_integrator(s);
  for (int k = 0; k < 150; ++k)
    if (integ->step(sys, k % 10 == 0).bad) { std::fprintf(stderr, "tsan_engine: unstable run\n"); return 0; }
  // Then steps grouped in one parallel region each (Integrator::advance).
  for (int k = 0; k < 4; ++k) {
    // A skewed load (not a result) so that the balance decides between two
    // steps inside the region, thread 0 reading every slot (rebalance).
    BusySlot* busy = sys.nl.busy_slots(team_threads());
    if (threads == 2) { busy[0].seconds = 0.05 * (k + 1); busy[1].seconds = 0.03; }
    long done = 0;
    if (integ->advance(sys, 37, done).bad) { std::fprintf(stderr, "tsan_engine: unstable run\n"); return 0; }
  }
  return fjt::state_hash(sys);
}

}  // namespace

int main() {
  int fail = 0;
  for (const auto& [integ, mass] : std::vector<std::pair<std::string, double>>{
           {"crank_nicolson_pc", 0.1}, {"euler", 0.1}, {"implicit_euler", 0.02}}) {
    const std::uint64_t h1 = run(integ, mass, 1), h2 = run(integ, mass, 2);
    std::printf("%-18s 1 thread %016llx, 2 threads %016llx %s\n", integ.c_str(), (unsigned long long)h1,
                (unsigned long long)h2, h1 == h2 && h1 != 0 ? "equal" : "DIFFERENT");
    fail |= !(h1 == h2 && h1 != 0);
  }
  return fail;
}
