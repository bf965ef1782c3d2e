// Domains beyond the straight channel (docs/geometries.md): the obstacle.
#include <doctest/doctest.h>

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "foamjam/core/error.hpp"
#include "foamjam/io/h5_read.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/prepare.hpp"
#include "foamjam/scene/scene.hpp"
#include "helpers.hpp"

using namespace foamjam;

namespace {

constexpr auto err = fjt::input_error_of;

// A small channel (N mobile, the paper's terms at alpha) with a centred
// obstacle of radius R, driven by the body force at F_d.
std::string obstacle_text(long N, double R, double F_d, double alpha, const std::string& obstacle_extra = "") {
  return R"({"geometry": {"N": )" + std::to_string(N) + R"(, "phi": 0.95, "aspect": 3, "w": 0.75},
    "domain": {"kind": "obstacle", "x": 0.5, "y": 0.5, "radius": )" + std::to_string(R) + obstacle_extra + R"(},
    "forces": {"repulsion": {}, "attraction": {"alpha": )" + std::to_string(alpha) + R"(}, "viscous": {},
               "viscous_extended": {}, "drive": {"F_d": )" + std::to_string(F_d) + R"(, "mode": "body"}},
    "dynamics": {"dt": 0.01, "mass": 0.1}, "run": {"transient": 0, "measure": 10}})";
}

}  // namespace

TEST_CASE("obstacle: the ring has no gap, the packing leaves it free, phi counts the open area") {
  const Scene s = parse_scene_text(obstacle_text(400, 4.0, 0.1, 0.5), "obstacle");
  const System sys = build_system(s);
  REQUIRE(sys.domain.has_obstacle);
  const Obstacle& o = sys.domain.obstacle;
  CHECK(o.x == doctest::Approx(0.5 * sys.domain.Lx).scale(0));
  CHECK(o.y == doctest::Approx(0.5 * sys.domain.Ly).scale(0));
  // phi over the open area: pi sum R^2 / (Lx Ly - pi R_o^2) is the scene's
  // phi up to the sampling of the radii (400 draws: <R^2> within ~3 %).
  double gas = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) gas += M_PI * sys.p.radius[i] * sys.p.radius[i];
  CHECK(gas / sys.domain.open_area() == doctest::Approx(0.95).epsilon(0.03).scale(0));
  CHECK(sys.domain.open_area() == doctest::Approx(sys.domain.Lx * sys.domain.Ly - M_PI * 16.0).scale(0));
  // The ring: ceil(pi R / r) fixed bubbles on the circle, neighbours at
  // most 2 r apart (touching or overlapping: nothing passes between them).
  std::vector<double> angles;
  for (std::size_t i = sys.p.n_mobile; i < sys.p.size(); ++i)
    if (sys.domain.on_obstacle(sys.p.x[i], sys.p.y[i]))
      angles.push_back(std::atan2(sys.p.y[i] - o.y, sys.domain.wrap_dx(sys.p.x[i] - o.x)));
  CHECK(angles.size() == std::size_t(std::ceil(M_PI * 4.0 / 1.0)));
  std::sort(angles.begin(), angles.end());
  for (std::size_t k = 0; k < angles.size(); ++k) {
    const double a = angles[k], b = k + 1 < angles.size() ? angles[k + 1] : angles[0] + 2 * M_PI;
    CHECK(2 * o.R * std::sin(0.5 * (b - a)) <= 2.0 + 1e-12);  // chord between neighbours
  }
  // No mobile bubble starts inside the ring.
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) CHECK(sys.domain.obstacle_distance(sys.p.x[i], sys.p.y[i]) > o.R);
}

TEST_CASE("obstacle backstop: the hand-computed push, and F = -dU/dr by central differences") {
  Domain d = Domain(40, 20).with_obstacle(Obstacle{20, 10, 5});
  const double kb = 10, r = 0.8;
  // A bubble at distance 5.3 from the centre along (3, 4)/5: its disc
  // crosses the circle by s = 5 + 0.8 - 5.3 = 0.5; push kb s / r = 6.25
  // outward.
  double fx = 0, fy = 0;
  d.obstacle_push(20 + 0.6 * 5.3, 10 + 0.8 * 5.3, r, kb, fx, fy);
  CHECK(fx == doctest::Approx(6.25 * 0.6).epsilon(1e-12).scale(0));
  CHECK(fy == doctest::Approx(6.25 * 0.8).epsilon(1e-12).scale(0));
  // Out of reach: exactly zero.
  fx = fy = 0;
  d.obstacle_push(20 + 5.81, 10, r, kb, fx, fy);
  CHECK(fx == 0.0);
  CHECK(fy == 0.0);
  // U = kb s^2 / (2 r): the force is its negative gradient.
  auto U = [&](double x, double y) {
    const double s = 5 + r - d.obstacle_distance(x, y);
    return s > 0 ? kb * s * s / (2 * r) : 0.0;
  };
  const double h = 1e-6;
  for (double a : {0.3, 1.7, 3.0, 4.4}) {
    const double x = 20 + 5.4 * std::cos(a), y = 10 + 5.4 * std::sin(a);
    fx = fy = 0;
    d.obstacle_push(x, y, r, kb, fx, fy);
    CHECK(fx == doctest::Approx(-(U(x + h, y) - U(x - h, y)) / (2 * h)).epsilon(1e-6).scale(0));
    CHECK(fy == doctest::Approx(-(U(x, y + h) - U(x, y - h)) / (2 * h)).epsilon(1e-6).scale(0));
  }
  // Periodic in x: an obstacle near x = 0 pushes a bubble at x near Lx.
  Domain e = Domain(40, 20).with_obstacle(Obstacle{1, 10, 5});
  fx = fy = 0;
  e.obstacle_push(40 - 4.5, 10, r, kb, fx, fy);  // 5.5 from the centre through x = 0
  CHECK(fx == doctest::Approx(-kb * 0.3 / r).epsilon(1e-12).scale(0));
}

TEST_CASE("obstacle in a flowing foam: drag along the flow, zero mean lift, nothing enters, the walls take the drive") {
  // Flowing (F_d = 0.3 with the body drive, well above jamming at alpha
  // 0.5), four seeds of 300 tau each after 50 tau: the drag is a large
  // positive share of the drive in every run; the lift of a centred
  // obstacle averages to zero over the seeds within 3 standard errors of
  // that mean (from the seeds' scatter: one run's blocks underrate it, the
  // packing's asymmetry persisting for ~100 tau); the backstop keeps every
  // centre outside the ring; the fixed bubbles (walls and obstacle) take
  // the drive applied (2 %).
  std::vector<double> lifts;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    CAPTURE(seed);
    Scene s = parse_scene_text(obstacle_text(400, 4.0, 0.3, 0.5), "obstacle");
    s.seed = seed;
    Prepared pr = prepare_scene(s);
    System& sys = pr.sys;
    const double R = sys.domain.obstacle.R;
    double drag = 0, lift = 0, wall = 0, drive = 0, closest = 1e300;
    long n = 0;
    for (long k = 1; k <= 35000; ++k) {
      const bool sample = k % 10 == 0;
      REQUIRE_FALSE(pr.integrator->step(sys, sample).bad);
      if (!sample) continue;
      for (std::size_t i = 0; i < sys.p.n_mobile; ++i)
        closest = std::min(closest, sys.domain.obstacle_distance(sys.p.x[i], sys.p.y[i]));
      if (k <= 5000) continue;  // transient
      const BoundarySample d = sys.boundary_sample();
      drag += d.obstacle_fx;
      lift += d.obstacle_fy;
      wall += d.wall_fx;
      drive += sys.drive_sample().force;
      ++n;
    }
    drag /= double(n); lift /= double(n); wall /= double(n); drive /= double(n);
    CAPTURE(drag);
    CHECK(drag > 0.2 * drive);
    CHECK(std::abs(wall - drive) < 0.02 * drive);
    CHECK(closest > R);
    lifts.push_back(lift / drive);
  }
  double m = 0, v = 0;
  for (double l : lifts) m += l / double(lifts.size());
  for (double l : lifts) v += (l - m) * (l - m) / double(lifts.size() - 1);
  const double sem = std::sqrt(v / double(lifts.size()));
  CAPTURE(m);
  CAPTURE(sem);
  CHECK(std::abs(m) < 3 * sem);
  CHECK(sem < 0.05);  // and the lift is small: a few % of the drive
}

