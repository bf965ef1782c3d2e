// Engine: random numbers, preparation, stability refusal, wall
// containment, periodic wrap, and bit-identity across thread counts.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>

#include "foamjam/core/error.hpp"
#include "foamjam/core/rng.hpp"
#include "foamjam/sim/run.hpp"
#include "helpers.hpp"

using namespace foamjam;
using fjt::B;

TEST_CASE("triangular radii: support, mean and second moment") {
  Rng rng(11);
  const double w = 0.75;
  const int n = 200000;
  double m1 = 0, m2 = 0, lo = 10, hi = 0;
  for (int i = 0; i < n; ++i) {
    const double r = rng.triangular(1.0, w);
    m1 += r; m2 += r * r; lo = std::min(lo, r); hi = std::max(hi, r);
  }
  m1 /= n; m2 /= n;
  const double sigma = w / std::sqrt(6.0);
  CHECK(std::abs(m1 - 1.0) < 4 * sigma / std::sqrt(double(n)));
  CHECK(m2 == doctest::Approx(1 + w * w / 6).epsilon(3e-3).scale(0));
  CHECK(lo >= 1 - w);
  CHECK(hi <= 1 + w);
  CHECK(lo < 1 - w + 0.02);  // the tails are reached
  // The stream is fixed by the seed (portable: no std distributions).
  Rng a(42), b(42);
  for (int i = 0; i < 10; ++i) CHECK(a.next() == b.next());
}

TEST_CASE("preparation: lattice with walls, minimised below the tolerance") {
  Scene s = parse_scene_text(R"({"seed": 3, "geometry": {"N": 200, "aspect": 2},
                                 "forces": {"repulsion": {}, "attraction": {}, "viscous": {}, "drive": {}}})", "t");
  Prepared pr = prepare_scene(s);
  // (prepare_scene throws unless the minimiser converged: the force
  // balance below is the independent check.)
  CHECK(pr.prepare.iterations > 10);
  System& sys = pr.sys;
  CHECK(sys.p.n_mobile == 200);
  // Walls: two rows spaced <= 2 <R>, touching or overlapping (no gaps).
  const std::size_t nw = sys.p.size() - sys.p.n_mobile;
  CHECK(nw % 2 == 0);
  CHECK(sys.domain.Lx / double(nw / 2) <= 2.0);
  // Every mobile bubble is in force balance to the tolerance's force scale.
  sys.compute_forces_masked(kRepulsion | kAttraction, false, false);
  double fmax = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) fmax = std::max(fmax, std::hypot(sys.p.fx[i], sys.p.fy[i]));
  CHECK(fmax < 1e-9);
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
    CHECK(sys.p.y[i] > 0);
    CHECK(sys.p.y[i] < sys.domain.Ly);
  }
}

TEST_CASE("stability: runs just inside the viscous bound, refused just outside") {
  const std::string base = R"({"seed": 2, "geometry": {"N": 200, "aspect": 2},
      "forces": {"repulsion": {}, "attraction": {}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.6}},
      "run": {"transient": 0, "measure": 20}, "output": {"frames_every": 0}, "stability": {"margin": 1})";
  auto with_mass = [&](double m) {
    return parse_scene_text(base + ", \"dynamics\": {\"mass\": " + std::to_string(m) + "}}", "t");
  };
  Scene s = with_mass(0.2);
  Prepared pr = prepare_scene(s);
  const double value = pr.checks[0].value;  // dt lambda / m at mass 0.2
  const double m_crit = 0.2 * value / 2.0;
  // Just outside: refused, and the message says what to change.
  try {
    prepare_scene(with_mass(0.97 * m_crit));
    FAIL("expected refusal");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("raise dynamics.mass to at least") != std::string::npos);
  }
  // Just inside: accepted, and 2000 steps stay finite and contained.
  Prepared ok = prepare_scene(with_mass(1.03 * m_crit));
  for (int k = 0; k < 2000; ++k) REQUIRE_FALSE(ok.integrator->step(ok.sys, false).bad);
  std::string what;
  CHECK(ok.sys.find_bad_bubble(s.stability.v_max, what) == -1);
  CHECK(ok.sys.kinetic_energy() < 1e3);
}

TEST_CASE("walls contain a bubble thrown at them") {
  Scene s = fjt::scene_of(20, 10, {{10, 5, 1.0, 0.0, -4.0}}, R"({"repulsion": {}, "viscous": {}})",
                          R"("walls": {"radius": 1}, "dynamics": {"mass": 0.2})");
  Prepared pr = prepare_scene(s);
  CHECK(pr.sys.p.size() == 1 + 2 * 10);
  double ymin = 10;
  for (int k = 0; k < 3000; ++k) {
    REQUIRE_FALSE(pr.integrator->step(pr.sys, false).bad);
    ymin = std::min(ymin, pr.sys.p.y[0]);
  }
  CHECK(ymin > 1.0);  // it bounced off the wall row (centres at y = 0, radius 1)
  CHECK(ymin < 2.0);  // and it did reach it
}

