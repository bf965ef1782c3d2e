// The hopper (domain.kind "hopper", docs/geometries.md): its walls by
// hand, the packing over its open area, the flow through its exit with no
// bubble through a wall, thread identity, bad geometry.
#include <doctest/doctest.h>

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/fits.hpp"
#include "foamjam/core/error.hpp"
#include "foamjam/io/h5_read.hpp"
#include "foamjam/model/prepare.hpp"
#include "foamjam/scene/scene.hpp"
#include "foamjam/sim/run.hpp"
#include "helpers.hpp"

using namespace foamjam;

namespace {

constexpr auto err = fjt::input_error_of;

std::string hopper_text(long N, double F_d, const std::string& hopper = R"("x": 0.75, "exit_width": 8, "angle": 30)",
                        const std::string& extra = "", double phi = 0.9) {
  return R"({"seed": 2, "geometry": {"N": )" + std::to_string(N) + R"(, "phi": )" + std::to_string(phi) + R"(, "aspect": 3, "w": 0.75},
    "domain": {"kind": "hopper", )" + hopper + R"(},
    "forces": {"repulsion": {}, "viscous": {}, "viscous_extended": {}, "plate_drag": {"b_p": 0.1}, "drive": {"F_d": )" + std::to_string(F_d) +
         R"(, "mode": "body"}},
    "dynamics": {"dt": 0.01, "mass": 0.1}, "run": {"transient": 0, "measure": 10})" + extra + "}";
}

using fjt::wall_distance;

}  // namespace

TEST_CASE("hopper: walls at the angle to an exit of the width, rows without gaps, phi over the open area") {
  const Scene s = parse_scene_text(hopper_text(600, 0.05), "hopper");
  const System sys = build_system(s);
  const Domain& d = sys.domain;
  REQUIRE(d.has_constriction);
  const Constriction& c = d.constriction;
  // By hand: depth (Ly - w)/2, the funnel (Ly - w)/(2 tan 30) long, ending
  // exit_length = 2 before x Lx, then a sharp step back to y = 0.
  const double depth = 0.5 * (d.Ly - 8), L = depth / std::tan(M_PI / 6);
  CHECK(c.depth == doctest::Approx(depth).epsilon(1e-12));
  CHECK(c.xb == doctest::Approx(0.75 * d.Lx).epsilon(1e-12));
  CHECK(c.xa == doctest::Approx(0.75 * d.Lx - 2 - L).epsilon(1e-12));
  CHECK(d.Ly - 2 * d.wall_profile(c.xb - 1) == doctest::Approx(8).epsilon(1e-12));  // the exit's width
  CHECK(d.wall_profile(c.xb + 1e-9) == 0.0);                                        // open again past it
  CHECK(c.seg[1].ey / c.seg[1].ex == doctest::Approx(std::tan(M_PI / 6)).epsilon(1e-12));
  CHECK(c.seg[3].ex == 0.0);  // the exit's downstream wall is a vertical step
  // The box was sized (a quadratic in Ly) so that the open area, the box
  // less the funnel's triangles and the exit's rectangles, holds the
  // distribution's gas area N pi <R^2> at phi exactly; the drawn radii
  // fill it at phi within their sampling spread (3 %).
  CHECK(d.open_area() == doctest::Approx(d.Lx * d.Ly - 2 * (depth * 2 + 0.5 * depth * L)).epsilon(1e-12));
  CHECK(d.open_area() == doctest::Approx(M_PI * 600 * s.geometry.mean_R2() / 0.9).epsilon(1e-12));
  CHECK(d.Lx == doctest::Approx(3 * d.Ly).epsilon(1e-12));
  double gas = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) gas += M_PI * sys.p.radius[i] * sys.p.radius[i];
  CHECK(gas / d.open_area() == doctest::Approx(0.9).epsilon(0.03));
  // The rows follow the polylines, neighbours at most 2 r apart.
  const std::size_t nm = sys.p.n_mobile, nf = sys.p.size() - nm;
  REQUIRE(nf % 2 == 0);
  std::vector<std::array<double, 3>> lo, hi;
  for (std::size_t k = nm; k < sys.p.size(); ++k) {
    (sys.p.id[k] < nm + nf / 2 ? lo : hi).push_back({double(sys.p.id[k]), sys.p.x[k], sys.p.y[k]});
    CHECK(std::abs(wall_distance(d, sys.p.x[k], sys.p.y[k])) < 1e-9);
  }
  for (auto* row : {&lo, &hi}) {
    std::sort(row->begin(), row->end());
    for (std::size_t k = 0; k < row->size(); ++k) {
      const auto& a = (*row)[k];
      const auto& b = (*row)[(k + 1) % row->size()];
      CHECK(std::hypot(d.wrap_dx(b[1] - a[1]), b[2] - a[2]) <= 2.0 + 1e-9);
    }
  }
  for (std::size_t i = 0; i < nm; ++i) CHECK(wall_distance(d, sys.p.x[i], sys.p.y[i]) > 0);
  CHECK(d.label().walls.find("a hopper: both walls converge at 30 degrees") != std::string::npos);
}

