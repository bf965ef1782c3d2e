// Sweep files (sweep/sweep.hpp): overrides merged into a base scene, and
// the compact job list against an independent enumeration.
#include <doctest/doctest.h>

#include <string>

#include "foamjam/core/error.hpp"
#include "foamjam/scene/scene.hpp"
#include "foamjam/report/analyze.hpp"
#include "foamjam/sweep/sweep.hpp"

using namespace foamjam;

TEST_CASE("sweep override of one forces field merges into the default terms") {
  // A base without "forces" has repulsion, both viscous terms and the
  // drive; an axis over forces.attraction.alpha adds attraction to them
  // (it used to leave attraction alone: no repulsion, no dissipation).
  const Sweep sw = parse_sweep_text(
      R"({"base": {"geometry": {"N": 100, "aspect": 2}}, "axes": {"forces.attraction.alpha": [0.5]}})", "test sweep", ".");
  REQUIRE(sw.size() == 1);
  const Scene s = sw.job(0).scene;
  const Scene d;
  CHECK(s.forces.attraction.on);
  CHECK(s.forces.attraction.alpha == 0.5);
  CHECK(s.forces.repulsion.on == d.forces.repulsion.on);
  CHECK(s.forces.viscous.on == d.forces.viscous.on);
  CHECK(s.forces.viscous_extended.on == d.forces.viscous_extended.on);
  CHECK(s.drive.on == d.drive.on);
  CHECK(s.drive.F_d == d.drive.F_d);
  // A base that names its forces keeps exactly those.
  const Sweep sw2 = parse_sweep_text(
      R"({"base": {"geometry": {"N": 100, "aspect": 2}, "forces": {"repulsion": {}}}, "axes": {"forces.attraction.alpha": [0.5]}})",
      "test sweep", ".");
  CHECK(sw2.job(0).scene.forces.repulsion.on);
  CHECK_FALSE(sw2.job(0).scene.forces.viscous.on);
  CHECK_FALSE(sw2.job(0).scene.drive.on);
}

TEST_CASE("compact sweep job list: job k is the k-th of the nested product, seeds fastest") {
  // Independent enumeration: three nested loops in the order written.
  const Sweep sw = parse_sweep_text(
      R"({"base": {"geometry": {"N": 60, "aspect": 1.5}}, "axes": {"alpha": [0, 0.5, 1], "F_d": [0.1, 0.2]}, "seeds": [7, 9]})",
      "test sweep", ".");
  REQUIRE(sw.size() == 12);
  long k = 0;
  for (const char* a : {"0", "0.5", "1"})
    for (const char* f : {"0.1", "0.2"})
      for (const char* s : {"7", "9"}) {
        const Sweep::Overrides o = sw.overrides(k);
        REQUIRE(o.size() == 3);
        CHECK(o[0] == std::make_pair(std::string("alpha"), std::string(a)));
        CHECK(o[1] == std::make_pair(std::string("F_d"), std::string(f)));
        CHECK(o[2] == std::make_pair(std::string("seed"), std::string(s)));
        const SweepJob j = sw.job(k);
        CHECK(j.name == sw.name(k));
        CHECK(j.scene.forces.attraction.alpha == std::stod(a));
        CHECK(j.scene.drive.F_d == std::stod(f));
        CHECK(sw.F_d(k) == std::stod(f));
        CHECK(j.scene.seed == std::stoul(s));
        CHECK(sw.cost(k) == 60.0 * double(j.scene.total_steps()));
        ++k;
      }
  CHECK(sw.fields() == std::vector<std::string>{"alpha", "F_d", "seed"});
  // An invalid combination is reported with its job number, the lowest one.
  try {
    parse_sweep_text(R"({"base": {"geometry": {"N": 60, "aspect": 1.5}}, "axes": {"phi": [0.9, 2, 3]}, "seeds": 4})",
                     "test sweep", ".");
    FAIL("expected an error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).rfind("sweep job 4:", 0) == 0);
  }
}

TEST_CASE("summary table: numbers are never cut, columns without a value are left out") {
  // The values the 14-character cells cut (3.523228401e-13 printed as
  // 3.523228401e-1), a seed that %.6g would round, text with a comma.
  const std::string csv =
      "job,alpha,seed,status,F_d_wall,obstacle_drag,centreline_vx,error\n"
      "job_00000,0.5,12345678,complete,3.523228401e-13,,7.988685938e-05,\n"
      "job_00001,1,2,failed,-1.5e+300,,,\"it broke, badly\"\n";
  const std::string t = summary_table(csv);
  CHECK(t ==
        "  job       alpha seed     status   F_d_wall    centreline_vx\n"
        "  job_00000 0.5   12345678 complete 3.52323e-13 7.98869e-05\n"
        "  job_00001 1     2        failed   -1.5e+300   -\n");
  CHECK(table_cell("0.1234567891") == "0.123457");
  CHECK(table_cell("-17") == "-17");
  CHECK(table_cell("inf") == "inf");
  CHECK(table_cell("body") == "body");
  CHECK(table_cell("") == "-");
}

TEST_CASE("job options: one registry, so a sweep and the job itself give one range and one message") {
  // sweep.unjam / sweep.ramp are read through UnjamOptions' and
  // RampOptions' registries and the jobs check the same fields, so each
  // bound holds in both places with the same allowed text.
  auto sweep_error = [](const std::string& key, const std::string& obj) {
    try {
      parse_sweep_text(R"({"kind": ")" + key + R"(", "base": {"geometry": {"N": 100, "aspect": 2}}, ")" + key + R"(": )" + obj +
                           R"(, "axes": {"forces.drive.F_d": [0.5]}})",
                       "test sweep", ".");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string rel = allowed(UnjamOptions::fields()[0]);
  CHECK(rel == "expected 0 < rel_tol < 0.5");
  const std::string e1 = sweep_error("unjam", R"({"rel_tol": 0.6})");
  CHECK(e1.find("sweep.unjam.rel_tol") != std::string::npos);
  CHECK(e1.find(rel) != std::string::npos);
  CHECK(sweep_error("unjam", R"({"rel_tol": 0.4, "criterion": "first", "max_drive": 5})") == "accepted");
  CHECK(sweep_error("unjam", R"({"criterion": "sometimes"})").find("expected one of \"first\", \"persistent\"") != std::string::npos);
  CHECK(sweep_error("unjam", R"({"tolerance": 0.1})").find("allowed: rel_tol, criterion, max_drive") != std::string::npos);
  CHECK(sweep_error("ramp", R"({"step": 0})").find("sweep.ramp.step") != std::string::npos);
  CHECK(sweep_error("ramp", R"({"step": 0.02, "duration": 30, "max_drive": 2})") == "accepted");
  // The job's own check names the same bound.
  UnjamOptions o;
  o.rel_tol = 0.6;
  try {
    check_fields("unjam", o);
    FAIL("rel_tol 0.6 accepted");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find(rel) != std::string::npos);
  }
  const Sweep sw = parse_sweep_text(
      R"({"kind": "ramp", "base": {"geometry": {"N": 100, "aspect": 2}}, "ramp": {"step": 0.02, "max_drive": 2}, "axes": {"forces.drive.F_d": [0.5]}})",
      "test sweep", ".");
  CHECK(sw.ramp.step == 0.02);
  CHECK(sw.ramp.duration == RampOptions{}.duration);
  CHECK(sw.ramp.max_drive == 2);
}