TEST_CASE("obstacle: 1 and 2 threads give the same bits") {
  const Scene s = parse_scene_text(obstacle_text(400, 4.0, 0.3, 0.5), "obstacle");
  CHECK(fjt::hash_after_steps(s, 1, 400) == fjt::hash_after_steps(s, 2, 400));
}

TEST_CASE("obstacle: bad geometry is refused with the field named") {
  // Wider than the channel allows at y = 0.5 (Ly ~ 21 for N = 400 with R = 12).
  CHECK(err(obstacle_text(400, 12.0, 0.1, 0.5)).find("domain: got y = 0.5, radius = 12") != std::string::npos);
  // Off centre so far that it crosses the wall.
  CHECK(err(obstacle_text(400, 4.0, 0.1, 0.5, R"(, "y": 0.9)")).find("must lie inside the channel") != std::string::npos);
  CHECK(err(obstacle_text(400, 4.0, 0.1, 0.5, R"(, "y": 1.2)")).find("domain.y: got 1.2") != std::string::npos);
  CHECK(err(obstacle_text(400, -1.0, 0.1, 0.5)).find("domain.radius: got -1") != std::string::npos);
  // Not with explicit bubbles.
  CHECK(err(R"({"box": {"Lx": 20, "Ly": 10}, "bubbles": {"x": [5], "y": [5], "radius": [1]}, "domain": {"kind": "obstacle"}})")
            .find("domain.kind: got \"obstacle\" with box + bubbles") != std::string::npos);
  // The spelling before the domain was one section gets one line naming the new one.
  CHECK(err(R"({"obstacle": {"radius": 3}})").find("obstacle: got {\"radius\":3}; the domain is one section now: write \"domain\": {\"kind\": \"obstacle\"") != std::string::npos);
  // Another kind's field is refused, naming the kind it belongs to.
  CHECK(err(R"({"domain": {"kind": "obstacle", "width_ratio": 0.5}})").find("domain.width_ratio: got 0.5; applies only when domain.kind is \"constriction\"") != std::string::npos);
  CHECK(err(R"({"domain": {"radius": 3}})").find("applies only when domain.kind is \"obstacle\"") != std::string::npos);
}

TEST_CASE("walls that cannot leak: the paper packing that leaked holds with the backstop, which is the default") {
  // sweeps/scenes/paper_flow.json, seed 2, alpha = 0, F_d = 0.5 (the
  // paper's inlet drive): without the backstop bubble 957 squeezes between
  // two wall bubbles and leaves the channel at step 17845 (REPRODUCTION.md's
  // leaking runs); with walls.backstop the same packing runs past that
  // step with every mobile centre inside 0 < y < Ly (the same scene and
  // seed; the backstop also acts in the preparation). The scene as
  // committed (no walls.backstop) holds: the backstop is on by default.
  // The bubble-against-a-gap case is in test_drive.cpp ("wall backstop: ...").
  for (const std::string set : {"default", "false", "true"}) {
    CAPTURE(set);
    const bool backstop = set != "false";
    std::vector<std::string> over = {"forces.attraction.alpha=0", "forces.drive.F_d=0.5"};
    if (set != "default") over.push_back("walls.backstop=" + set);
    Scene s = load_scene_file(std::string(FOAMJAM_TEST_DIR) + "/../sweeps/scenes/paper_flow.json", over, 2);
    CHECK(s.walls.backstop.value_or(false) == backstop);
    Prepared pr = prepare_scene(s);
    System& sys = pr.sys;
    long escaped_at = -1;
    for (long k = 1; k <= 20000 && escaped_at < 0; ++k) {
      if (pr.integrator->step(sys, false).bad) escaped_at = k;
    }
    double lo = 1e300, hi = -1e300;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) { lo = std::min(lo, sys.p.y[i]); hi = std::max(hi, sys.p.y[i]); }
    if (backstop) {
      CHECK(escaped_at == -1);
      CHECK(lo > 0);
      CHECK(hi < sys.domain.Ly);
    } else {
      CHECK(escaped_at > 0);  // the leak this test is about is still there without the backstop
      CHECK((lo <= 0 || hi >= sys.domain.Ly));
    }
  }
}

// ---- The periodic box: no walls, periodic in x and y ----

namespace {

std::string box_text(long N, double phi, const std::string& forces, const std::string& extra = "") {
  return R"({"seed": 5, "domain": {"kind": "periodic_box"}, "geometry": {"N": )" + std::to_string(N) +
         R"(, "phi": )" + std::to_string(phi) + R"(, "aspect": 1.5, "w": 0.75}, "forces": )" + forces +
         R"(, "dynamics": {"dt": 0.01, "mass": 0.1}, "run": {"transient": 0, "measure": 10})" + extra + "}";
}
const char* kAllTerms = R"({"repulsion": {}, "attraction": {"alpha": 1.0}, "viscous": {}, "viscous_extended": {}})";

}  // namespace

TEST_CASE("periodic box: a pair across y = 0 feels the hand-computed force, through the list") {
  // Radii 1 and 1 at y = 0.3 and y = Ly - 0.5: the minimum image puts them
  // 0.8 apart across the boundary, overlap 1.2, k_r = F0/2: the lower one
  // is pushed up by 0.6, the upper one down (Newton's third law).
  const double Ly = 20;
  Scene s = fjt::scene_of(20, Ly, {{5, 0.3, 1.0}, {5, Ly - 0.5, 1.0}}, R"({"repulsion": {}})",
                          R"("domain": {"kind": "periodic_box"})");
  System sys = build_system(s);
  REQUIRE(sys.domain.periodic_y);
  CHECK(sys.p.size() == 2);  // no wall bubbles
  sys.compute_forces(false);
  const auto f = fjt::forces_by_id(sys);
  CHECK(f[0][1] == doctest::Approx(0.6).epsilon(1e-12).scale(0));
  CHECK(f[1][1] == doctest::Approx(-0.6).epsilon(1e-12).scale(0));
  CHECK(f[0][0] == doctest::Approx(0.0));
  // The same pair in a channel box (no periodicity in y) does not touch.
  Scene c = fjt::scene_of(20, Ly, {{5, 0.3, 1.0}, {5, Ly - 0.5, 1.0}}, R"({"repulsion": {}})");
  System cs = build_system(c);
  cs.compute_forces(false);
  CHECK(fjt::forces_by_id(cs)[0][1] == 0.0);
}

