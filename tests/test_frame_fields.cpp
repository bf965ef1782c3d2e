// The frames' per-bubble fields (output.frame_contacts, frame_stress):
// contact numbers and virial stresses by hand on a lattice, their sums
// against an independent O(N^2) reference, and what a run writes.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <unistd.h>

#include "foamjam/analysis/frame_fields.hpp"
#include "foamjam/io/export.hpp"
#include "foamjam/io/h5_read.hpp"
#include "helpers.hpp"

using namespace foamjam;

TEST_CASE("frame fields: a triangular lattice by hand") {
  // Discs of radius 1 at spacing a = 1.8 on a periodic triangular lattice:
  // six contacts each, overlap 0.2, pair force k_r delta = 0.5 * 0.2 = 0.1
  // along r. sigma_i = (1/pi) sum_6 (1/2) f a r^ r^ and sum_6 r^ r^ = 3 I,
  // so sigma_xx = sigma_yy = (1/pi) 0.5 * 0.1 * 1.8 * 3 = 0.27/pi, xy = 0,
  // pressure 0.27/pi.
  const fjt::Lattice lat = fjt::triangular_lattice(8, 6, 1.8);
  System sys = build_system(lat.s);
  const FrameFields f = frame_fields(sys, true, true);
  REQUIRE(f.contacts.size() == lat.n);
  const double want = 0.27 / M_PI;
  for (std::size_t i = 0; i < lat.n; ++i) {
    CAPTURE(i);
    CHECK(f.contacts[i] == 6);
    CHECK(f.stress[3 * i] == doctest::Approx(want).epsilon(1e-12));
    CHECK(std::abs(f.stress[3 * i + 1]) < 1e-14);
    CHECK(f.stress[3 * i + 2] == doctest::Approx(want).epsilon(1e-12));
    CHECK(f.pressure[i] == doctest::Approx(want).epsilon(1e-12));
  }
  // Only what is asked: no stress without frame_stress, no contacts without frame_contacts.
  const FrameFields c = frame_fields(sys, true, false), t = frame_fields(sys, false, true);
  CHECK(c.stress.empty());
  CHECK(c.pressure.empty());
  CHECK(t.contacts.empty());
}

TEST_CASE("frame fields: the bubbles' stresses sum to the box's virial (independent O(N^2) reference)") {
  // A periodic packing with every pair term and random velocities (the
  // viscous forces are not central): sum_i pi R_i^2 sigma_i must be the sum
  // over pairs of f (x) r, symmetrised, that the reference computes from
  // docs/model.md's laws over every pair; the contact numbers must sum to
  // twice the overlapping pairs.
  Scene s = parse_scene_text(
      R"({"seed": 5, "geometry": {"N": 200, "phi": 0.93, "aspect": 1}, "domain": {"kind": "periodic_box"},
          "forces": {"repulsion": {}, "attraction": {"alpha": 1.0}, "viscous": {}, "viscous_extended": {}},
          "prepare": {"tolerance": 1e-6}})",
      "frame fields");
  System sys = build_system(s);
  minimize_fire(sys, 1e-6, 100000);
  Rng rng(3);
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
    sys.p.vx[i] = rng.uniform() - 0.5;
    sys.p.vy[i] = rng.uniform() - 0.5;
  }
  sys.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now);
  const FrameFields f = frame_fields(sys, true, true);
  double sum[3] = {0, 0, 0};
  long zsum = 0;
  for (std::size_t i = 0; i < sys.p.size(); ++i) {
    const double A = M_PI * sys.p.radius[i] * sys.p.radius[i];
    for (int c = 0; c < 3; ++c) sum[c] += A * f.stress[3 * i + c];
    zsum += f.contacts[i];
  }
  double ref[3] = {0, 0, 0}, scale = 0;
  long overlaps = 0;
  fjt::Ref e;
  fjt::reference_pairs(s, sys, e, [&](std::size_t i, std::size_t j, double dx, double dy, double fx, double fy) {
    // each ordered pair once: half of the pair's f (x) r
    ref[0] += 0.5 * fx * dx;
    ref[1] += 0.5 * 0.5 * (fx * dy + fy * dx);
    ref[2] += 0.5 * fy * dy;
    scale += std::abs(fx * dx) + std::abs(fy * dy);
    const double Rs = sys.p.radius[i] + sys.p.radius[j];
    if (i < j && Rs - std::hypot(dx, dy) > kContactOverlap * Rs) ++overlaps;
  });
  REQUIRE(scale > 0);
  for (int c = 0; c < 3; ++c) {
    CAPTURE(c);
    CHECK(std::abs(sum[c] - ref[c]) <= 1e-12 * scale);
  }
  CHECK(overlaps > 100);
  CHECK(zsum == 2 * overlaps);
}

