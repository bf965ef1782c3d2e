// Lees-Edwards boundaries (domain.kind "lees_edwards", docs/geometries.md):
// a pair across the sheared boundary by hand, the Newtonian limit of an
// affinely sheared lattice, the list against the O(N^2) reference while
// the images slide, momentum, thread identity, what is refused.
#include <doctest/doctest.h>

#include <omp.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "foamjam/core/error.hpp"
#include "foamjam/core/rng.hpp"
#include "foamjam/io/h5_read.hpp"
#include "foamjam/model/prepare.hpp"
#include "foamjam/scene/scene.hpp"
#include "foamjam/sim/run.hpp"
#include "helpers.hpp"

using namespace foamjam;

namespace {

constexpr auto err = fjt::input_error_of;

std::string le_text(long N, double phi, double rate, const std::string& forces, const std::string& extra = "") {
  return R"({"seed": 5, "domain": {"kind": "lees_edwards", "shear_rate": )" + std::to_string(rate) +
         R"(}, "geometry": {"N": )" + std::to_string(N) + R"(, "phi": )" + std::to_string(phi) +
         R"(, "aspect": 1.5, "w": 0.75}, "forces": )" + forces +
         R"(, "prepare": {"velocities": "affine_shear", "shear_rate": )" + std::to_string(rate) +
         R"(}, "dynamics": {"dt": 0.01, "mass": 0.1}, "run": {"transient": 0, "measure": 10})" + extra + "}";
}
const char* kAllTerms = R"({"repulsion": {}, "attraction": {"alpha": 1.0}, "viscous": {}, "viscous_extended": {}})";

std::string tmp_h5(const std::string& tag) {
  return (std::filesystem::temp_directory_path() / ("foamjam_le_" + tag + "_" + std::to_string(::getpid()) + ".h5")).string();
}

}  // namespace

TEST_CASE("Lees-Edwards: a lone pair across the sheared boundary feels its shifted, moving image, by hand") {
  // Box 20 x 20, shear rate 0.01: U = 0.2. A at (5, 19.5) at rest, B at
  // (18.35, 0.3) at rest, offset 7.25: B's copy above the box sits at
  // (18.35 + 7.25 - 20, 20.3) = (5.6, 20.3) and moves at +U. r_A - r_B' =
  // (-0.6, -0.8), d = 1, overlap 1, k_r = F0/2: repulsion 0.5 along
  // (-0.6, -0.8) = (-0.3, -0.4) on A; contact viscosity -b (v_A - v_B') =
  // -(0 - 0.2) = +0.2 along x. A: (-0.1, -0.4); B the opposite.
  const double L = 20;
  Scene s = fjt::scene_of(L, L, {{5, 19.5, 1.0}, {18.35, 0.3, 1.0}}, R"({"repulsion": {}, "viscous": {}})",
                          R"("domain": {"kind": "lees_edwards", "shear_rate": 0.01})");
  System sys = build_system(s);
  REQUIRE(sys.domain.lees_edwards);
  CHECK(sys.domain.le_U == doctest::Approx(0.2).epsilon(1e-15));
  sys.domain.le_offset = 7.25;
  sys.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now);
  sys.compute_forces(false);
  auto f = fjt::forces_by_id(sys);
  CHECK(f[0][0] == doctest::Approx(-0.1).epsilon(1e-12));
  CHECK(f[0][1] == doctest::Approx(-0.4).epsilon(1e-12));
  CHECK(f[1][0] == doctest::Approx(0.1).epsilon(1e-12));
  CHECK(f[1][1] == doctest::Approx(0.4).epsilon(1e-12));
  CHECK(sys.nl.boundary_pairs() == 1);
  // The same state with B held as its copy above the box, (5.6, 20.3) at
  // v_x = U, through an unsorted build (which wraps no y): the same forces.
  for (std::size_t k = 0; k < sys.p.size(); ++k)
    if (sys.p.id[k] == 1) { sys.p.x[k] = 5.6; sys.p.y[k] = 20.3; sys.p.vx[k] = 0.2; }
  sys.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now);
  sys.compute_forces(false);
  f = fjt::forces_by_id(sys);
  CHECK(f[0][0] == doctest::Approx(-0.1).epsilon(1e-12));
  CHECK(f[0][1] == doctest::Approx(-0.4).epsilon(1e-12));
  // Without the offset the two do not touch (B' at (18.35, 20.3)).
  sys.domain.le_offset = 0;
  for (std::size_t k = 0; k < sys.p.size(); ++k)
    if (sys.p.id[k] == 1) { sys.p.x[k] = 18.35; sys.p.y[k] = 0.3; sys.p.vx[k] = 0; }
  sys.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now);
  sys.compute_forces(false);
  CHECK(fjt::forces_by_id(sys)[0][1] == 0.0);
}