TEST_CASE("periodic box: the list stays complete across both boundaries while bubbles move") {
  // A dense box with fast random velocities (many sorted and unsorted
  // rebuilds): after every 10th step the forces equal the O(N^2)
  // reference with the minimum image in x and y.
  Scene s = parse_scene_text(box_text(300, 0.95, kAllTerms), "box");
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  sys.sort_every = 4;
  Rng rng(3);
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) { sys.p.vx[i] = 20 * (rng.uniform() - 0.5); sys.p.vy[i] = 20 * (rng.uniform() - 0.5); }
  const long b0 = sys.nl.builds();
  double worst = 0, scale = 0;
  for (int k = 0; k < 200; ++k) {
    REQUIRE_FALSE(pr.integrator->step(sys, false).bad);
    if (k % 10 != 9) continue;
    sys.compute_forces(false);
    const fjt::Ref r = fjt::reference_forces(s, sys);
    for (std::size_t i = 0; i < sys.p.size(); ++i) {
      worst = std::max({worst, std::abs(sys.p.fx[i] - r.fx[i]), std::abs(sys.p.fy[i] - r.fy[i])});
      scale = std::max({scale, std::abs(r.fx[i]), std::abs(r.fy[i])});
    }
  }
  CHECK(sys.nl.builds() - b0 >= 8);
  CAPTURE(scale);
  CHECK(worst < 1e-11);
  // y, like x, stays wrapped into the box (within a skin) by the sorts.
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
    CHECK(sys.p.y[i] >= -sys.skin);
    CHECK(sys.p.y[i] < sys.domain.Ly + sys.skin);
  }
}

TEST_CASE("periodic box: with no drive the momentum stays what it was, to round-off") {
  // Every term is a pair force applied as +f and -f and there are no
  // walls, so sum m v is constant; in floating point each step's force sum
  // is a rounding error of order 1e-16 sum |f| (sum |f| ~ 1e2 here), so
  // over 3000 steps of dt 0.01 the drift is of order 1e-12. The check
  // allows 1e-10 of the bubbles' total |m v|. In a channel the walls take
  // momentum: the same foam between walls loses most of its drift in the
  // same time (the contrast shows the check can fail).
  auto run = [](const std::string& text) {
    Scene s = parse_scene_text(text, "box");
    Prepared pr = prepare_scene(s);
    System& sys = pr.sys;
    Rng rng(11);
    double P0x = 0, P0y = 0, scale = 0;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
      sys.p.vx[i] = 0.2 + 0.5 * fjt::normal(rng);
      sys.p.vy[i] = -0.1 + 0.5 * fjt::normal(rng);
      P0x += sys.mass * sys.p.vx[i];
      P0y += sys.mass * sys.p.vy[i];
      scale += sys.mass * std::hypot(sys.p.vx[i], sys.p.vy[i]);
    }
    for (long k = 0; k < 3000; ++k) REQUIRE_FALSE(pr.integrator->step(sys, k % 10 == 0).bad);
    double Px = 0, Py = 0;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) { Px += sys.mass * sys.p.vx[i]; Py += sys.mass * sys.p.vy[i]; }
    return std::array<double, 4>{Px - P0x, Py - P0y, P0x, scale};
  };
  const auto box = run(box_text(300, 0.95, kAllTerms));
  CAPTURE(box[0]);
  CAPTURE(box[1]);
  CHECK(std::abs(box[0]) < 1e-10 * box[3]);
  CHECK(std::abs(box[1]) < 1e-10 * box[3]);
  const auto channel = run(R"({"seed": 5, "geometry": {"N": 300, "phi": 0.95, "aspect": 1.5, "w": 0.75}, "forces": )" +
                           std::string(kAllTerms) + R"(, "dynamics": {"dt": 0.01, "mass": 0.1}, "run": {"transient": 0, "measure": 10}})");
  CHECK(std::abs(channel[0]) > 0.5 * std::abs(channel[2]));
}

TEST_CASE("periodic box: 1 and 2 threads give the same bits") {
  const Scene s = parse_scene_text(box_text(400, 0.9, kAllTerms), "box");
  CHECK(fjt::hash_after_steps(s, 1, 400) == fjt::hash_after_steps(s, 2, 400));
}

TEST_CASE("periodic box: what it cannot have is refused with the field named") {
  CHECK(err(box_text(300, 0.9, kAllTerms, R"(, "walls": {})")).find("walls: got {}") != std::string::npos);
  CHECK(err(box_text(300, 0.9, kAllTerms, R"(, "walls": false)")) == "accepted");
  CHECK(err(R"({"domain": {"kind": "periodic_box", "radius": 3}})").find("domain.radius: got 3; applies only when domain.kind is \"obstacle\"") != std::string::npos);
  CHECK(err(box_text(300, 0.9, kAllTerms, R"(, "analysis": {"centreline": {}})")).find("analysis.centreline") != std::string::npos);
  CHECK(err(box_text(300, 0.9, kAllTerms, R"(, "analysis": {"velocity_profile": {}})")).find("analysis.velocity_profile") != std::string::npos);
  CHECK(err(R"({"domain": {"kind": "torus"}})").find("domain.kind: got \"torus\"") != std::string::npos);
  // Too short for three rows of cells.
  try {
    build_system(fjt::scene_of(20, 6, {{5, 3, 1.0}}, R"({"repulsion": {}})", R"("domain": {"kind": "periodic_box"})"));
    FAIL("accepted");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("box.Ly: got 6") != std::string::npos);
  }
}

TEST_CASE("FIRE declares a packing with no forces at all relaxed (an unjammed periodic box)") {
  // Two bubbles that do not touch: every force is exactly 0, so FIRE's
  // power P = F.v is 0 at every iteration (a restart each time); the
  // packing is relaxed and must be reported so at once.
  Scene s = fjt::scene_of(20, 20, {{5, 5, 1.0}, {15, 12, 1.0}}, R"({"repulsion": {}})",
                          R"("domain": {"kind": "periodic_box"})");
  System sys = build_system(s);
  const MinimizeResult r = minimize_fire(sys, 1e-10, 100);
  CHECK(r.converged);
  CHECK(r.iterations == 1);
  CHECK(r.max_force == 0.0);
}

// ---- Sheared walls (plane Couette) ----

namespace {

std::string couette_text(long N, double U, const std::string& extra = "") {
  return R"({"seed": 3, "geometry": {"N": )" + std::to_string(N) + R"(, "phi": 0.95, "aspect": 2, "w": 0.75},
    "domain": {"kind": "couette", "speed": )" + std::to_string(U) + R"(}, "walls": {"backstop": true},
    "forces": {"repulsion": {}, "viscous": {}, "viscous_extended": {}},
    "dynamics": {"dt": 0.01, "mass": 0.1}, "run": {"transient": 100, "measure": 200},
    "output": {"observables_every": 10})" + extra + "}";
}

}  // namespace