TEST_CASE("hopper: draining under gravity, bubbles pass the exit and recycle, none crosses a wall") {
  const double F_d = 1.0;
  // 600 bubbles at phi 0.7 (below jamming: gravity packs them into the
  // funnel), the body drive at F_d = 1, an exit of 8 <R> between the
  // rows' centre lines: over 200 tau, bubbles pass the exit (their wrapped
  // x crosses x = xb forward) and, through the periodic boundary, re-enter
  // the top; every mobile centre stays on the open side of both polylines
  // throughout (the backstop: the channel's leak test on the hopper's walls).
  const Scene s = parse_scene_text(hopper_text(600, F_d, R"("x": 0.75, "exit_width": 8, "angle": 30)", "", 0.7), "hopper");
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  const double xb = sys.domain.constriction.xb;
  std::vector<double> last(sys.p.size());
  for (std::size_t i = 0; i < sys.p.size(); ++i) last[sys.p.id[i]] = sys.domain.wrap_x(sys.p.x[i]);
  double closest = 1e300;
  long through_exit = 0, recycled = 0;
  for (long k = 1; k <= 20000; ++k) {
    REQUIRE_FALSE(pr.integrator->step(sys, false).bad);
    if (k % 10) continue;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
      closest = std::min(closest, wall_distance(sys.domain, sys.p.x[i], sys.p.y[i]));
      const double x = sys.domain.wrap_x(sys.p.x[i]), x0 = last[sys.p.id[i]];
      through_exit += (x0 < xb) && (x >= xb) && (x - x0 < 0.5 * sys.domain.Lx);
      recycled += x < x0 - 0.5 * sys.domain.Lx;  // wrapped from Lx to 0
      last[sys.p.id[i]] = x;
    }
  }
  CHECK(closest > 0);
  CAPTURE(through_exit);
  CHECK(through_exit > 100);
  CHECK(recycled > 50);
}

TEST_CASE("hopper: 1 and 2 threads give the same bits") {
  const Scene s = parse_scene_text(hopper_text(600, 0.1), "hopper");
  CHECK(fjt::hash_after_steps(s, 1, 400) == fjt::hash_after_steps(s, 2, 400));
}

TEST_CASE("hopper: bad geometry is refused with the field named") {
  CHECK(err(hopper_text(600, 0.05)) == "accepted");
  CHECK(err(hopper_text(600, 0.05, R"("exit_width": 80)")).find("domain.exit_width: got 80; the exit must be narrower than the hopper") != std::string::npos);
  CHECK(err(hopper_text(600, 0.05, R"("exit_width": 3)")).find("domain.exit_width: got 3; the exit must hold the walls' rows") != std::string::npos);
  for (const char* a : {"0", "90", "95", "-10"})
    CHECK(err(hopper_text(600, 0.05, std::string(R"("angle": )") + a)).find(std::string("domain.angle: got ") + a) != std::string::npos);
  CHECK(err(hopper_text(600, 0.05, R"("x": 0.2, "angle": 10)")).find("the funnel") != std::string::npos);
  CHECK(err(hopper_text(600, 0.05, R"("x": 0.99)")).find("domain.x: got 0.99") != std::string::npos);
  CHECK(err(hopper_text(600, 0.05, R"("width_ratio": 0.5)")).find("applies only when domain.kind is \"constriction\"") != std::string::npos);
  std::string inlet = hopper_text(600, 0.05);
  inlet.replace(inlet.find("\"mode\": \"body\""), 14, "\"mode\": \"inlet\"");
  CHECK(err(inlet).find("forces.drive.mode: got \"inlet\"; a hopper drains under gravity") != std::string::npos);
  CHECK(err(hopper_text(600, 0.05, R"("x": 0.75)", R"(, "walls": false)")).find("walls: got false") != std::string::npos);
}

