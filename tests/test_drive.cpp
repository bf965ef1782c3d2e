// The drive modes (inlet, inlet_instantaneous, body, plug), the realised
// drive recorded by every run, and the force balance: in a steady state the
// fixed (wall) bubbles take the force the drive actually applies.
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <string>

#include <unistd.h>

#include "foamjam/core/error.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/sim/run.hpp"
#include "helpers.hpp"

using namespace foamjam;
using fjt::B;

namespace {

// tests/scenes/small.json (300 bubbles, walls, every paper term, alpha = 1)
// with the drive and run length replaced.
Scene small_channel(double F_d, const std::string& mode, double transient, double measure) {
  std::ifstream in(std::string(FOAMJAM_TEST_DIR) + "/scenes/small.json");
  std::string t((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto put = [&](const std::string& from, const std::string& to) {
    const auto k = t.find(from);
    REQUIRE(k != std::string::npos);
    t.replace(k, from.size(), to);
  };
  put(R"("drive": {"F_d": 0.8})", R"("drive": {"F_d": )" + std::to_string(F_d) + R"(, "mode": ")" + mode + R"("})");
  put(R"("run": {"transient": 0, "measure": 20})",
      R"("run": {"transient": )" + std::to_string(transient) + R"(, "measure": )" + std::to_string(measure) + "}");
  return parse_scene_text(t, "small channel");
}

// Per process (the pid), so two test runs at once never share a file.
std::string tmp_file(const std::string& name) {
  return "/tmp/foamjam_test_drive_" + std::to_string(getpid()) + "_" + name + ".h5";
}

RunSummary run_to(const Scene& s, const std::string& name) {
  RunOptions o;
  o.output = tmp_file(name);
  o.overwrite = true;
  return run_scene(s, o);
}

// Sum of the x-forces that start the evaluation (no pair term: mask 0).
double start_total(System& sys) {
  sys.compute_forces_masked(0u, true, false);
  double t = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) t += sys.p.fx[i];
  return t;
}

}  // namespace

TEST_CASE("body drive: every mobile bubble, total F_d F0 Ly at every evaluation") {
  Scene s = small_channel(0.4, "body", 0, 2);
  s.forces.repulsion.F0 = 2.0;  // the unit is F0 Ly: F0 enters the total
  s.forces.viscous.b = 2.0;     // keep the scene's rates as with F0 = 1
  s.forces.viscous_extended.b = 2.0;
  s.dynamics.mass = 0.2;
  Prepared pr = prepare_scene(s);
  const double total = 0.4 * 2.0 * s.Ly();
  for (int k = 0; k < 50; ++k) {
    REQUIRE_FALSE(pr.integrator->step(pr.sys, false).bad);
    const DriveSample d = pr.sys.drive_sample();
    CHECK(d.driven == long(pr.sys.p.n_mobile));
    CHECK(std::abs(d.force - total) <= 1e-12 * total);
  }
  // Independently of the bookkeeping: the force field's start values.
  CHECK(std::abs(start_total(pr.sys) - total) <= 1e-12 * total);
}

TEST_CASE("plug drive: the N_d bubbles with the smallest x mod Lx, whatever the inlet holds") {
  // Six free bubbles in a row, H = 5: N_d = 2 (x = 1 and 3).
  const double Lx = 36, Ly = 20;
  std::vector<B> bs = {{1, 10, 1}, {3, 4, 1}, {9, 10, 1}, {15, 10, 1}, {21, 10, 1}, {27, 10, 1}};
  Scene s = fjt::scene_of(Lx, Ly, bs, R"({"drive": {"F_d": 0.1, "H": 5, "mode": "plug"}})", R"("walls": false)");
  System sys = build_system(s);
  set_drive_from_count(sys, s);
  REQUIRE(sys.driven_initial == 2);
  const double Fp = 0.1 * Ly / 2;
  auto fx_of = [&](std::uint32_t id) {
    for (std::size_t i = 0; i < sys.p.size(); ++i)
      if (sys.p.id[i] == id) return sys.p.fx[i];
    return -1.0;
  };
  sys.compute_forces(false);
  CHECK(fx_of(0) == doctest::Approx(Fp).epsilon(1e-14).scale(0));
  CHECK(fx_of(1) == doctest::Approx(Fp).epsilon(1e-14).scale(0));
  CHECK(fx_of(2) == 0.0);
  // Bubble 0 leaves the inlet for x = 12; the inlet holds one bubble, the
  // plug still two: bubbles 1 and 2 (x = 3, 9). Bubble 5 moves across the
  // periodic end to x = Lx + 0.5, i.e. 0.5: now the most upstream.
  for (std::size_t i = 0; i < sys.p.size(); ++i) {
    if (sys.p.id[i] == 0) sys.p.x[i] = 12;
    if (sys.p.id[i] == 5) sys.p.x[i] = Lx + 0.5;
  }
  sys.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now);
  sys.compute_forces(false);
  CHECK(fx_of(5) == doctest::Approx(Fp).epsilon(1e-14).scale(0));
  CHECK(fx_of(1) == doctest::Approx(Fp).epsilon(1e-14).scale(0));
  CHECK(fx_of(2) == 0.0);
  CHECK(fx_of(0) == 0.0);
  const DriveSample d = sys.drive_sample();
  CHECK(d.driven == 2);
  CHECK(d.force == doctest::Approx(0.1 * Ly).epsilon(1e-14).scale(0));
  // The paper's inlet mode with bubble 0 moved out: the inlet holds
  // bubble 1 alone, and the applied total halves.
  Scene si = fjt::scene_of(Lx, Ly, bs, R"({"drive": {"F_d": 0.1, "H": 5}})", R"("walls": false)");
  System inl = build_system(si);
  set_drive_from_count(inl, si);
  for (std::size_t i = 0; i < inl.p.size(); ++i)
    if (inl.p.id[i] == 0) inl.p.x[i] = 12;
  inl.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now);
  inl.compute_forces(false);
  CHECK(inl.drive_sample().driven == 1);
  CHECK(inl.drive_sample().force == doctest::Approx(0.5 * 0.1 * Ly).epsilon(1e-14).scale(0));
}

