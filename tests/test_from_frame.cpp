// Starting a run from another run's frame (foamjam run --from FILE[:FRAME],
// output.frames_exact): the continuation has the uninterrupted run's bits;
// what --from cannot take is refused.
#include <doctest/doctest.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "foamjam/core/error.hpp"
#include "foamjam/io/h5_read.hpp"
#include "foamjam/scene/scene.hpp"
#include "foamjam/sim/run.hpp"

using namespace foamjam;

namespace {

std::string tmp(const std::string& tag) {
  return (std::filesystem::temp_directory_path() / ("foamjam_from_" + tag + "_" + std::to_string(::getpid()) + ".h5")).string();
}

// The last frame's positions and velocities of a run file.
struct Last { std::vector<double> x, v; };
Last last_frame(const std::string& path) {
  const auto pos = h5_read_doubles(path, "/particles/bubbles/position/value");
  const auto vel = h5_read_doubles(path, "/particles/bubbles/velocity/value");
  const std::size_t n2 = 2 * h5_read_doubles(path, "/particles/bubbles/radius").size();
  return {std::vector<double>(pos.end() - long(n2), pos.end()), std::vector<double>(vel.end() - long(n2), vel.end())};
}

// Runs `text` for 600 steps (frames every 200, exact) into A, then from A's
// frame 1 (step 200) for 400 steps into B: B's last frame must be A's, bit
// for bit (positions and velocities of every bubble).
// B's scene is A's unless given (a scene whose prepare.velocities is not
// "as_prepared" replaces the frame's velocities: B's must keep them).
long continuation_differs(const std::string& tag, const std::string& text, const std::string& text_b);
void check_continuation(const std::string& tag, const std::string& text, const std::string& text_b = "") {
  CHECK(continuation_differs(tag, text, text_b) == 0);
}

// The positions and velocities of B's last frame that differ from A's.
long continuation_differs(const std::string& tag, const std::string& text, const std::string& text_b) {
  CAPTURE(tag);
  const Scene s = parse_scene_text(text, tag);
  const Scene sb = text_b.empty() ? s : parse_scene_text(text_b, tag + " (B)");
  const std::string a = tmp(tag + "_a"), b = tmp(tag + "_b");
  RunOptions oa;
  oa.output = a;
  oa.overwrite = true;
  oa.steps = 600;
  run_scene(s, oa);
  RunOptions ob = oa;
  ob.output = b;
  ob.steps = 400;
  ob.from = a;
  ob.from_frame = 1;
  run_scene(sb, ob);
  const Last la = last_frame(a), lb = last_frame(b);
  REQUIRE(la.x.size() == lb.x.size());
  long differ = 0;
  for (std::size_t k = 0; k < la.x.size(); ++k) differ += (la.x[k] != lb.x[k]) + (la.v[k] != lb.v[k]);
  // The frame B started from moved on: the check compares evolved states.
  const auto pos = h5_read_doubles(a, "/particles/bubbles/position/value");
  CHECK(pos[la.x.size() + 3] != la.x[3]);
  std::filesystem::remove(a);
  std::filesystem::remove(b);
  return differ;
}

const char* kTerms = R"("forces": {"repulsion": {}, "attraction": {"alpha": 0.5}, "viscous": {}, "viscous_extended": {})";
const char* kOut = R"("dynamics": {"dt": 0.01, "mass": 0.1}, "output": {"frames_every": 200, "observables_every": 10, "frames_exact": true})";

}  // namespace

TEST_CASE("--from: a channel with the paper's inlet drive continues from a frame with the uninterrupted run's bits") {
  const std::string text = std::string(R"({"seed": 3, "geometry": {"N": 400, "aspect": 3}, )") + kTerms +
                           R"(, "drive": {"F_d": 0.3}}, )" + kOut + "}";
  check_continuation("channel", text);
  // Without frames_exact the frame does not fix the summation order the
  // run had (its memory order comes from its history): the continuation
  // drifts from it by round-off, so the check above can fail.
  std::string loose = text;
  loose.replace(loose.find("\"frames_exact\": true"), 20, "\"frames_exact\": false");
  CHECK(continuation_differs("channel, not exact", loose, "") > 0);
}

TEST_CASE("--from: sheared walls and Lees-Edwards images continue from a frame with the same bits") {
  check_continuation("couette", std::string(R"({"seed": 4, "geometry": {"N": 300, "aspect": 2}, "domain": {"kind": "couette", "speed": 0.5}, )") +
                                    kTerms + "}, " + kOut + "}");
  const std::string le = R"({"seed": 5, "geometry": {"N": 300, "aspect": 1.5}, "domain": {"kind": "lees_edwards", "shear_rate": 0.02}, )";
  check_continuation("lees_edwards", le + R"("prepare": {"velocities": "affine_shear", "shear_rate": 0.02}, )" + kTerms + "}, " + kOut + "}",
                     le + kTerms + "}, " + kOut + "}");
}

TEST_CASE("--from: the frame's bubbles, box and offset replace the scene's packing; bad sources are refused") {
  const std::string a = tmp("src");
  const Scene box = parse_scene_text(std::string(R"({"seed": 6, "geometry": {"N": 200, "phi": 0.9, "aspect": 1}, "domain": {"kind": "lees_edwards", "shear_rate": 0.05}, )") +
                                         kTerms + "}, " + kOut + "}", "src");
  RunOptions o;
  o.output = a;
  o.overwrite = true;
  o.steps = 400;
  run_scene(box, o);
  // Another scene (a different N and phi) takes the frame's 200 bubbles and box.
  const Scene other = parse_scene_text(std::string(R"({"seed": 6, "geometry": {"N": 500, "phi": 0.8, "aspect": 1}, "domain": {"kind": "lees_edwards", "shear_rate": 0.05}, )") +
                                           kTerms + "}, " + kOut + "}", "other");
  Prepared pr = prepare_from_frame(other, a, -1);
  CHECK(pr.sys.p.size() == 200);
  const auto edges = h5_read_doubles(a, "/particles/bubbles/box/edges");
  CHECK(pr.sys.domain.Lx == edges[0]);
  CHECK(pr.sys.domain.Ly == edges[1]);
  const auto off = h5_read_doubles(a, "/particles/bubbles/lees_edwards_offset/value");
  CHECK(off.back() > 0);
  CHECK(pr.sys.domain.le_offset == off.back());
  auto refused = [&](const std::string& path, long frame, const std::string& what) {
    try {
      prepare_from_frame(box, path, frame);
      FAIL("accepted " << path << ":" << frame);
    } catch (const InputError& e) {
      CHECK(std::string(e.what()).rfind("--from: got ", 0) == 0);
      CHECK(std::string(e.what()).find(what) != std::string::npos);
    }
  };
  refused(a + ".missing", -1, "does not exist");
  refused(a, 99, "the file has frames 0 .. 2");
  refused(a, -4, "the file has frames 0 .. 2");
  // An obstacle's shape is laid out in the scene's box: a frame of another box is refused.
  const Scene obst = parse_scene_text(std::string(R"({"geometry": {"N": 300, "aspect": 3}, "domain": {"kind": "obstacle", "radius": 3}, )") + kTerms + "}}", "obstacle");
  try {
    prepare_from_frame(obst, a, -1);
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("lays its shape out in the scene's box") != std::string::npos);
  }
  std::filesystem::remove(a);
}