TEST_CASE("sheared walls: the rows move at +-U/2, and the list stays complete with them") {
  // U = 2 (fast, so the walls cross many skins): after 300 steps every
  // wall bubble has moved by +-U/2 * 3 tau along x (mod Lx), and after every
  // 10th step the forces equal the O(N^2) reference, whose viscous terms
  // see the walls' velocities.
  Scene s = parse_scene_text(couette_text(300, 2.0), "couette");
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  REQUIRE(sys.nl.tracks_fixed());
  std::vector<double> x0(sys.p.size()), y0(sys.p.size());
  for (std::size_t k = 0; k < sys.p.size(); ++k) { x0[sys.p.id[k]] = sys.p.x[k]; y0[sys.p.id[k]] = sys.p.y[k]; }
  const long b0 = sys.nl.builds();
  double worst = 0;
  for (int k = 0; k < 300; ++k) {
    REQUIRE_FALSE(pr.integrator->step(sys, false).bad);
    if (k % 10 != 9) continue;
    sys.compute_forces(false);
    const fjt::Ref r = fjt::reference_forces(s, sys);
    for (std::size_t i = 0; i < sys.p.size(); ++i)
      worst = std::max({worst, std::abs(sys.p.fx[i] - r.fx[i]), std::abs(sys.p.fy[i] - r.fy[i])});
  }
  CHECK(worst < 1e-11);
  CHECK(sys.nl.builds() - b0 >= 5);  // 3 <R> of wall travel: several rebuilds forced by the walls
  const double Lx = sys.domain.Lx;
  for (std::size_t k = sys.p.n_mobile; k < sys.p.size(); ++k) {
    const std::uint32_t id = sys.p.id[k];
    const double v = y0[id] > sys.domain.mid_y() ? 1.0 : -1.0;
    CHECK(sys.p.vx[k] == v);
    CHECK(sys.p.y[k] == y0[id]);
    const double moved = Domain::min_image(sys.p.x[k] - (x0[id] + v * 3.0), Lx, 1 / Lx);
    CHECK(std::abs(moved) < 1e-9);
  }
}

TEST_CASE("plane Couette in a steady state: equal wall stresses, the walls' power dissipated, a linear profile") {
  // 400 bubbles of a repulsive foam (phi 0.95) sheared at U = 0.2 for
  // 100 tau, then 200 tau measured, two seeds: the two walls' shear stresses
  // agree within 3 standard errors of the block means (momentum balance:
  // what one wall puts in the other takes), the power the walls put in
  // equals the viscous dissipation rate within 3 % (energy balance; the
  // stored energy does not grow), and the gap is sheared through its bulk:
  // the central half's shear rate is between 0.3 and 1.2 of the nominal
  // U/Ly (0.83-0.89 measured at this U with 1000 bubbles; a plug between
  // slipping walls would give ~0, shear localised in the middle more).
  for (std::uint64_t seed : {3u, 4u}) {
    CAPTURE(seed);
    Scene s = parse_scene_text(couette_text(400, 0.2), "couette");
    s.seed = seed;
    RunOptions opt;
    opt.output = (std::filesystem::temp_directory_path() /
                  ("foamjam_couette_" + std::to_string(getpid()) + "_" + std::to_string(seed) + ".h5")).string();
    opt.overwrite = true;
    const ShearBalance b = run_scene(s, opt).shear;
    std::filesystem::remove(opt.output);
    CAPTURE(b.stress_top);
    CAPTURE(b.stress_bottom);
    CAPTURE(b.stress_err);
    REQUIRE(b.samples == 2000);
    CHECK(b.stress > 0);
    CHECK(std::abs(b.stress_top - b.stress_bottom) < 3 * b.stress_err + 1e-3 * b.stress);
    CHECK(b.power_in == doctest::Approx(b.dissipation).epsilon(0.03).scale(0));
    CHECK(b.shear_rate > 0.3 * b.shear_rate_nominal);
    CHECK(b.shear_rate < 1.2 * b.shear_rate_nominal);
  }
}

TEST_CASE("plane Couette: 1 and 2 threads give the same bits") {
  const Scene s = parse_scene_text(couette_text(400, 0.5), "couette");
  CHECK(fjt::hash_after_steps(s, 1, 400) == fjt::hash_after_steps(s, 2, 400));
}

TEST_CASE("plane Couette: what it cannot have is refused with the field named") {
  CHECK(err(couette_text(300, 0.2)) == "accepted");
  CHECK(err(R"({"domain": {"kind": "couette", "radius": 3}})").find("domain.radius: got 3; applies only when domain.kind is \"obstacle\"") != std::string::npos);
  CHECK(err(R"({"walls": {"speed": 0.1}})").find("walls.speed: got 0.1; sheared walls are a domain kind now: write \"domain\": {\"kind\": \"couette\"") != std::string::npos);
  std::string implicit = couette_text(300, 0.2);
  implicit.replace(implicit.find(R"("dt": 0.01)"), 10, R"("integrator": "implicit_euler", "dt": 0.01)");
  CHECK(err(implicit).find("explicit integrator") != std::string::npos);
  // U with no walls: explicit bubbles without walls, and a periodic box.
  CHECK(err(R"({"box": {"Lx": 20, "Ly": 10}, "bubbles": {"x": [5], "y": [5], "radius": [1]}, "domain": {"kind": "couette", "speed": 0.1}, "walls": {}})") == "accepted");
  CHECK(err(R"({"domain": {"kind": "couette", "speed": 0.1}, "walls": false})").find("walls: got false; sheared walls need walls") != std::string::npos);
}

// ---- The constriction ----

namespace {

std::string constriction_text(long N, double F_d, double taper, const std::string& extra = "") {
  return R"({"seed": 1, "geometry": {"N": )" + std::to_string(N) + R"(, "phi": 0.95, "aspect": 3, "w": 0.75},
    "domain": {"kind": "constriction", "x": 0.5, "width_ratio": 0.5, "length": 0.3, "taper": )" + std::to_string(taper) + R"(},
    "forces": {"repulsion": {}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": )" + std::to_string(F_d) +
         R"(, "mode": "body"}},
    "dynamics": {"dt": 0.01, "mass": 0.1}, "run": {"transient": 0, "measure": 10})" + extra + "}";
}

// Signed distance of (x, y) to the nearest wall polyline (> 0: open side).
using fjt::wall_distance;

}  // namespace