TEST_CASE("force balance: in a steady run the walls take the drive actually applied (2 %), and so does the stress") {
  // Newton's third law through the walls: in a steady state the mobile
  // bubbles' momentum does not grow, so the time mean of the force on the
  // fixed bubbles equals the time mean of the applied drive. Checked where
  // the paper's inlet drive saturates (the applied drive is half the
  // nominal) and with the two modes that hold it.
  for (const char* mode : {"inlet", "plug", "body"}) {
    CAPTURE(mode);
    Scene s = small_channel(0.3, mode, 50, 150);
    s.analysis.stress = StressSpec{200, 20, 10};  // h = Ly/200 ~ 0.1: no mobile centre that close to a wall line
    const RunSummary r = run_to(s, mode);
    REQUIRE(r.drive.samples > 1000);
    CHECK(std::abs(r.drive.wall - r.drive.realised) < 0.02 * r.drive.realised);
    // The same balance through the stress: 2 Lx <tau_wall> (from the
    // fixed bubbles) is the drive applied; and the virial sigma_xy of the
    // outermost y-bins, whose planes only wall-mobile pairs cross, is
    // -tau at the bottom and +tau at the top (the wall's pull on the foam
    // and the foam's push on the wall), sample by sample.
    const std::string f = tmp_file(mode), g = "/analysis/stress";
    auto at = [&](const char* k) { return std::stod(h5_read_attr(f, g, k)); };
    const double unit = std::stod(h5_read_attr(f, "/drive", "unit"));
    CHECK(std::abs(at("wall_force_x") / unit - r.drive.realised) < 0.02 * r.drive.realised);
    CHECK(at("sigma_xy_bottom_bin") == doctest::Approx(-at("wall_shear_bottom")).epsilon(1e-9).scale(0));
    CHECK(at("sigma_xy_top_bin") == doctest::Approx(at("wall_shear_top")).epsilon(1e-9).scale(0));
    CHECK(at("pressure") > 0);
    CHECK(at("wall_normal_bottom") > 0);
    CHECK(at("wall_normal_top") > 0);
    CHECK(at("mu_wall") > 0);
    if (std::string(mode) == "inlet") {
      // Saturated: a second, independent reading of the same depletion.
      CHECK(r.drive.realised < 0.9 * 0.3);
      CHECK(r.drive.depleted());
      CHECK(h5_read_attr(tmp_file(mode), "/drive", "depleted") == "1");
      CHECK(r.drive.driven < 0.7 * double(r.driven_initial));
    } else {
      // The holding modes: within 1 % of the nominal total.
      CHECK(std::abs(r.drive.ratio() - 1.0) < 0.01);
      CHECK_FALSE(r.drive.depleted());
      CHECK(h5_read_attr(tmp_file(mode), "/drive", "depleted") == "0");
    }
  }
}

TEST_CASE("drive options: bad values are refused with the field named") {
  auto refuse = [](const std::string& drive, const std::string& field) {
    CAPTURE(drive);
    try {
      fjt::scene_of(36, 20, {{1, 10, 1}}, R"({"drive": )" + drive + "}", R"("walls": false)");
      FAIL("accepted");
    } catch (const InputError& e) {
      CHECK(std::string(e.what()).find(field) != std::string::npos);
    }
  };
  refuse(R"({"mode": "pressure"})", "forces.drive.mode");
  refuse(R"({"mode": "body", "N_d": "instantaneous"})", "forces.drive.N_d");
  // A mode that can put the whole total on one bubble is checked at its
  // worst case: 0.5 F0 Ly = 10 F0 on a lone inlet bubble exceeds the cage.
  Scene s = small_channel(0.5, "inlet", 0, 1);
  s.drive.N_d = "instantaneous";
  CHECK_THROWS_WITH_AS(prepare_scene(s), doctest::Contains("forces.drive (F_d, mode)"), InputError);
  s.drive.N_d = "initial";
  CHECK_NOTHROW(prepare_scene(s));
}