TEST_CASE("frame fields: a run writes them only when asked, and export makes them columns") {
  const std::string base = R"({"seed": 2, "geometry": {"N": 60, "phi": 0.95, "aspect": 2},
      "forces": {"repulsion": {}, "attraction": {"alpha": 0.5}, "viscous": {}, "drive": {"F_d": 0.2, "mode": "body"}},
      "run": {"transient": 0, "measure": 1}, "output": {"frames_every": 50)";
  const std::string dir = "/tmp/foamjam_frame_fields_" + std::to_string(getpid());
  const std::string plain = dir + "_plain.h5", asked = dir + "_asked.h5";
  RunOptions o;
  o.overwrite = true;
  o.output = plain;
  run_scene(parse_scene_text(base + "}}", "plain"), o);
  o.output = asked;
  run_scene(parse_scene_text(base + R"(, "frame_contacts": true, "frame_stress": true}})", "asked"), o);
  CHECK_FALSE(h5_exists(plain, "/particles/bubbles/contacts"));
  CHECK_FALSE(h5_exists(plain, "/particles/bubbles/stress"));
  const auto frames = h5_read_doubles(asked, "/particles/bubbles/position/step");
  const auto radius = h5_read_doubles(asked, "/particles/bubbles/radius");
  const auto Z = h5_read_doubles(asked, "/particles/bubbles/contacts/value");
  const auto sg = h5_read_doubles(asked, "/particles/bubbles/stress/value");
  const auto pr = h5_read_doubles(asked, "/particles/bubbles/pressure/value");
  REQUIRE(frames.size() >= 2);
  CHECK(h5_read_doubles(asked, "/particles/bubbles/stress/step") == frames);
  CHECK(Z.size() == frames.size() * radius.size());
  CHECK(sg.size() == 3 * Z.size());
  REQUIRE(pr.size() == Z.size());
  for (std::size_t k = 0; k < pr.size(); ++k) CHECK(pr[k] == doctest::Approx(0.5 * (sg[3 * k] + sg[3 * k + 2])).epsilon(1e-15));
  // The positions do not depend on asking for the fields.
  CHECK(h5_read_doubles(asked, "/particles/bubbles/position/value") == h5_read_doubles(plain, "/particles/bubbles/position/value"));
  const std::string xyz = dir + ".xyz";
  export_run(asked, "extxyz", xyz);
  std::FILE* in = std::fopen(xyz.c_str(), "r");
  REQUIRE(in);
  char line[4096];
  REQUIRE(std::fgets(line, sizeof line, in));
  REQUIRE(std::fgets(line, sizeof line, in));
  CHECK(std::string(line).find(":contacts:I:1:stress:R:3:pressure:R:1 ") != std::string::npos);
  REQUIRE(std::fgets(line, sizeof line, in));
  int words = 0;
  for (char* t = std::strtok(line, " \n"); t; t = std::strtok(nullptr, " \n")) ++words;
  CHECK(words == 14 + 1 + 3 + 1);  // species, pos 3, radius, velo 3, masses, momenta 3, fixed, id (14); the fields
  std::fclose(in);
  for (const std::string& p : {plain, asked, xyz}) std::remove(p.c_str());
}