namespace {

// A hopper run with frames every `every` steps (the outlet's checks too):
// positions (NaN once removed), the exits, the file's fixed flags.
struct OutletRun {
  std::vector<double> pos, exit_t, exit_id, fixed, radius;
  std::size_t n = 0, frames = 0;
  double Lx = 0, dt = 0;
  RunSummary r;
  std::string attr(const std::string& path, const char* a) const { return h5_read_attr(path, "/analysis/outflow", a); }
};

OutletRun outlet_run(const std::string& path, const std::string& outlet, long N, double measure, int threads = 0,
                     const std::string& extra = "") {
  Scene s = parse_scene_text(hopper_text(N, 1.0, R"("x": 0.75, "exit_width": 8, "angle": 30, "outlet": ")" + outlet +
                                                     R"(", "outlet_every": 20)",
                                         R"(, "analysis": {"outflow": {}}, "output": {"frames_every": 20, "observables_every": 20})" + extra, 0.7),
                             "hopper");
  s.run.measure = measure;
  RunOptions o;
  o.output = path;
  o.overwrite = true;
  const int saved = omp_get_max_threads();
  if (threads) omp_set_num_threads(threads);
  OutletRun out;
  out.r = run_scene(s, o);
  omp_set_num_threads(saved);
  out.pos = h5_read_doubles(path, "/particles/bubbles/position/value");
  out.exit_t = h5_read_doubles(path, "/analysis/outflow/exit_time");
  out.exit_id = h5_read_doubles(path, "/analysis/outflow/exit_id");
  out.fixed = h5_read_doubles(path, "/particles/bubbles/fixed");
  out.radius = h5_read_doubles(path, "/particles/bubbles/radius");
  out.n = out.fixed.size();
  out.frames = out.pos.size() / (2 * out.n);
  out.Lx = h5_read_doubles(path, "/particles/bubbles/box/edges")[0];
  out.dt = s.dynamics.dt;
  return out;
}

// Two runs with the same bits: positions in every frame (a removed
// bubble NaN in both) and the exits.
bool same_run(const OutletRun& a, const OutletRun& b) {
  if (a.pos.size() != b.pos.size() || a.exit_id != b.exit_id) return false;
  for (std::size_t k = 0; k < a.pos.size(); ++k)
    if (!(a.pos[k] == b.pos[k] || (std::isnan(a.pos[k]) && std::isnan(b.pos[k])))) return false;
  return true;
}

}  // namespace