TEST_CASE("Lees-Edwards, Newtonian limit: an affinely sheared lattice stays affine; stress = sqrt(3) b gamma_dot") {
  // Contact viscosity only (no repulsion), a triangular lattice of unit
  // discs at spacing a = 1.8 (nearest neighbours overlap by 0.2, the next
  // at sqrt(3) a do not touch), moving with the affine profile v_x =
  // gamma_dot (y - Ly/2). Each bubble's viscous force -b sum_j (v_i - v_j')
  // = -b gamma_dot sum_j dy_ij vanishes by the lattice's inversion
  // symmetry, images included, so the profile is steady. The shear stress
  // -sigma_xy = (1/A) sum_pairs b gamma_dot dy^2: per bubble three pairs
  // with dy^2 = 0, 3a^2/4, 3a^2/4 over an area sqrt(3) a^2 / 2, so
  // tau = sqrt(3) b gamma_dot for any a (a shear in x leaves every dy and,
  // up to a strain of 0.1 here, every contact as it was). The power the
  // boundaries put in, tau gamma_dot A, is the pair dissipation.
  const int nx = 12, ny = 12;
  const double a = 1.8, rate = 0.01, b = 1.0;
  const double Lx = nx * a, Ly = ny * a * std::sqrt(3.0) / 2;
  std::vector<fjt::B> bs;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double y = 0.2 + j * a * std::sqrt(3.0) / 2;
      bs.push_back({0.3 + a * (i + 0.5 * (j % 2)), y, 1.0, rate * (y - 0.5 * Ly), 0.0});
    }
  const std::string path = tmp_h5("newtonian");
  Scene s = fjt::scene_of(Lx, Ly, bs, R"({"viscous": {"b": 1.0}})",
                          R"("domain": {"kind": "lees_edwards", "shear_rate": 0.01}, "dynamics": {"dt": 0.01, "mass": 1},
                             "run": {"transient": 0, "measure": 5}, "output": {"observables_every": 10, "frames_every": 100000})");
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  for (long k = 0; k < 500; ++k) REQUIRE_FALSE(pr.integrator->step(sys, false).bad);
  double worst = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
    worst = std::max(worst, std::abs(sys.p.vx[i] + rate * Ly * sys.p.image_y[i] - rate * (sys.p.y[i] + Ly * sys.p.image_y[i] - 0.5 * Ly)));
    worst = std::max(worst, std::abs(sys.p.vy[i]));
  }
  CHECK(worst < 1e-13);
  CHECK(sys.domain.le_offset == doctest::Approx(rate * Ly * 5.0).epsilon(1e-9));
  RunOptions o;
  o.output = path;
  o.overwrite = true;
  run_scene(s, o);
  const double tau = std::stod(h5_read_attr(path, "/analysis/bulk_shear", "shear_stress"));
  CHECK(tau == doctest::Approx(std::sqrt(3.0) * b * rate).epsilon(1e-9));
  CHECK(std::stod(h5_read_attr(path, "/analysis/bulk_shear", "shear_stress_viscous")) == doctest::Approx(tau).epsilon(1e-12));
  CHECK(std::stod(h5_read_attr(path, "/analysis/bulk_shear", "shear_rate_measured")) == doctest::Approx(rate).epsilon(1e-9));
  const double pin = std::stod(h5_read_attr(path, "/analysis/bulk_shear", "power_in"));
  CHECK(std::stod(h5_read_attr(path, "/analysis/bulk_shear", "dissipation_rate")) == doctest::Approx(pin).epsilon(1e-9));
  std::filesystem::remove(path);
}

TEST_CASE("Lees-Edwards: the list stays complete while the images slide past (O(N^2) reference)") {
  // A dense sheared box at a high rate (the images move 0.1 <R> a step
  // past each other): after every 10th step the forces equal the
  // independent O(N^2) reference with the sheared images, to round-off.
  Scene s = parse_scene_text(le_text(300, 0.95, 0.5, kAllTerms), "le");
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  sys.sort_every = 4;
  const long b0 = sys.nl.builds();
  double worst = 0, scale = 0;
  long across = 0;
  for (int k = 0; k < 300; ++k) {
    REQUIRE_FALSE(pr.integrator->step(sys, false).bad);
    if (k % 10 != 9) continue;
    sys.compute_forces(false);
    across += long(sys.nl.boundary_pairs());
    const fjt::Ref r = fjt::reference_forces(s, sys);
    for (std::size_t i = 0; i < sys.p.size(); ++i) {
      worst = std::max({worst, std::abs(sys.p.fx[i] - r.fx[i]), std::abs(sys.p.fy[i] - r.fy[i])});
      scale = std::max({scale, std::abs(r.fx[i]), std::abs(r.fy[i])});
    }
  }
  CHECK(sys.nl.builds() - b0 >= 20);
  CHECK(across > 0);
  CAPTURE(scale);
  CHECK(worst < 1e-11);
}