TEST_CASE("constriction: the rows follow the polylines with no gap, the packing fills the open region at phi") {
  for (double taper : {0.0, 0.1}) {
    CAPTURE(taper);
    const Scene s = parse_scene_text(constriction_text(600, 0.1, taper), "constriction");
    const System sys = build_system(s);
    const Domain& d = sys.domain;
    REQUIRE(d.has_constriction);
    const Constriction& c = d.constriction;
    CHECK(c.depth == doctest::Approx(0.25 * d.Ly).scale(0));
    CHECK(c.xb - c.xa == doctest::Approx(0.3 * d.Lx).scale(0));
    // The open area: the box less the two bumps, 2 depth (L - taper).
    CHECK(d.open_area() == doctest::Approx(d.Lx * d.Ly - 2 * c.depth * (0.3 * d.Lx - taper * d.Lx)).scale(0));
    double gas = 0;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) gas += M_PI * sys.p.radius[i] * sys.p.radius[i];
    CHECK(gas / d.open_area() == doctest::Approx(0.95).epsilon(0.03).scale(0));
    // Each row: its bubbles on the polyline, neighbours (in arc order, the
    // order they were placed) at most 2 r apart.
    const std::size_t nf = sys.p.size() - sys.p.n_mobile;
    REQUIRE(nf % 2 == 0);
    std::vector<std::array<double, 3>> lo, hi;  // id, x, y
    for (std::size_t k = sys.p.n_mobile; k < sys.p.size(); ++k) {
      const std::uint32_t id = sys.p.id[k];
      (id < sys.p.n_mobile + nf / 2 ? lo : hi).push_back({double(id), sys.p.x[k], sys.p.y[k]});
      CHECK(std::abs(wall_distance(d, sys.p.x[k], sys.p.y[k])) < 1e-9);
    }
    REQUIRE(lo.size() == nf / 2);
    for (auto* row : {&lo, &hi}) {
      std::sort(row->begin(), row->end());  // by id: the order of placement along the polyline
      for (std::size_t k = 0; k < row->size(); ++k) {
        const auto& a = (*row)[k];
        const auto& b = (*row)[(k + 1) % row->size()];
        const double gap = std::hypot(d.wrap_dx(b[1] - a[1]), b[2] - a[2]);
        CHECK(gap <= 2.0 + 1e-9);
      }
    }
    // No mobile bubble starts inside a bump or within walls.radius of it.
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) CHECK(wall_distance(d, sys.p.x[i], sys.p.y[i]) > 0);
  }
}

TEST_CASE("constriction backstop: the hand-computed push at a ramp and a corner, and F = -dU/dr") {
  // A 100 x 40 channel narrowed to half over x in [30, 70] with tapers of
  // 10: depth 10, the bottom ramp from (30, 0) to (40, 10), normal
  // (-10, 10)/sqrt(200) into the channel.
  const Domain d = Domain(100, 40).with_constriction(30, 70, 10, 10, 0.5);
  const double kb = 10, r = 0.8;
  // A bubble 0.3 from the ramp's middle (35, 5), on the open side: pushed
  // by kb (r - 0.3)/r = 6.25 along the normal.
  const double nx = -1 / std::sqrt(2.0), ny = 1 / std::sqrt(2.0);
  double fx = 0, fy = 0;
  d.constriction_push(35 + 0.3 * nx, 5 + 0.3 * ny, r, kb, fx, fy);
  CHECK(fx == doctest::Approx(6.25 * nx).epsilon(1e-12).scale(0));
  CHECK(fy == doctest::Approx(6.25 * ny).epsilon(1e-12).scale(0));
  // 0.2 beyond the line (inside the bump): kb (r + 0.2)/r = 12.5, outward.
  fx = fy = 0;
  d.constriction_push(35 - 0.2 * nx, 5 - 0.2 * ny, r, kb, fx, fy);
  CHECK(fx == doctest::Approx(12.5 * nx).epsilon(1e-12).scale(0));
  CHECK(fy == doctest::Approx(12.5 * ny).epsilon(1e-12).scale(0));
  // 0.4 below the top wall's plateau (y = 40 - 10 = 30): pushed down by
  // kb (r - 0.4)/r = 5, nothing along x.
  fx = fy = 0;
  d.constriction_push(50, 30 - 0.4, r, kb, fx, fy);
  CHECK(fy == doctest::Approx(-5.0).epsilon(1e-12).scale(0));
  CHECK(fx == doctest::Approx(0.0).scale(1.0).epsilon(1e-12));
  // Far from every wall: exactly zero.
  fx = fy = 0;
  d.constriction_push(50, 20, r, kb, fx, fy);
  CHECK(fx == 0.0);
  CHECK(fy == 0.0);
  // U = kb (r - s)^2 / (2 r) for s < r: the force is its negative
  // gradient (central differences), at the ramp, the plateau, a convex
  // corner (30, 0) and across the periodic boundary of the flat part.
  auto U = [&](double x, double y) {
    double u = 0;
    for (int w = 0; w < 2; ++w) {
      const Domain::Nearest q = d.nearest_on_wall(x, w == 0 ? y : d.Ly - y);
      const double s = q.side >= 0 ? std::sqrt(q.d2) : -std::sqrt(q.d2);
      if (s < r) u += kb * (r - s) * (r - s) / (2 * r);
    }
    return u;
  };
  const double h = 1e-6;
  for (const auto& pt : std::vector<std::array<double, 2>>{{35.2, 5.1}, {50, 10.5}, {29.8, 0.5}, {40.3, 10.2}, {99.9, 0.4}, {0.2, 39.7}}) {
    CAPTURE(pt[0]);
    CAPTURE(pt[1]);
    fx = fy = 0;
    d.constriction_push(pt[0], pt[1], r, kb, fx, fy);
    const double gx = -(U(pt[0] + h, pt[1]) - U(pt[0] - h, pt[1])) / (2 * h);
    const double gy = -(U(pt[0], pt[1] + h) - U(pt[0], pt[1] - h)) / (2 * h);
    CHECK(fx == doctest::Approx(gx).epsilon(1e-6).scale(1.0));
    CHECK(fy == doctest::Approx(gy).epsilon(1e-6).scale(1.0));
    CHECK(std::hypot(fx, fy) > 0);
  }
}

TEST_CASE("constriction backstop: it is exactly 0 wherever near_constriction says so (the integrators skip it there)") {
  // The integrators add the push only for SIMD chunks with a bubble that
  // Domain::near_constriction flags; elsewhere it must add exactly 0 (a
  // force unchanged to the bit). Random points over the whole box, and
  // points packed about the bump's corners and flanks, sharp and tapered,
  // radii 0.5 to 1.5: every push that changes a force is flagged.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (double taper : {0.0, 10.0}) {
    CAPTURE(taper);
    const Domain d = Domain(100, 40).with_constriction(30, 70, taper, taper, 0.5);
    const double kb = 10;
    long flagged = 0, pushed = 0, n = 0;
    auto probe = [&](double x, double y, double r) {
      const double fx0 = 0.37, fy0 = -1.25;
      double fx = fx0, fy = fy0;
      d.constriction_push(x, y, r, kb, fx, fy);
      const bool changed = fx != fx0 || fy != fy0;
      const bool near = d.near_constriction(x, y, r);
      CAPTURE(x);
      CAPTURE(y);
      CAPTURE(r);
      if (changed) REQUIRE(near);
      CAPTURE(flagged);
      CAPTURE(pushed);
      flagged += near;
      pushed += changed;
      ++n;
    };
    for (int k = 0; k < 400000; ++k) probe(100 * u01(rng), 40 * u01(rng), 0.5 + u01(rng));
    // The bound is not vacuous: most of the box is clear, and pushes are a
    // real share of the flagged points.
    CHECK(flagged < n / 2);
    CHECK(pushed > flagged / 2);
    // About the corners (30, 0), (30 + taper, 10), (70 - taper, 10), (70, 0)
    // and their mirrors, within 2 of each, and along the flanks.
    for (const double cx : {30.0, 30.0 + taper, 70.0 - taper, 70.0})
      for (const double cy : {0.0, 10.0, 30.0, 40.0})
        for (int k = 0; k < 20000; ++k) probe(cx + 4 * (u01(rng) - 0.5), cy + 4 * (u01(rng) - 0.5), 0.5 + u01(rng));
    for (int k = 0; k < 50000; ++k) {
      const double t = u01(rng), y = 10 * t + 2 * (u01(rng) - 0.5);
      probe(30 + taper * t + 2 * (u01(rng) - 0.5), u01(rng) < 0.5 ? y : 40 - y, 0.5 + u01(rng));
    }
  }
  // A bubble a rounding error right of the sharp corner (30, 10), 0.3 above
  // the bump's top: the top is nearest (0.3 on the open side), so the push
  // is kb (r - 0.3)/r straight up, not the flank's (r + d)/r.
  const Domain sharp = Domain(100, 40).with_constriction(30, 70, 0, 0, 0.5);
  for (const double dx : {0.0, 1e-15, 1e-12, 1e-9}) {
    CAPTURE(dx);
    double fx = 0, fy = 0;
    sharp.constriction_push(30 + dx, 10.3, 0.8, 10, fx, fy);
    CHECK(fy == doctest::Approx(10 * 0.5 / 0.8).epsilon(1e-9).scale(0));
    CHECK(std::abs(fx) < 1e-6);
  }
}