TEST_CASE("sink: every exit recorded once, bubbles leave at the outlet only, the hopper drains; 1 and 2 threads the same bits") {
  // 300 bubbles at F_d = 1 through an exit of 8 <R>, a sink at 2 <R> past
  // the exit's end, checked (and framed) every 20 steps. Independently of
  // the log: a bubble is in the simulation while its frame position is
  // finite. Every recorded exit's bubble is gone from the next frame on and
  // was last seen between the exit's end and the line (a bubble moves
  // 0.2 <R> at most between checks: v < 1 <R>/tau here); every bubble gone
  // is a recorded exit or one of those discarded at the start (downstream
  // of the exit's end: never in the hopper); none comes back. The hopper
  // drains: the run stops with no bubble left upstream of the exit.
  const std::string path = (std::filesystem::temp_directory_path() / ("foamjam_sink_" + std::to_string(::getpid()) + ".h5")).string();
  const OutletRun a = outlet_run(path, "sink", 300, 1500);
  const Scene ss = parse_scene_text(hopper_text(300, 1.0, R"("x": 0.75, "exit_width": 8, "angle": 30, "outlet": "sink")",
                                                R"(, "analysis": {"outflow": {}})", 0.7), "hopper");
  const System sys = build_system(ss);
  const double xb = sys.domain.constriction.xb, line = xb + 2.0;
  CHECK(a.r.stopped_early);
  CHECK(a.attr(path, "drained") == "1");
  CHECK(a.attr(path, "clogged") == "0");
  std::vector<long> recorded(a.n, 0);
  for (double id : a.exit_id) recorded[std::size_t(id)] += 1;
  long mobile = 0, gone_unrecorded = 0, came_back = 0, bad_exit = 0, twice = 0;
  for (std::size_t i = 0; i < a.n; ++i) {
    if (a.fixed[i] != 0) continue;
    ++mobile;
    twice += recorded[i] > 1;
    long last_seen = -1;
    for (std::size_t f = 0; f < a.frames; ++f) {
      const bool here = std::isfinite(a.pos[2 * (f * a.n + i)]);
      if (here && last_seen < long(f) - 1) ++came_back;
      if (here) last_seen = long(f);
    }
    const bool gone = last_seen < long(a.frames) - 1;
    if (gone && !recorded[i]) {
      ++gone_unrecorded;
      continue;
    }
    if (recorded[i]) {
      REQUIRE(last_seen >= 0);
      const double x = a.pos[2 * (std::size_t(last_seen) * a.n + i)];
      const double xw = x - a.Lx * std::floor(x / a.Lx);
      bad_exit += !gone || !(xw > xb - 0.2 && xw < line);
    }
  }
  const long exits = long(a.exit_id.size());
  const long discarded = long(a.frames) > 1 ? [&] {
    long k = 0;  // gone by the first frame after the start: downstream of the exit at the start
    for (std::size_t i = 0; i < a.n; ++i) k += a.fixed[i] == 0 && !std::isfinite(a.pos[2 * (a.n + i)]) && !recorded[i];
    return k;
  }() : 0;
  CAPTURE(exits);
  CAPTURE(discarded);
  CHECK(twice == 0);
  CHECK(came_back == 0);
  CHECK(bad_exit == 0);
  CHECK(gone_unrecorded == discarded);
  long falling = 0, upstream = 0;  // still in at the end: only past the exit's end (drained), not yet at the line
  for (std::size_t i = 0; i < a.n; ++i) {
    const double x = a.pos[2 * ((a.frames - 1) * a.n + i)];
    if (a.fixed[i] != 0 || !std::isfinite(x)) continue;
    ++falling;
    upstream += !(x - a.Lx * std::floor(x / a.Lx) >= xb);
  }
  CHECK(upstream == 0);
  CHECK(exits + discarded + falling == mobile);  // drained: all the others left
  // None through a wall: every mobile centre in every frame on the open side.
  double closest = 1e300;
  for (std::size_t f = 0; f < a.frames; ++f)
    for (std::size_t i = 0; i < a.n; ++i) {
      const double x = a.pos[2 * (f * a.n + i)];
      if (a.fixed[i] == 0 && std::isfinite(x)) closest = std::min(closest, wall_distance(sys.domain, x, a.pos[2 * (f * a.n + i) + 1]));
    }
  CHECK(closest > 0);
  CHECK(exits > 200);
  CHECK(a.attr(path, "n_left") == "0");
  // A frame with removed bubbles cannot start a run (--from).
  std::string refused;
  try {
    prepare_from_frame(ss, path, long(a.frames) - 1);
  } catch (const InputError& e) {
    refused = e.what();
  }
  CHECK(refused.find("has left the simulation by then") != std::string::npos);
  // Threads: the same run on 1 and 2 threads, position bits in every frame.
  const OutletRun one = outlet_run(path, "sink", 300, 60, 1), two = outlet_run(path, "sink", 300, 60, 2);
  CHECK(same_run(one, two));
  std::filesystem::remove(path);
}