TEST_CASE("Lees-Edwards: momentum with the images' velocity counted is conserved") {
  // Pair forces come as +f and -f, so sum m v is constant, except that a
  // bubble wrapped across y by a sorted build takes its copy's velocity
  // (v_x - k U, image_y + k): sum m (v_x + U image_y) is the conserved
  // one. Random velocities on top of the profile make bubbles cross. Over
  // 3000 steps of dt 0.01 the rounding drift is ~1e-12 (see the periodic
  // box's test); allowed: 1e-10 of sum |m v|. Bubbles must have crossed,
  // or the check would not tell the two apart (sum m v_x alone jumps by
  // m U at each crossing: checked too).
  Scene s = parse_scene_text(le_text(300, 0.95, 0.05, kAllTerms), "le");
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  const double U = sys.domain.le_U;
  Rng rng(11);
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
    sys.p.vx[i] += 0.5 * fjt::normal(rng);
    sys.p.vy[i] = 0.5 * fjt::normal(rng);
  }
  auto momentum = [&]() {
    std::array<double, 3> P{0, 0, 0};
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
      P[0] += sys.mass * (sys.p.vx[i] + U * sys.p.image_y[i]);
      P[1] += sys.mass * sys.p.vy[i];
      P[2] += sys.mass * std::hypot(sys.p.vx[i], sys.p.vy[i]);
    }
    return P;
  };
  const auto P0 = momentum();
  for (long k = 0; k < 3000; ++k) REQUIRE_FALSE(pr.integrator->step(sys, k % 10 == 0).bad);
  const auto P1 = momentum();
  long crossed = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) crossed += sys.p.image_y[i] != 0;
  CHECK(crossed > 0);
  double raw0 = 0, raw1 = 0;  // sum m v_x alone
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) raw1 += sys.mass * sys.p.vx[i];
  raw0 = P0[0];  // image_y was 0 for every bubble at the start
  CHECK(std::abs(raw1 - raw0) > 0.5 * sys.mass * U);
  CAPTURE(P1[0] - P0[0]);
  CHECK(std::abs(P1[0] - P0[0]) < 1e-10 * P0[2]);
  CHECK(std::abs(P1[1] - P0[1]) < 1e-10 * P0[2]);
}

TEST_CASE("Lees-Edwards: a steady sheared foam dissipates the boundaries' work; the profile is the imposed rate") {
  // 400 bubbles at phi 0.95 (every term, alpha 1) sheared at 0.005 for
  // 250 tau after 50: the mean power in, tau gamma_dot A, equals the pair
  // dissipation up to the change of the stored energy over the window
  // (a few % of the window's dissipated work here); the box copies' mean
  // v_x is linear in y with the imposed slope (no walls, no slip).
  const std::string path = tmp_h5("steady");
  Scene s = parse_scene_text(le_text(400, 0.95, 0.005, kAllTerms,
                                     R"(, "output": {"observables_every": 10, "frames_every": 1000000})"), "le");
  s.run.transient = 50;
  s.run.measure = 250;
  RunOptions o;
  o.output = path;
  o.overwrite = true;
  run_scene(s, o);
  const auto at = [&](const char* k) { return std::stod(h5_read_attr(path, "/analysis/bulk_shear", k)); };
  CHECK(at("shear_stress") > 0);
  CHECK(at("dissipation_rate") == doctest::Approx(at("power_in")).epsilon(0.05));
  CHECK(at("shear_rate_measured") == doctest::Approx(0.005).epsilon(0.05));
  std::filesystem::remove(path);
}

TEST_CASE("Lees-Edwards: 1 and 2 threads give the same bits") {
  const Scene s = parse_scene_text(le_text(400, 0.95, 0.05, kAllTerms), "le");
  CHECK(fjt::hash_after_steps(s, 1, 400) == fjt::hash_after_steps(s, 2, 400));
}

TEST_CASE("Lees-Edwards: what it cannot have is refused with the field named") {
  CHECK(err(le_text(300, 0.9, 0.01, kAllTerms)) == "accepted");
  CHECK(err(le_text(300, 0.9, 0.01, kAllTerms, R"(, "analysis": {"stress": {}, "contact_number": {}})")) == "accepted");
  CHECK(err(le_text(300, 0.9, 0.01, kAllTerms, R"(, "walls": {})")).find("walls: got {}") != std::string::npos);
  CHECK(err(le_text(300, 0.9, 0.01, kAllTerms, R"(, "dynamics": {"integrator": "implicit_euler", "dt": 0.01, "mass": 0.1})"))
            .find("domain.kind: got \"lees_edwards\"; Lees-Edwards boundaries need an explicit integrator") != std::string::npos);
  for (const char* a : {"msd", "neighbour_changes", "flux", "jam", "autocorrelation", "field", "centreline"})
    CHECK(err(le_text(300, 0.9, 0.01, kAllTerms, std::string(R"(, "analysis": {")") + a + R"(": {}})"))
              .find(std::string("analysis.") + a) != std::string::npos);
  CHECK(err(le_text(300, 0.9, 2e3, kAllTerms)).find("domain.shear_rate") != std::string::npos);
}