TEST_CASE("periodic wrap: a free bubble crosses x = Lx and re-enters at 0") {
  // No forces at all; v = 1.5 for 30 tau crosses the 20-long box twice.
  Scene s = fjt::scene_of(20, 10, {{3, 5, 1.0, 1.5, 0.0}}, R"({})", R"("dynamics": {"mass": 1})");
  Prepared pr = prepare_scene(s);
  for (int k = 0; k < 3000; ++k) pr.integrator->step(pr.sys, false);
  pr.sys.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now);  // wraps x into [0, Lx)
  const double x = pr.sys.p.x[0];
  CHECK(x >= 0);
  CHECK(x < 20);
  CHECK(x == doctest::Approx(std::fmod(3 + 1.5 * 30, 20)).epsilon(1e-10).scale(0));
}

namespace {

std::uint64_t run_small(int threads, long steps) {
  return fjt::hash_after_steps(load_scene_file(FOAMJAM_TEST_DIR "/scenes/small.json"), threads, steps);
}

}  // namespace

// The golden hash was regenerated once when the walls' backstop became the
// default (docs/model-choices.md): this scene's FIRE preparation pushes
// small bubbles across the wall rows' lines, where the backstop acts, so
// its prepared packing and every step after it changed. A run in which no
// bubble reaches the line keeps its bits (test_drive.cpp).
TEST_CASE("determinism: 1 and 2 threads give the same bits, equal to the golden hash") {
  const std::uint64_t h1 = run_small(1, 3000), h2 = run_small(2, 3000);
  CHECK(h1 == h2);
  std::ifstream g(FOAMJAM_TEST_DIR "/golden/small_state_hash.txt");
  std::uint64_t golden = 0;
  g >> golden;
  INFO("state hash after 3000 steps of tests/scenes/small.json: " << h1
       << " (regenerate tests/golden/small_state_hash.txt only on purpose)");
  CHECK(h1 == golden);
}

TEST_CASE("crank_nicolson_pc re-sorts every sort_every builds although most builds happen mid-step") {
  // The predictor's rebuilds (at r*) must not reorder the bubbles; without
  // the overdue sort at the end of a step the memory order would never be
  // refreshed (it was not, before: 0 sorts in 354 builds at N = 1e4).
  const Scene s = load_scene_file(FOAMJAM_TEST_DIR "/scenes/small.json");
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  const long b0 = sys.nl.builds();
  long sorts = 0, worst = 0;
  for (int k = 0; k < 3000; ++k) {
    const long before = sys.nl.builds_since_sort();
    REQUIRE_FALSE(pr.integrator->step(sys, false).bad);
    if (sys.nl.builds_since_sort() < before) ++sorts;
    worst = std::max(worst, sys.nl.builds_since_sort());
  }
  const long builds = sys.nl.builds() - b0;
  INFO("builds " << builds << ", sorts " << sorts << ", sort_every " << sys.sort_every);
  REQUIRE(builds >= 4 * sys.sort_every);  // enough builds for the check to mean something
  CHECK(worst <= sys.sort_every);
  CHECK(sorts >= builds / (sys.sort_every + 1));
}

TEST_CASE("Integrator::advance gives the bits of one step() call per step, for every integrator and grouping") {
  // 400 steps of a flowing channel (several list builds, in place and
  // sorted) one step() at a time, then as one group, then in groups of
  // uneven lengths, at the suite's thread count and at 2 threads.
  for (const char* integ : {"crank_nicolson_pc", "euler", "implicit_euler"}) {
    INFO(integ);
    const Scene s = parse_scene_text(std::string(R"({"seed": 8, "geometry": {"N": 400, "aspect": 3},
        "forces": {"repulsion": {}, "attraction": {"alpha": 1}, "viscous": {}, "viscous_extended": {},
                   "drive": {"F_d": 0.8}}, "neighbours": {"sort_every": 2},
        "dynamics": {"integrator": ")") + integ + R"(", "dt": 0.005}})",
                                     "advance");
    const int saved = omp_get_max_threads();
    auto hash_grouped = [&](int threads, const std::vector<long>& groups) {
      omp_set_num_threads(threads);
      Prepared pr = prepare_scene(s);
      long builds0 = pr.sys.nl.builds();
      for (long g : groups) {
        long done = -1;
        REQUIRE_FALSE(pr.integrator->advance(pr.sys, g, done).bad);
        CHECK(done == g);
      }
      omp_set_num_threads(saved);
      CHECK(pr.sys.nl.builds() - builds0 >= 3);
      return fjt::state_hash(pr.sys);
    };
    std::vector<long> ones(400, 1);
    const std::uint64_t ref = hash_grouped(saved, ones);
    CHECK(hash_grouped(saved, {400}) == ref);
    CHECK(hash_grouped(saved, {1, 2, 3, 57, 100, 237}) == ref);
    CHECK(hash_grouped(2, {133, 0, 267}) == ref);
  }
}