TEST_CASE("constriction in a steady flow: the flux is the same through every section, nothing enters the walls") {
  // 400 bubbles driven by the body force at F_d = 0.3 (flowing), tapered
  // constriction to half the width, 300 tau transient (the pressure behind
  // the constriction builds over ~100 tau: after 50 tau the sections still
  // differ by 25 %), then 1000 tau measured. Mass conservation: the mean
  // flux through sections before, inside and after the constriction agree
  // within 2 %: the time means differ by (change of the area between two
  // sections) / T plus sampling noise, measured at under 1 %. No mobile
  // centre crosses a wall's polyline (the backstop); the fixed bubbles
  // take the drive applied (2 %).
  Scene s = parse_scene_text(constriction_text(400, 0.3, 0.1,
                                               R"(, "analysis": {"flux": {"x_prime": [0.05, 0.25, 0.3333, 0.4444, 0.5556, 0.7, 0.9], "half_width": 0.02}})"),
                             "constriction");
  s.run.transient = 300;
  s.run.measure = 1000;
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  AnalysisContext ctx{sys.domain.Lx, sys.domain.Ly, sys.ff.params().H, s.dynamics.dt, 10, s.run.transient};
  auto an = build_analyses(s.analysis, ctx);
  double closest = 1e300, wall = 0, drive = 0;
  long n = 0;
  const long steps = s.total_steps(), first = std::lround(s.run.transient / s.dynamics.dt) + 1;
  for (long k = 1; k <= steps; ++k) {
    const bool sample = k % 10 == 0;
    const StepResult r = pr.integrator->step(sys, sample);
    REQUIRE_FALSE(r.bad);
    if (!sample) continue;
    for (std::size_t i = 0; i < sys.p.n_mobile; ++i) closest = std::min(closest, wall_distance(sys.domain, sys.p.x[i], sys.p.y[i]));
    if (k < first) continue;
    for (auto& a : an) a->sample(k, double(k) * s.dynamics.dt, sys, nullptr);
    wall += sys.boundary_sample().wall_fx;
    drive += sys.drive_sample().force;
    ++n;
  }
  CHECK(closest > 0);
  CHECK(std::abs(wall - drive) < 0.02 * std::abs(drive));
  const std::string path = (std::filesystem::temp_directory_path() / ("foamjam_constriction_" + std::to_string(getpid()) + ".h5")).string();
  {
    H5mdWriter w(path, true, sys.domain.label(), sys.p, "{}");
    for (const auto& a : an) a->write(w);
    w.finish("complete");
  }
  const auto m = h5_read_doubles(path, "/analysis/flux/mean");
  std::filesystem::remove(path);
  REQUIRE(m.size() == 7);
  const double lo = *std::min_element(m.begin(), m.end()), hi = *std::max_element(m.begin(), m.end());
  CAPTURE(lo);
  CAPTURE(hi);
  CHECK(lo > 0);
  CHECK(hi - lo < 0.02 * lo);
}

TEST_CASE("constriction: 1 and 2 threads give the same bits") {
  const Scene s = parse_scene_text(constriction_text(500, 0.3, 0.05), "constriction");
  CHECK(fjt::hash_after_steps(s, 1, 400) == fjt::hash_after_steps(s, 2, 400));
}

TEST_CASE("constriction: bad geometry is refused with the field named") {
  CHECK(err(constriction_text(400, 0.1, 0.1)) == "accepted");
  // The constriction object replaced by `c`.
  auto with = [](const std::string& c) {
    std::string t = constriction_text(400, 0.1, 0.1);
    const std::size_t a = t.find(R"("domain": {)"), b = t.find('}', a);
    return t.replace(a, b + 1 - a, R"("domain": {"kind": "constriction", )" + c.substr(1));
  };
  // Wider than the channel, too narrow for a bubble, tapers longer than
  // the constriction, out of the periodic length.
  CHECK(err(with(R"({"width_ratio": 1.2})")).find("domain.width_ratio: got 1.2") != std::string::npos);
  CHECK(err(with(R"({"width_ratio": 0.05})")).find("domain.width_ratio: got 0.05") != std::string::npos);
  CHECK(err(with(R"({"length": 0.3, "taper": 0.2})")).find("domain.taper: got 0.2") != std::string::npos);
  CHECK(err(with(R"({"x": 0.9, "length": 0.3})")).find("must lie inside the periodic length") != std::string::npos);
  CHECK(err(with(R"({"radius": 3})")).find("domain.radius: got 3; applies only when domain.kind is \"obstacle\"") != std::string::npos);
  CHECK(err(constriction_text(400, 0.1, 0.1, R"(, "walls": false)")).find("walls: got false; a constriction is a shape of the walls") != std::string::npos);
  CHECK(err(R"({"constriction": {}})").find("constriction: got {}; the domain is one section now") != std::string::npos);
  CHECK(err(constriction_text(400, 0.1, 0.1, R"(, "analysis": {"stress": {}})")).find("analysis.stress") != std::string::npos);
  CHECK(err(R"({"box": {"Lx": 20, "Ly": 10}, "bubbles": {"x": [5], "y": [5], "radius": [1]}, "domain": {"kind": "constriction"}})")
            .find("domain.kind: got \"constriction\" with box + bubbles") != std::string::npos);
}