TEST_CASE("reinsert: the count holds, bubbles go back to the hopper's top with no overlap, 1 and 2 threads the same bits") {
  // 600 bubbles at F_d = 1 recycled by reinsertion, checked and framed
  // every 20 steps (the outlet acts before the frame is written). A bubble
  // past the line leaves into the queue and is placed back as soon as a
  // spot of the top is free; those downstream of the exit at the start
  // queue too. Independently of the log, a reinsertion is a bubble found at
  // the top (upstream of the funnel) whose previous frame had it missing
  // (queued) or downstream of the exit. Each one is at rest and overlaps no
  // other bubble: d >= R_i + R_j for every other one, mobile or fixed, by
  // the minimum image in x (the stated tolerance: none, to rounding). Every
  // frame holds the mobile bubbles less the queue, and the queue empties.
  const std::string path = (std::filesystem::temp_directory_path() / ("foamjam_reinsert_" + std::to_string(::getpid()) + ".h5")).string();
  const OutletRun a = outlet_run(path, "reinsert", 600, 150);
  const auto vel = h5_read_doubles(path, "/particles/bubbles/velocity/value");
  const System sys = build_system(parse_scene_text(hopper_text(600, 1.0, R"("x": 0.75, "exit_width": 8, "angle": 30, "outlet": "reinsert")",
                                                               R"(, "analysis": {"outflow": {}})", 0.7), "hopper"));
  const double top = sys.domain.constriction.xa, xb = sys.domain.constriction.xb;
  auto wrapped = [&](double x) { return x - a.Lx * std::floor(x / a.Lx); };
  long mobile = 0;
  for (double f : a.fixed) mobile += f == 0;
  long reinsertions = 0, moving = 0, overlaps = 0;
  double min_gap = 1e300;
  for (std::size_t f = 1; f < a.frames; ++f) {
    for (std::size_t i = 0; i < a.n; ++i) {
      if (a.fixed[i] != 0) continue;
      const double x = a.pos[2 * (f * a.n + i)], y = a.pos[2 * (f * a.n + i) + 1], x0 = a.pos[2 * ((f - 1) * a.n + i)];
      if (!std::isfinite(x) || !(wrapped(x) < top) || (std::isfinite(x0) && !(wrapped(x0) > xb))) continue;
      ++reinsertions;
      moving += vel[2 * (f * a.n + i)] != 0 || vel[2 * (f * a.n + i) + 1] != 0;
      for (std::size_t j = 0; j < a.n; ++j) {
        if (j == i || !std::isfinite(a.pos[2 * (f * a.n + j)])) continue;
        double dx = x - a.pos[2 * (f * a.n + j)];
        dx -= a.Lx * std::nearbyint(dx / a.Lx);
        const double dy = y - a.pos[2 * (f * a.n + j) + 1];
        const double gap = std::sqrt(dx * dx + dy * dy) - a.radius[i] - a.radius[j];
        min_gap = std::min(min_gap, gap);
        overlaps += gap < -1e-12;
      }
    }
  }
  long last_count = 0, over = 0;
  for (std::size_t f = 0; f < a.frames; ++f) {
    long c = 0;
    for (std::size_t i = 0; i < a.n; ++i) c += a.fixed[i] == 0 && std::isfinite(a.pos[2 * (f * a.n + i)]);
    over += c > mobile;
    last_count = c;
  }
  CAPTURE(a.exit_id.size());
  CAPTURE(reinsertions);
  CAPTURE(min_gap);
  CHECK(a.attr(path, "clogged") == "0");
  CHECK(a.exit_id.size() > 50);
  CHECK(reinsertions >= long(a.exit_id.size()));  // every exit, and the bubbles queued at the start
  CHECK(moving == 0);
  CHECK(overlaps == 0);
  CHECK(over == 0);
  CHECK(a.attr(path, "queued") == "0");
  CHECK(last_count == mobile);
  // Threads.
  const OutletRun one = outlet_run(path, "reinsert", 600, 40, 1), two = outlet_run(path, "reinsert", 600, 40, 2);
  CHECK(same_run(one, two));
  CHECK(one.exit_id.size() > 3);
  std::filesystem::remove(path);
}

TEST_CASE("outlet: a line past the box's end, and analyses that follow each bubble, are refused with a sink or reinsertion") {
  CHECK(err(hopper_text(600, 0.05, R"("outlet": "sink", "outlet_distance": 40)")).find("domain.outlet_distance: got 40; a \"sink\" outlet's line must lie at least 4 <R> before the box's end") != std::string::npos);
  CHECK(err(hopper_text(600, 0.05, R"("outlet": "reinsert")", R"(, "analysis": {"msd": {}})")).find("analysis.msd: got given with domain.outlet \"reinsert\"") != std::string::npos);
  CHECK(err(hopper_text(600, 0.05, R"("outlet": "sink")", R"(, "analysis": {"autocorrelation": {}})")).find("analysis.autocorrelation: got given with domain.outlet \"sink\"") != std::string::npos);
  CHECK(err(hopper_text(600, 0.05, R"("outlet": "drain")")).find("domain.outlet") != std::string::npos);
  CHECK(err(hopper_text(600, 0.05, R"("outlet": "periodic")", R"(, "analysis": {"msd": {}})")) == "accepted");
}

