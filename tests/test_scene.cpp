// Scenes: derived geometry, defaults, and malformed input checked down to
// the message (field, value, what is allowed).
#include <doctest/doctest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "foamjam/core/error.hpp"
#include "foamjam/scene/scene.hpp"
#include "foamjam/sweep/sweep.hpp"

using namespace foamjam;

namespace {
std::string error_of(const std::string& text) {
  try {
    parse_scene_text(text, "t");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
bool has(const std::string& s, const std::string& sub) { return s.find(sub) != std::string::npos; }
}  // namespace

TEST_CASE("geometry from N and phi keeps the aspect ratio (the default reading, docs/model-choices.md)") {
  Scene s = parse_scene_text(R"({"geometry": {"N": 1000, "phi": 0.95, "aspect": 3, "w": 0.75}})", "t");
  // phi = pi N <R^2> / (Lx Ly) with <R^2> = 1 + w^2/6.
  const double R2 = 1 + 0.75 * 0.75 / 6;
  CHECK(M_PI * 1000 * R2 / (s.Lx() * s.Ly()) == doctest::Approx(0.95).epsilon(1e-14).scale(0));
  CHECK(s.Lx() / s.Ly() == doctest::Approx(3.0).scale(0));
  CHECK(s.Ly() == doctest::Approx(34.72).epsilon(1e-3).scale(0));
  CHECK(s.drive.H == doctest::Approx(0.1 * s.Lx()).scale(0));  // default inlet length
  CHECK(s.prepare.minimize.value());
}

TEST_CASE("the paper's literal 150 x 50 box derives N") {
  Scene s = parse_scene_text(R"({"geometry": {"Lx": 150, "Ly": 50, "phi": 0.95}})", "t");
  CHECK(s.geometry.N == 2074);  // round(0.95 150 50 / (pi (1 + 0.75^2/6)))
}

TEST_CASE("defaults: the plain Durian model with extended viscosity and drive") {
  Scene s = parse_scene_text("{}", "t");
  CHECK(s.forces.repulsion.on);
  CHECK_FALSE(s.forces.attraction.on);
  CHECK(s.forces.viscous.on);
  CHECK(s.forces.viscous_extended.on);
  CHECK(s.drive.on);
  CHECK(s.total_steps() == 50000);
  // A forces object names exactly the terms that are on.
  Scene t = parse_scene_text(R"({"forces": {"attraction": {}}})", "t");
  CHECK(t.forces.attraction.on);
  CHECK_FALSE(t.forces.repulsion.on);
  CHECK_FALSE(t.drive.on);
  CHECK(t.forces.attraction.alpha == 1.0);
}

TEST_CASE("the resolved scene reads back as the same scene") {
  Scene s = parse_scene_text(R"({"seed": 4, "geometry": {"N": 50}, "forces": {"attraction": {"cutoff": "smooth"}}})", "t");
  const std::string j = scene_to_json(s);
  Scene t = parse_scene_text(j, "resolved");
  CHECK(scene_to_json(t) == j);
  CHECK(t.forces.attraction.smooth());
  CHECK(t.seed == 4);
}

TEST_CASE("malformed scenes: one message naming field, value and what is allowed") {
  std::string e;
  e = error_of(R"({"forces": {"attraction": {"alpah": 1}}})");
  CHECK(has(e, "forces.attraction.alpah"));
  CHECK(has(e, "unknown key"));
  CHECK(has(e, "alpha"));
  e = error_of(R"({"forces": {"attraction": {"alpha": "big"}}})");
  CHECK(has(e, "forces.attraction.alpha"));
  CHECK(has(e, "\"big\""));
  CHECK(has(e, "number"));
  e = error_of(R"({"forces": {"attraction": {"alpha": -1}}})");
  CHECK(has(e, "forces.attraction.alpha: got -1"));
  e = error_of(R"({"forces": {"attraction": {"cutoff": "soft"}}})");
  CHECK(has(e, "\"hard\", \"smooth\""));
  e = error_of(R"({"geometry": {"N": 10, "Lx": 5, "Ly": 5}})");
  CHECK(has(e, "geometry.N"));
  e = error_of(R"({"geometry": {"phi": 0}})");
  CHECK(has(e, "geometry.phi: got 0"));
  e = error_of(R"({"geometry": {"w": 1}})");
  CHECK(has(e, "geometry.w"));
  e = error_of(R"({"dynamics": {"dt": 0}})");
  CHECK(has(e, "dynamics.dt"));
  e = error_of(R"({"dynamics": {"mass": 0}})");
  CHECK(has(e, "implicit_euler"));
  e = error_of(R"({"dynamics": {"integrator": "rk4"}})");
  CHECK(has(e, "crank_nicolson_pc"));
  e = error_of(R"({"forces": {"drive": {"H": -2}}})");
  CHECK(has(e, "forces.drive.H"));
  e = error_of(R"({"output": {"observables_every": 0}})");
  CHECK(has(e, "output.observables_every"));
  e = error_of(R"({"seed": -3})");
  CHECK(has(e, "seed"));
  e = error_of(R"({"schema": 7})");
  CHECK(has(e, "schema"));
  e = error_of(R"({"geometry": 3})");
  CHECK(has(e, "expected a JSON object"));
  e = error_of(R"({"box": {"Lx": 10, "Ly": 10}, "bubbles": {"x": [1, 2], "y": [1], "radius": [1, 1]}})");
  CHECK(has(e, "bubbles.y"));
  CHECK(has(e, "as many values"));
  e = error_of(R"({"box": {"Lx": 10, "Ly": 10}, "bubbles": {"x": [1], "y": [12], "radius": [1]}})");
  CHECK(has(e, "bubbles.y[0]"));
  e = error_of(R"({"box": {"Lx": 10, "Ly": 10}, "bubbles": {"x": [1], "y": [2], "radius": [0]}})");
  CHECK(has(e, "bubbles.radius[0]"));
  e = error_of(R"({"box": {"Lx": 10, "Ly": 10}, "bubbles": {"x": [1], "y": [2], "radius": [1], "fixed": [true]}})");
  CHECK(has(e, "at least one bubble must be mobile"));
  e = error_of("{\"seed\": 1,");
  CHECK(has(e, "not valid JSON"));
  e = error_of(R"({"analysis": {"spectra": {}}})");
  CHECK(has(e, "analysis.spectra"));
  // A sweep file read as a scene names what it is.
  e = error_of(R"({"base": "paper.json", "axes": {"alpha": [0, 1]}})");
  CHECK(has(e, "this is a sweep file"));
  CHECK(has(e, "foamjam sweep"));
  // A radius distribution's parameter given with the other distribution.
  e = error_of(R"({"geometry": {"radii": "bidisperse", "w": 0.5}})");
  CHECK(has(e, "geometry.w: got 0.5"));
  CHECK(has(e, "applies only when geometry.radii is \"triangular\""));
  e = error_of(R"({"geometry": {"ratio": 1.4}})");
  CHECK(has(e, "geometry.ratio: got 1.4"));
  CHECK(has(e, "geometry.radii is \"bidisperse\""));
  e = error_of(R"({"geometry": {"small_fraction": 0.3}})");
  CHECK(has(e, "geometry.small_fraction"));
  e = error_of(R"({"analysis": {"spectrum": {"segment": 50}}})");
  CHECK(has(e, "analysis.spectrum.segment"));
  CHECK(has(e, "method is \"welch\""));
}

TEST_CASE("an unreadable scene file is an input error naming the path") {
  try {
    load_scene_file("/nonexistent/scene.json");
    FAIL("expected an error");
  } catch (const InputError& e) {
    CHECK(has(e.what(), "/nonexistent/scene.json"));
  }
}

namespace {
// {"forces": {"drive": {"F_d": V}}} for path "forces.drive", key "F_d".
std::string scene_with(const std::string& path, const std::string& key, const std::string& value) {
  std::string open, close;
  for (std::size_t pos = 0;;) {
    const std::size_t dot = path.find('.', pos);
    open += "{\"" + path.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos) + "\": ";
    close += "}";
    if (dot == std::string::npos) break;
    pos = dot + 1;
  }
  return open + "{\"" + key + "\": " + value + "}" + close;
}
}  // namespace

TEST_CASE("every registered field is parsed and range-checked under its own name") {
  const Scene d;
  int checked = 0;
  visit_sections(d, [&](const std::string& path, SectionKind, const auto& spec, const char*) {
    using T = std::decay_t<decltype(spec)>;
    using S = typename decltype([] {
      if constexpr (requires { std::declval<T>().has_value(); }) return std::type_identity<typename T::value_type>{};
      else return std::type_identity<T>{};
    }())::type;
    for (const auto& f : S::fields()) {
      if (f.applies || !f.range.bounded() || !f.choices.empty()) continue;
      const bool list = std::holds_alternative<std::vector<double> S::*>(f.member);
      const bool integer = std::holds_alternative<long S::*>(f.member);
      if (!list && !integer && !std::holds_alternative<double S::*>(f.member)) continue;
      double v = std::isfinite(f.range.lo) ? (f.range.lo_open ? f.range.lo : f.range.lo - 1)
                                           : (f.range.hi_open ? f.range.hi : f.range.hi + 1);
      const std::string text = fmt_num(v);
      const std::string e = error_of(scene_with(path, f.key, list ? "[" + text + "]" : text));
      INFO(path << "." << f.key << " = " << text << ": " << e);
      CHECK(has(e, path + "." + f.key + (list ? "[0]" : "") + ": got "));
      CHECK(has(e, "expected"));
      ++checked;
    }
  });
  CHECK(checked > 40);
  // A value inside the range is read into the member.
  CHECK(parse_scene_text(R"({"forces": {"attraction": {"eps": 0.25}}})", "t").forces.attraction.eps == 0.25);
  CHECK(parse_scene_text(R"({"analysis": {"stress": {"x_bins": 7}}})", "t").analysis.stress->x_bins == 7);
}

TEST_CASE("a scene with every section on reads back as the same scene") {
  std::string all = R"({"forces": {"repulsion": {}, "attraction": {"cutoff": "smooth"}, "viscous": {}, "viscous_extended": {}, "drive": {"mode": "plug"}},
    "dynamics": {"integrator": "implicit_euler", "cg_tolerance": 1e-8}, "walls": {"backstop": true}, "analysis": {)";
  bool first = true;
  const AnalysisSpec none;
  AnalysisSpec::visit(none, [&](const char* key, const auto&, const char*) {
    if (std::string(key) == "outflow") return;  // a hopper's only: read back below
    all += std::string(first ? "" : ", ") + "\"" + key + "\": {}";
    first = false;
  });
  all += R"(, "spectrum": {"of": "kinetic_energy"}}})";
  const Scene s = parse_scene_text(all, "t");
  CHECK(s.analysis.stress.has_value());
  CHECK(s.analysis.spectrum->of == "kinetic_energy");
  CHECK(s.dynamics.cg_tolerance == 1e-8);
  const std::string j = scene_to_json(s);
  CHECK(has(j, "\"cg_tolerance\""));
  CHECK(scene_to_json(parse_scene_text(j, "resolved")) == j);
  const std::string hopper = scene_to_json(parse_scene_text(
      R"({"domain": {"kind": "hopper"}, "forces": {"repulsion": {}, "drive": {"mode": "body"}}, "analysis": {"outflow": {"clog_time": 30}}})", "t"));
  CHECK(has(hopper, "\"clog_time\": 30"));
  CHECK(scene_to_json(parse_scene_text(hopper, "resolved")) == hopper);
}

TEST_CASE("docs/scene.md's table is the registry's") {
  std::ifstream in(std::string(FOAMJAM_TEST_DIR) + "/../docs/scene.md");
  REQUIRE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::string begin = "<!-- fields:begin -->\n", end = "<!-- fields:end -->";
  const std::size_t a = doc.find(begin), b = doc.find(end);
  REQUIRE(a != std::string::npos);
  REQUIRE(b != std::string::npos);
  const std::string table = doc.substr(a + begin.size(), b - a - begin.size());
  INFO("regenerate with: foamjam fields (and paste between the markers)");
  CHECK(table == scene_fields_markdown());
}

TEST_CASE("a scene stored by an earlier foamjam (walls.speed, top-level obstacle) reads as the domain kind it was") {
  // Resolved scenes in output files written before the domain was one
  // section carry walls.speed (0 for fixed walls) and a top-level obstacle
  // or constriction; `analyze` and `export` read them as their kind, while
  // a scene given now with those spellings is refused.
  const std::string fixed = R"({"walls": {"speed": 0, "radius": 1.0}, "geometry": {"N": 100, "aspect": 2}})";
  CHECK(parse_stored_scene_text(fixed, "old").domain.is<ChannelDomain>());
  CHECK_THROWS_AS(parse_scene_text(fixed, "new"), InputError);
  const Scene c = parse_stored_scene_text(R"({"walls": {"speed": 0.2}, "geometry": {"N": 100, "aspect": 2}})", "old");
  REQUIRE(c.domain.is<CouetteDomain>());
  CHECK(c.domain.as<CouetteDomain>()->speed == 0.2);
  const Scene o = parse_stored_scene_text(R"({"obstacle": {"x": 0.5, "y": 0.5, "radius": 3}, "geometry": {"N": 300, "aspect": 3}})", "old");
  REQUIRE(o.domain.is<ObstacleDomain>());
  CHECK(o.domain.as<ObstacleDomain>()->radius == 3);
  const Scene k = parse_stored_scene_text(R"({"constriction": {"width_ratio": 0.6}, "geometry": {"N": 400, "aspect": 3}})", "old");
  REQUIRE(k.domain.is<ConstrictionDomain>());
  CHECK(k.domain.as<ConstrictionDomain>()->width_ratio == 0.6);
}