TEST_CASE("plane Couette, Newtonian limit: a row the walls slide past viscously; stress = b (U/2) N / Lx, linear in U") {
  // Worked by hand: one row of 21 mobile bubbles (R = 1, Lx = 20) midway
  // between the engine's wall rows (r = 0.1, 100 per row) of a gap Ly =
  // 1.8, repulsion and contact viscosity only, relaxed by FIRE. The row is
  // a stiff chain (each bubble overlaps two neighbours per side) held
  // straight by the walls (the soft rows alone: its discs cross both rows'
  // lines by design, where a backstop would push them). It is incommensurate with them, so the walls'
  // elastic x-forces on it cancel at every sliding phase (their sum over
  // the pairs has only Fourier modes of lcm(100, 21) = 2100 per Lx) and the
  // number N of overlapping pairs across each wall stays constant. By
  // symmetry the row stays at rest and each wall slides past it at U/2: the
  // force on a wall row is the viscous b (U/2) N, its shear stress b U N /
  // (2 Lx), Newtonian (linear in U, no yield stress). N is the time mean
  // over the measured window of the overlapping pairs (observable
  // `contacts`) less those within the row, which stay as the relaxed
  // packing has them (two per bubble); the observable counts listed pairs,
  // which hold a mobile bubble. The elastic forces' remainder and the
  // chain's small motion leave 0.07-0.14 % (measured); tolerance 0.5 %.
  // (With sparser wall rows, r = 0.25 and 40 per row, the walls'
  // corrugation pins the chain a little: +1.6-3.4 %, more at smaller U, a
  // small yield stress. The dense rows make the walls smooth.)
  std::vector<fjt::B> bs;
  const double Lx = 20, Ly = 1.8;
  for (int i = 0; i < 21; ++i) bs.push_back({(i + 0.3) * Lx / 21, 0.5 * Ly, 1.0});
  double stress[2];
  for (int u = 0; u < 2; ++u) {
    const double U = u ? 0.02 : 0.01;
    Scene s = fjt::scene_of(Lx, Ly, bs, R"({"repulsion": {}, "viscous": {"b": 1}})",
                            R"("domain": {"kind": "couette", "speed": )" + std::to_string(U) +
                                R"(}, "walls": {"radius": 0.1, "backstop": false}, "prepare": {"minimize": true}, "dynamics": {"dt": 0.002, "mass": 0.1},
                                "run": {"transient": 2, "measure": 200}, "output": {"observables_every": 10})");
    Prepared pr = prepare_scene(s);
    const auto& p = pr.sys.p;
    long N[2] = {0, 0}, in_row = 0;  // pairs across the bottom and the top wall; within the row
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (i < p.n_mobile) CHECK(std::abs(p.y[i] - 0.5 * Ly) < 1e-3);  // the row is straight
      for (std::size_t j = i + 1; j < p.size(); ++j) {
        const double dx = pr.sys.domain.wrap_dx(p.x[i] - p.x[j]), dy = p.y[i] - p.y[j];
        if (!(std::sqrt(dx * dx + dy * dy) < p.radius[i] + p.radius[j])) continue;
        if (i < p.n_mobile && j < p.n_mobile) ++in_row;
        else if (i < p.n_mobile) ++N[p.y[j] > 0.5 * Ly];
      }
    }
    CHECK(in_row == 42);  // first and second neighbours (spacing 0.95 and 1.90 < 2)
    REQUIRE(N[0] > 0);
    CHECK(N[0] == N[1]);
    RunOptions opt;
    opt.output = (std::filesystem::temp_directory_path() /
                  ("foamjam_couette_row_" + std::to_string(getpid()) + ".h5")).string();
    opt.overwrite = true;
    const ShearBalance b = run_scene(s, opt).shear;
    const auto t = h5_read_doubles(opt.output, "/observables/contacts/time");
    const auto c = h5_read_doubles(opt.output, "/observables/contacts/value");
    std::filesystem::remove(opt.output);
    double sum = 0;
    long n = 0;
    for (std::size_t k = 0; k < t.size(); ++k)
      if (t[k] > 2) { sum += c[k]; ++n; }
    const double N_wall = 0.5 * (sum / double(n) - double(in_row));
    const double predicted = 1.0 * 0.5 * U * N_wall / Lx;
    CAPTURE(U);
    CAPTURE(N[0]);
    CAPTURE(b.stress_top);
    CAPTURE(b.stress_bottom);
    CHECK(std::abs(N_wall - double(N[0])) < 0.05 * double(N[0]));
    CHECK(std::abs(b.stress - predicted) < 0.005 * predicted);
    CHECK(std::abs(b.stress_top - b.stress_bottom) < 0.005 * b.stress);
    stress[u] = b.stress;
  }
  CHECK(std::abs(stress[1] / stress[0] - 2.0) < 0.01);  // Newtonian: no yield stress
}

// ---- Bidisperse packings and their jamming point ----

namespace {

std::string bidisperse_text(double phi, std::uint64_t seed) {
  return R"({"seed": )" + std::to_string(seed) + R"(, "domain": {"kind": "periodic_box"},
    "geometry": {"N": 400, "phi": )" + std::to_string(phi) + R"(, "aspect": 1, "radii": "bidisperse"},
    "forces": {"repulsion": {}, "viscous": {}},
    "dynamics": {"integrator": "crank_nicolson_pc", "dt": 0.01, "mass": 0.1},
    "run": {"transient": 0, "measure": 0.01}, "output": {"frames_every": 1, "observables_every": 1},
    "analysis": {"stress": {"every": 1}}})";
}

}  // namespace

TEST_CASE("bidisperse radii: the 50:50 mix of ratio 1.4 with mean radius 1, and phi over the box") {
  Scene s = parse_scene_text(bidisperse_text(0.85, 1), "bidisperse");
  System sys = build_system(s);
  const double rs = 1.0 / (0.5 + 0.5 * 1.4);
  long small = 0, large = 0;
  double area = 0, sum = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
    const double r = sys.p.radius[i];
    small += r == rs;
    large += r == 1.4 * rs;
    sum += r;
    area += M_PI * r * r;
  }
  CHECK(small == 200);
  CHECK(large == 200);
  CHECK(sum / 400 == doctest::Approx(1.0).epsilon(1e-12).scale(0));
  CHECK(area / (sys.domain.Lx * sys.domain.Ly) == doctest::Approx(0.85).epsilon(1e-12).scale(0));
  // Not ordered by radius on the lattice: both kinds among the first 40 sites.
  long first_small = 0;
  for (std::size_t i = 0; i < 40; ++i) first_small += sys.p.radius[i] == rs;
  CHECK(first_small > 5);
  CHECK(first_small < 35);
}

TEST_CASE("jamming point of bidisperse harmonic discs (50:50, ratio 1.4): phi_c within 0.01 of 0.84") {
  // O'Hern, Silbert, Liu & Nagel, PRE 68, 011306 (2003): phi_c ~ 0.84 for
  // this mix in 2D. FIRE-relaxed packings of 400 bubbles in a periodic box
  // at phi = 0.85 ... 0.89, where harmonic repulsion gives a pressure
  // linear in phi - phi_c; the line fitted per seed crosses zero at that
  // seed's phi_c. The tolerance 0.01 covers the finite-size shift and the
  // seed spread at N = 400 (O'Hern et al.'s width ~0.005 per packing
  // here; 0.8399-0.8435 over these four seeds, mean 0.8421).
  const double phis[] = {0.85, 0.86, 0.87, 0.88, 0.89};
  double mean_phi_c = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (double phi : phis) {
      Scene s = parse_scene_text(bidisperse_text(phi, seed), "bidisperse");
      RunOptions opt;
      opt.output = (std::filesystem::temp_directory_path() /
                    ("foamjam_bidisperse_" + std::to_string(getpid()) + ".h5")).string();
      opt.overwrite = true;
      run_scene(s, opt);
      const double P = std::stod(h5_read_attr(opt.output, "/analysis/stress", "pressure"));
      std::filesystem::remove(opt.output);
      REQUIRE(P > 0);  // all above phi_c
      sx += phi; sy += P; sxx += phi * phi; sxy += phi * P;
    }
    const double n = 5, a = (n * sxy - sx * sy) / (n * sxx - sx * sx), b = (sy - a * sx) / n;
    const double phi_c = -b / a;
    CAPTURE(seed);
    CAPTURE(phi_c);
    CHECK(phi_c > 0.80);
    CHECK(phi_c < 0.85);
    mean_phi_c += phi_c / 4;
  }
  CAPTURE(mean_phi_c);
  CHECK(std::abs(mean_phi_c - 0.84) < 0.01);
}