TEST_CASE("arch finder: a hand-built chain from wall to wall, and none when it is broken") {
  // A channel box 20 x 7.7 with one fixed bubble on each wall line at x =
  // 10 (y = 0 and 7.7) and three mobile ones between them: (10, 1.9),
  // (10.3, 3.85), (10, 5.8), each touching the next (1.9, 1.97, 1.97 and
  // 1.9 apart: overlaps of unit discs). An extra mobile bubble at (12.2,
  // 3.85) touches the middle one only. The arch: the three, bottom first;
  // the extra is not in it. Without the middle bubble nothing joins the walls.
  const std::vector<fjt::B> bs = {{10, 0, 1, 0, 0, true}, {10, 7.7, 1, 0, 0, true}, {10, 1.9, 1}, {10.3, 3.85, 1},
                                  {10, 5.8, 1}, {12.2, 3.85, 1}};
  const Scene s = fjt::scene_of(20, 7.7, bs, R"({"repulsion": {}})");
  System sys = build_system(s);
  const auto arch = find_arch(sys, 0, 20, 0.0);
  REQUIRE(arch.size() == 3);
  CHECK(arch[0] == 2);
  CHECK(arch[1] == 3);
  CHECK(arch[2] == 4);
  // A window that leaves the chain out finds none.
  CHECK(find_arch(sys, 11.5, 20, 0.0).empty());
  // Broken: the middle bubble moved away.
  std::vector<fjt::B> broken = bs;
  broken[3].x = 16;
  System b = build_system(fjt::scene_of(20, 7.7, broken, R"({"repulsion": {}})"));
  CHECK(find_arch(b, 0, 20, 0.0).empty());
  // Gaps of 0.05 (no overlap) join a chain 2.05 apart only through the
  // attraction band (eps = 0.1).
  const std::vector<fjt::B> gap = {{10, 0, 1, 0, 0, true}, {10, 8.2, 1, 0, 0, true}, {10, 2.05, 1}, {10, 4.1, 1}, {10, 6.15, 1}};
  System g = build_system(fjt::scene_of(20, 8.2, gap, R"({"repulsion": {}, "attraction": {"alpha": 1}})"));
  CHECK(find_arch(g, 0, 20, 0.0).empty());
  CHECK(find_arch(g, 0, 20, 0.1).size() == 3);
}

