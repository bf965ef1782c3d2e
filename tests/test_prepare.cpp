// The initial velocities a prepared packing can be given
// (prepare.velocities): zero total momentum and the stated kinetic energy
// for gaussian, the affine profile, listed velocities kept or zeroed.
#include <cmath>
#include <string>

#include "foamjam/sim/run.hpp"
#include "helpers.hpp"

using namespace foamjam;

namespace {
System prepared(const std::string& velocities, std::uint64_t seed = 4) {
  Scene s = parse_scene_text(R"({"seed": )" + std::to_string(seed) + R"(, "domain": {"kind": "periodic_box"},
    "geometry": {"N": 200, "phi": 0.9, "aspect": 1}, "forces": {"repulsion": {}, "viscous": {}},
    "prepare": {"velocities": )" + velocities + "}}", "test");
  return prepare_scene(s).sys;
}
}  // namespace

TEST_CASE("prepare.velocities gaussian: zero total momentum, the stated kinetic energy, the seed's bits") {
  // Zero momentum and the energy are exact up to rounding: the mean is
  // removed, then the velocities are scaled.
  const System a = prepared(R"("gaussian", "kinetic_energy": 0.02)");
  double px = 0, py = 0, ke = 0, vmax = 0;
  for (std::size_t i = 0; i < a.p.n_mobile; ++i) {
    px += a.mass * a.p.vx[i];
    py += a.mass * a.p.vy[i];
    ke += 0.5 * a.mass * (a.p.vx[i] * a.p.vx[i] + a.p.vy[i] * a.p.vy[i]);
    vmax = std::max(vmax, std::abs(a.p.vx[i]));
  }
  CHECK(std::abs(px) < 1e-13);
  CHECK(std::abs(py) < 1e-13);
  CHECK(ke == doctest::Approx(200 * 0.02).epsilon(1e-12));
  CHECK(a.kinetic_energy() == doctest::Approx(ke).epsilon(1e-12));
  // Normal components: the largest of 200 within a few sd (sd = sqrt(2 E / m) per component).
  CHECK(vmax < 5 * std::sqrt(2 * 0.02 / a.mass));
  const System b = prepared(R"("gaussian", "kinetic_energy": 0.02)"), c = prepared(R"("gaussian", "kinetic_energy": 0.02)", 5);
  CHECK(a.p.vx == b.p.vx);
  CHECK(a.p.vx != c.p.vx);
  // The positions are the seed's packing whatever the velocities.
  CHECK(a.p.x == prepared(R"("zero")").p.x);
}

TEST_CASE("prepare.velocities affine_shear and zero: the stated profile") {
  const System a = prepared(R"("affine_shear", "shear_rate": 0.05)");
  for (std::size_t i = 0; i < a.p.n_mobile; ++i) {
    CHECK(a.p.vx[i] == 0.05 * (a.domain.wrap_y(a.p.y[i]) - 0.5 * a.domain.Ly));
    CHECK(a.p.vy[i] == 0);
  }
  // An explicit packing's listed velocities are kept (as_prepared) or zeroed.
  auto listed = [](const std::string& v) {
    return prepare_scene(parse_scene_text(R"({"box": {"Lx": 20, "Ly": 20}, "domain": {"kind": "periodic_box"},
      "bubbles": {"x": [5, 15], "y": [5, 15], "radius": [1, 1], "vx": [0.1, -0.2], "vy": [0.3, 0]},
      "forces": {"repulsion": {}, "viscous": {}}, "prepare": {"velocities": )" + v + "}}", "test")).sys;
  };
  const System kept = listed(R"("as_prepared")"), zeroed = listed(R"("zero")");
  double k = 0;
  for (std::size_t i = 0; i < 2; ++i) k += std::abs(kept.p.vx[i]) + std::abs(kept.p.vy[i]);
  CHECK(k == doctest::Approx(0.6));
  for (std::size_t i = 0; i < 2; ++i) CHECK((zeroed.p.vx[i] == 0 && zeroed.p.vy[i] == 0));
  // A field of another choice is refused, naming the condition.
  try {
    parse_scene_text(R"({"prepare": {"velocities": "zero", "kinetic_energy": 1}})", "t");
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("prepare.kinetic_energy") != std::string::npos);
    CHECK(std::string(e.what()).find("prepare.velocities is \"gaussian\"") != std::string::npos);
  }
}