TEST_CASE("contact number of bidisperse packings: Z of the non-rattlers approaches 4 from above at phi_c") {
  // The same FIRE-relaxed packings (seed 1, whose phi_c is 0.840-0.844):
  // below phi_c no overlap survives the minimiser beyond its tolerance, so
  // every bubble is a rattler and Z of the non-rattlers is 0; above, a
  // jammed packing is at least isostatic, N_c >= 2 (N' - 1) + 1 for N'
  // non-rattlers in a periodic box, so Z >= 4 - 2/N', and Z grows with
  // phi - phi_c (as its square root: O'Hern et al., PRE 68, 011306).
  const ContactNumberSpec spec;
  auto count = [&](double phi) {
    Scene s = parse_scene_text(bidisperse_text(phi, 1), "bidisperse");
    const Prepared pr = prepare_scene(s);
    return count_contacts(pr.sys, spec.min_overlap);
  };
  const ContactCount below = count(0.82);
  CAPTURE(below.Z);
  CHECK(below.Z_nonrattler == 0.0);
  CHECK(below.rattlers == 400);
  double last = 0;
  for (double phi : {0.85, 0.87, 0.89}) {
    const ContactCount c = count(phi);
    CAPTURE(phi);
    CAPTURE(c.Z_nonrattler);
    CAPTURE(c.rattlers);
    CHECK(c.Z_nonrattler >= 4.0 - 2.0 / double(c.non_rattlers));
    CHECK(c.Z_nonrattler > last);
    CHECK(c.rattlers < 60);  // a few per cent near phi_c, fewer above
    if (phi == 0.85) CHECK(c.Z_nonrattler < 4.6);
    last = c.Z_nonrattler;
  }
}

// ---- A periodic array of obstacles ----

namespace {

std::string array_text(long N, double R, double y, double F_d, const std::string& extra = "") {
  return R"({"seed": 2, "geometry": {"N": )" + std::to_string(N) + R"(, "phi": 0.9, "aspect": 1.5, "w": 0.75},
    "domain": {"kind": "obstacle_array", "x": 0.5, "y": )" + std::to_string(y) + R"(, "radius": )" + std::to_string(R) + R"(},
    "forces": {"repulsion": {}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": )" + std::to_string(F_d) +
         R"(, "mode": "body"}},
    "dynamics": {"dt": 0.01, "mass": 0.1}, "run": {"transient": 0, "measure": 10})" + extra + "}";
}

}  // namespace

TEST_CASE("obstacle array: periodic in x and y around one obstacle, labelled so, 1 and 2 threads the same bits") {
  const Scene s = parse_scene_text(array_text(300, 3.0, 0.5, 0.1), "array");
  CHECK_FALSE(s.walls.on);
  const System sys = build_system(s);
  CHECK(sys.domain.periodic_y);
  CHECK(sys.domain.has_obstacle);
  // Its only fixed bubbles are the ring's: ceil(pi R / r) of them.
  CHECK(sys.p.size() - sys.p.n_mobile == std::size_t(std::ceil(M_PI * 3.0)));
  for (std::size_t i = sys.p.n_mobile; i < sys.p.size(); ++i) CHECK(sys.domain.on_obstacle(sys.p.x[i], sys.p.y[i]));
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) CHECK(sys.domain.obstacle_distance(sys.p.x[i], sys.p.y[i]) > 3.0);
  // The box is sized so that its open area, the box less the obstacle's
  // disc, holds N bubbles of the distribution's <R^2> at phi.
  CHECK(sys.domain.open_area() == doctest::Approx(sys.domain.Lx * sys.domain.Ly - M_PI * 9.0).epsilon(1e-14).scale(0));
  CHECK(M_PI * 300 * s.geometry.mean_R2() / sys.domain.open_area() == doctest::Approx(0.9).epsilon(1e-12).scale(0));
  const BoxLabel b = sys.domain.label();
  CHECK(b.periodic_y);
  CHECK(b.walls.find("periodic in x and y") != std::string::npos);
  CHECK(b.walls.find("an obstacle") != std::string::npos);
  CHECK(fjt::hash_after_steps(s, 1, 300) == fjt::hash_after_steps(s, 2, 300));
}

TEST_CASE("obstacle array: with no walls the obstacle takes the whole drive") {
  // In a steady flow the momentum the body force puts in leaves only
  // through the fixed bubbles; here they are the obstacle's, so its mean
  // drag is the drive applied (in a channel the walls take a share). The
  // momentum still changing over the window, m dP/dt, is below 1 % of the
  // drive here; 2 % holds it with the window's noise.
  Scene s = parse_scene_text(array_text(300, 3.0, 0.5, 0.1), "array");
  Prepared pr = prepare_scene(s);
  System& sys = pr.sys;
  double drag = 0, drive = 0;
  long n = 0;
  for (long k = 1; k <= 20000; ++k) {
    const bool sample = k % 10 == 0;
    REQUIRE_FALSE(pr.integrator->step(sys, sample).bad);
    if (!sample || k <= 5000) continue;
    drag += sys.boundary_sample().obstacle_fx;
    drive += sys.drive_sample().force;
    ++n;
  }
  drag /= double(n);
  drive /= double(n);
  CAPTURE(drag);
  CAPTURE(drive);
  CHECK(drive > 0);
  CHECK(std::abs(drag - drive) < 0.02 * drive);
}

TEST_CASE("obstacle array: what it cannot have is refused with the field named") {
  CHECK(err(array_text(300, 3.0, 0.5, 0.1)) == "accepted");
  // Its image across y would meet the same bubbles: two largest radii
  // (2 x 1.75) of clearance from each y-edge.
  CHECK(err(array_text(300, 3.0, 0.25, 0.1)).find("the obstacle and its image across y must stay apart") != std::string::npos);
  CHECK(err(array_text(300, 3.0, 0.5, 0.1, R"(, "walls": {})")).find("walls: got {}; domain.kind \"obstacle_array\" has no walls") !=
        std::string::npos);
  CHECK(err(array_text(300, 3.0, 0.5, 0.1, R"(, "analysis": {"centreline": {}})")).find("analysis.centreline") != std::string::npos);
  CHECK(err(R"({"domain": {"kind": "obstacle_array", "width_ratio": 0.5}})").find("applies only when domain.kind is \"constriction\"") !=
        std::string::npos);
}