TEST_CASE("outflow: every passage through the exit recorded once; a long pause at a narrow exit is a clog with an arch") {
  // The drain of the test above with the outflow analysis: the exits it
  // records equal, bubble by bubble, the net forward crossings of the outlet
  // line x = xb + outlet_distance (mod Lx) counted independently from the
  // unwrapped positions at the start and the end (a bubble that steps back
  // over the line and forward again crosses it net once, and is recorded
  // once).
  const std::string path = (std::filesystem::temp_directory_path() / ("foamjam_outflow_" + std::to_string(::getpid()) + ".h5")).string();
  {
    Scene s = parse_scene_text(hopper_text(600, 1.0, R"("x": 0.75, "exit_width": 8, "angle": 30)",
                                           R"(, "analysis": {"outflow": {}}, "output": {"frames_every": 100000, "observables_every": 10})", 0.7),
                               "hopper");
    s.run.measure = 200;
    RunOptions o;
    o.output = path;
    o.overwrite = true;
    run_scene(s, o);
    const auto pos = h5_read_doubles(path, "/particles/bubbles/position/value");
    const auto img = h5_read_doubles(path, "/particles/bubbles/image/value");
    const auto fixed = h5_read_doubles(path, "/particles/bubbles/fixed");
    const auto edges = h5_read_doubles(path, "/particles/bubbles/box/edges");
    const std::size_t n = fixed.size(), last = pos.size() / (2 * n) - 1;
    const System sys = build_system(s);
    const double line = sys.domain.constriction.xb + 2.0, Lx = edges[0];
    std::vector<double> per(n, 0.0);
    long net = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (fixed[i] != 0) continue;
      const double a = pos[2 * i] + Lx * img[2 * i], b = pos[2 * (last * n + i)] + Lx * img[2 * (last * n + i)];
      net += long(std::floor((b - line) / Lx) - std::floor((a - line) / Lx));
      per[i] = std::floor((b - line) / Lx) - std::floor((a - line) / Lx);
    }
    const auto ids = h5_read_doubles(path, "/analysis/outflow/exit_id");
    std::vector<double> counted(n, 0.0);
    for (double id : ids) counted[std::size_t(id)] += 1;
    long differ = 0;
    for (std::size_t i = 0; i < n; ++i) differ += fixed[i] == 0 && counted[i] != per[i];
    CAPTURE(net);
    CHECK(net > 100);
    CHECK(long(ids.size()) == net);
    CHECK(differ == 0);
    CHECK(h5_read_attr(path, "/analysis/outflow", "clogged") == "0");
  }
  {
    // Weak driving (F_d = 0.05) through an exit 2.2 <R> clear of the rows
    // (1.1 mean diameters): the flow pauses for longer than clog_time (200
    // tau; pauses of 700 tau were measured here before a bubble squeezed
    // through), which ends the run as a clog; the arch found then joins the
    // two walls' rows across the exit.
    Scene s = parse_scene_text(hopper_text(600, 0.05, R"("x": 0.75, "exit_width": 4.2, "angle": 30)",
                                           R"(, "analysis": {"outflow": {}}, "output": {"frames_every": 100000, "observables_every": 10})", 0.7),
                               "hopper");
    s.run.measure = 1500;
    RunOptions o;
    o.output = path;
    o.overwrite = true;
    const RunSummary r = run_scene(s, o);
    CHECK(r.stopped_early);
    CHECK(h5_read_attr(path, "/analysis/outflow", "clogged") == "1");
    const double t_clog = std::stod(h5_read_attr(path, "/analysis/outflow", "t_clog"));
    CHECK(double(r.steps) * s.dynamics.dt - t_clog >= 200 - 0.1);
    const auto arch = h5_read_doubles(path, "/analysis/outflow/arch_id");
    CHECK(arch.size() >= 2);
    // The clog's record: one clog, at the last exit, that lasted (the run stopped).
    const auto start = h5_read_doubles(path, "/analysis/outflow/clog_start");
    REQUIRE(start.size() == 1);
    CHECK(start[0] == t_clog);
    CHECK(h5_read_doubles(path, "/analysis/outflow/clog_end")[0] == -1);
    CHECK(h5_read_doubles(path, "/analysis/outflow/clog_exits")[0] == double(h5_read_doubles(path, "/analysis/outflow/exit_time").size()));
    CHECK(h5_read_doubles(path, "/analysis/outflow/clog_arch")[0] == double(arch.size()));
  }
  std::filesystem::remove(path);
  // The outflow belongs to a hopper.
  CHECK(err(R"({"analysis": {"outflow": {}}})").find("analysis.outflow: got given with domain.kind \"channel\"") != std::string::npos);
}

TEST_CASE("Kaplan-Meier survival: by hand, with ties and censoring; without censoring the empirical survival") {
  // 3, 5, 5+, 8, 10+, 12 (+: censored). At 3: 6 at risk, S = 5/6; at 5: 5
  // at risk (the censored 5 counts), S = 5/6 * 4/5 = 2/3; at 8: 3 at risk
  // (8, 10, 12), S = 2/3 * 2/3 = 4/9; at 12: 1 at risk, S = 0.
  const auto S = kaplan_meier({8, 5, 3, 12, 5, 10}, {true, false, true, true, true, false});
  REQUIRE(S.size() == 4);
  CHECK(S[0].first == 3);
  CHECK(S[0].second == doctest::Approx(5.0 / 6).epsilon(1e-15));
  CHECK(S[1].first == 5);
  CHECK(S[1].second == doctest::Approx(2.0 / 3).epsilon(1e-15));
  CHECK(S[2].first == 8);
  CHECK(S[2].second == doctest::Approx(4.0 / 9).epsilon(1e-15));
  CHECK(S[3].first == 12);
  CHECK(S[3].second == 0.0);
  // No censoring: the fraction of values above n.
  const auto E = kaplan_meier({2, 1, 4, 2}, {true, true, true, true});
  REQUIRE(E.size() == 3);
  CHECK(E[0].second == doctest::Approx(0.75).epsilon(1e-15));
  CHECK(E[1].second == doctest::Approx(0.25).epsilon(1e-15));
  CHECK(E[2].second == 0.0);
}