TEST_CASE("wall backstop: hand-computed push, zero outside the wall rows, holds a small bubble thrown at a pocket") {
  // Domain 20 x 10, wall rows of radius 1 at y = 0 and y = 10 (10 bubbles
  // each, touching: x = 1, 3, ...). kb = 10: a bubble of R = 0.5 at
  // y = 0.2 is pushed up by 10 (0.5 - 0.2)/0.5 = 6; at y = 9.8, down by 6.
  const std::string walls = R"("walls": {"radius": 1, "backstop": true}, "dynamics": {"mass": 0.2})";
  for (double y : {0.2, 9.8}) {
    Scene s = fjt::scene_of(20, 10, {{16, y, 0.5}}, R"({"drive": {"F_d": 0}})", walls);
    System sys = build_system(s);
    sys.compute_forces(false);
    CHECK(sys.p.fy[0] == doctest::Approx(y < 5 ? 6.0 : -6.0).epsilon(1e-14).scale(0));
    // The walls take the reaction: the total y-force is zero.
    CHECK(sys.boundary_sample().wall_fy == doctest::Approx(-sys.p.fy[0]).epsilon(1e-14).scale(0));
  }
  // Outside the rows' centre lines' reach (y >= R): exactly zero.
  {
    Scene s = fjt::scene_of(20, 10, {{16, 0.5, 0.5}}, R"({"drive": {"F_d": 0}})", walls);
    System sys = build_system(s);
    sys.compute_forces(false);
    CHECK(sys.p.fy[0] == 0.0);
  }
  // A bubble of R = 0.25 thrown straight down at the pocket between two
  // touching wall bubbles (x = 2) with kinetic energy 0.9 (v = 3, m = 0.2):
  // the two wall bubbles alone are a barrier of 0.05 (overlap 0.25 with
  // each at the centre line), so without the backstop it passes the row
  // and escapes; the backstop's barrier at the line is kb R / 2 = 1.25, so
  // with it the bubble turns back before the centre line. (No viscosity:
  // the energies are the whole story.)
  for (bool backstop : {false, true}) {
    CAPTURE(backstop);
    Scene s = fjt::scene_of(20, 10, {{2, 2, 0.25, 0.0, -3.0}}, R"({"repulsion": {}})",
                            R"("walls": {"radius": 1, "backstop": )" + std::string(backstop ? "true" : "false") +
                                R"(}, "dynamics": {"mass": 0.2, "dt": 0.001}, "stability": {"v_max": 1000})");
    Prepared pr = prepare_scene(s);
    double ymin = 10;
    bool escaped = false;
    for (int k = 0; k < 2000 && !escaped; ++k) {
      escaped = pr.integrator->step(pr.sys, false).bad;
      ymin = std::min(ymin, pr.sys.p.y[0]);
    }
    if (backstop) {
      CHECK_FALSE(escaped);
      CHECK(ymin > 0.0);
      CHECK(ymin < 0.25);  // it did reach the backstop
    } else {
      CHECK(escaped);
    }
  }
}

TEST_CASE("wall backstop: a run whose bubbles never reach its line has the same bits with it and without") {
  // The preparation is left out: FIRE starts from a lattice whose bubbles
  // are pushed about hard, and some cross the line there (the golden-hash
  // scene's do), so the backstop rightly changes the prepared packing. From
  // one prepared packing, the run with the backstop switched on must then
  // have the bits of the run without it as long as no disc crosses a line
  // (y < R or y > Ly - R): the push is exactly +0 there (never -0: the
  // start values are +0), checked step by step. Equal radii (w = 0) next
  // to wall bubbles of the same radius keep the discs off the lines (a
  // bubble in a pocket sits at sqrt(3) R above the row).
  std::uint64_t hash[2] = {0, 0};
  for (int on = 0; on < 2; ++on) {
    CAPTURE(on);
    Scene s = load_scene_file(FOAMJAM_TEST_DIR "/scenes/small.json", {"geometry.w=0", "forces.drive.F_d=0.3", "walls.backstop=false"},
                              std::nullopt);
    Prepared pr = prepare_scene(s);
    System& sys = pr.sys;
    if (on) sys.ff.params().boundary.walls.kb = 10.0;
    double closest = 1e300;  // least y - R or Ly - y - R over mobile bubbles and steps
    auto look = [&] {
      for (std::size_t i = 0; i < sys.p.n_mobile; ++i)
        closest = std::min({closest, sys.p.y[i] - sys.p.radius[i], sys.domain.Ly - sys.p.y[i] - sys.p.radius[i]});
    };
    look();
    for (long k = 0; k < 3000; ++k) {
      REQUIRE_FALSE(pr.integrator->step(sys, k % 10 == 0).bad);
      look();
    }
    CHECK(closest > 0);
    hash[on] = fjt::state_hash(sys);
  }
  CHECK(hash[0] == hash[1]);
}
