// Hard cases stay numerically stable (issue 6): strong attraction with the
// hard cutoff and its energy balance, strong drive, compression beyond
// phi = 1, coincident bubbles, polydispersity near its limit, one bubble
// much larger than the rest, a long run that keeps every bubble and wall,
// and drives just below and above F_d^u with a jam and a restart. Each
// asserts a finite state, no escaped bubble and bounded energy, plus the
// physics check of the case.
#include <doctest/doctest.h>

#include <cmath>
#include <set>
#include <string>

#include "foamjam/core/error.hpp"
#include "foamjam/sim/run.hpp"
#include "foamjam/sim/unjam.hpp"
#include "helpers.hpp"

using namespace foamjam;
using fjt::B;

namespace {

Scene small(const std::string& forces, const std::string& extra = "") {
  return parse_scene_text(R"({"seed": 5, "geometry": {"N": 300, "phi": 0.95, "aspect": 3, "w": 0.75}, "forces": )" + forces +
                              (extra.empty() ? "" : ", " + extra) + "}",
                          "hard case");
}

struct Health {
  bool finite = true, contained = true;
  double max_energy = 0;
};

// Steps and watches the state itself, independently of the integrator's
// own checks: after every step, every mobile bubble's position and
// velocity finite and 0 < y < Ly; the total energy (kinetic + elastic +
// attractive) at each sample. A step the integrator calls bad also fails.
Health run_steps(Prepared& pr, long steps, long every = 10) {
  Health h;
  const auto& p = pr.sys.p;
  for (long k = 1; k <= steps; ++k) {
    const bool sample = k % every == 0;
    StepResult r = pr.integrator->step(pr.sys, sample);
    for (std::size_t i = 0; i < p.n_mobile; ++i) {
      h.finite &= std::isfinite(p.x[i]) && std::isfinite(p.y[i]) && std::isfinite(p.vx[i]) && std::isfinite(p.vy[i]);
      h.contained &= p.y[i] > 0 && p.y[i] < pr.sys.domain.Ly;
    }
    INFO("step " << k << ": " << r.error);
    CHECK_FALSE(r.bad);
    if (r.bad || !h.finite || !h.contained) return h;
    if (sample) h.max_energy = std::max(h.max_energy, pr.sys.kinetic_energy() + r.pair.elastic + r.pair.attractive);
  }
  return h;
}

// A prepared packing is at rest and in force balance: the conservative
// forces on the mobile bubbles, recomputed here, are below the
// minimiser's bound (max |F| dt_max < tolerance, dt_max = 0.2, on the
// force before its last move) plus what that last move (< tolerance) can
// add: ~K tolerance with K ~ 10 (a bubble's summed contact stiffness).
void check_relaxed(Prepared& pr, double tolerance) {
  const unsigned cons = pr.sys.ff.params().mask & kConservativeTerms;
  pr.sys.compute_forces_masked(cons, false, false);
  double fmax = 0;
  for (std::size_t i = 0; i < pr.sys.p.n_mobile; ++i)
    fmax = std::max(fmax, std::hypot(pr.sys.p.fx[i], pr.sys.p.fy[i]));
  CHECK(fmax < tolerance / 0.2 + 10 * tolerance);
  pr.sys.compute_forces(false);  // back to the integrator's precondition
}

void check_healthy(const Health& h, double energy_bound) {
  CHECK(h.finite);
  CHECK(h.contained);
  CHECK(h.max_energy < energy_bound);
}

// Residual of the energy balance over `steps`: d/dt (K + U) = P_drive - D,
// U = elastic + (attractive - well) the potential, continuous across the
// hard cutoff (the force jumps there, the potential does not: terms.hpp),
// trapezoidal rule on every step. Relative to the drive's work.
double energy_residual(const Scene& s, long steps) {
  Prepared pr = prepare_scene(s);
  auto total = [&](const PairSums& ps) { return pr.sys.kinetic_energy() + ps.elastic + ps.attractive - ps.well; };
  auto power = [&](const PairSums& ps) { return pr.sys.ff.drive_power(pr.sys.p, pr.sys.domain) - ps.dissipation; };
  PairSums ps = pr.sys.compute_forces(true);
  const double e0 = total(ps);
  double p_prev = power(ps), work = 0, drive_work = 0, d_prev = pr.sys.ff.drive_power(pr.sys.p, pr.sys.domain);
  const double dt = s.dynamics.dt;
  for (long k = 0; k < steps; ++k) {
    StepResult r = pr.integrator->step(pr.sys, true);
    REQUIRE_FALSE(r.bad);
    const double p = power(r.pair), d = pr.sys.ff.drive_power(pr.sys.p, pr.sys.domain);
    work += 0.5 * dt * (p + p_prev);
    drive_work += 0.5 * dt * (std::abs(d) + std::abs(d_prev));
    p_prev = p;
    d_prev = d;
    ps = r.pair;
  }
  const double de = total(ps) - e0;
  INFO("energy change " << de << ", integrated power " << work << ", drive work " << drive_work);
  REQUIRE(drive_work > 0);
  return std::abs(de - work) / drive_work;
}

}  // namespace

TEST_CASE("strong attraction (alpha = 5, hard cutoff): energy balance to the integrator's accuracy") {
  // Pairs cross the cutoff every step; the balance K + U against the
  // drive's work minus the viscous dissipation closes up to the time
  // discretisation, which must shrink with dt. The walls' backstop is off:
  // its potential is not in the energies (K + U are the pair terms').
  const std::string forces = R"({"repulsion": {}, "attraction": {"alpha": 5.0}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 2.0}})";
  Scene a = small(forces, R"("dynamics": {"dt": 0.01}, "walls": {"backstop": false})");
  Scene b = small(forces, R"("dynamics": {"dt": 0.0025}, "walls": {"backstop": false})");
  const double ra = energy_residual(a, 1000), rb = energy_residual(b, 4000);  // 10 tau each
  INFO("residual/drive work: dt 0.01 " << ra << ", dt 0.0025 " << rb);
  CHECK(ra < 0.02);
  CHECK(rb < ra);
  CHECK(rb < 0.005);
}

TEST_CASE("strong drive far above F_d^u: large overlaps and contact changes stay finite and dt-consistent") {
  // F_d = 4 is ~60 F_d^u for this channel: inlet bubbles overlap by a large
  // fraction of their size. Health over 10 tau, and positions after 1 tau
  // agree between dt = 0.005 and 0.0025 (before chaos separates them).
  const std::string forces = R"({"repulsion": {}, "attraction": {"alpha": 1.0}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 4.0}})";
  std::vector<std::vector<double>> pos;
  double max_overlap = 0;
  long changes = 0;
  for (double dt : {0.005, 0.0025}) {
    Prepared pr = prepare_scene(small(forces, R"("dynamics": {"dt": )" + std::to_string(dt) + "}"));
    check_healthy(run_steps(pr, std::lround(1.0 / dt)), 1e5);
    std::vector<double> v(2 * pr.sys.p.size());
    for (std::size_t k = 0; k < pr.sys.p.size(); ++k) { v[2 * pr.sys.p.id[k]] = pr.sys.p.x[k]; v[2 * pr.sys.p.id[k] + 1] = pr.sys.p.y[k]; }
    pos.push_back(v);
    if (dt == 0.005) {  // keep going: 9 more tau, counting contact changes between steps
      std::set<std::uint64_t> prev, now;
      for (long k = 0; k < 1800; ++k) {
        REQUIRE_FALSE(pr.integrator->step(pr.sys, false).bad);
        now.clear();
        pr.sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double delta, double Rs) {
          if (delta > 0) now.insert((std::uint64_t(std::min(pr.sys.p.id[i], pr.sys.p.id[j])) << 32) | std::max(pr.sys.p.id[i], pr.sys.p.id[j]));
          max_overlap = std::max(max_overlap, delta / Rs);
        });
        if (k > 0) for (auto c : now) changes += !prev.count(c);
        prev.swap(now);
      }
      std::string what;
      CHECK(pr.sys.find_bad_bubble(100, what) == -1);
    }
  }
  double rms = 0;
  for (std::size_t k = 0; k < pos[0].size(); k += 2) {
    double dx = pos[0][k] - pos[1][k];
    const double dy = pos[0][k + 1] - pos[1][k + 1];
    rms += dx * dx + dy * dy;
  }
  rms = std::sqrt(rms / double(pos[0].size() / 2));
  INFO("max overlap delta/Rs " << max_overlap << ", contacts formed per step " << double(changes) / 1800 << ", RMS(dt vs dt/2) " << rms);
  CHECK(max_overlap > 0.2);
  // In this model a strong inlet drive compresses the foam against the
  // rough walls rather than fluidising it: overlaps grow (checked above),
  // while contacts still keep changing (~0.08 formed per step measured).
  CHECK(changes > 50);
  CHECK(rms < 0.01);
}

TEST_CASE("compression: phi = 1.05 and 1.2 prepare and run") {
  for (const char* phi : {"1.05", "1.2"}) {
    Scene s = parse_scene_text(std::string(R"({"seed": 4, "geometry": {"N": 300, "phi": )") + phi +
                                   R"(, "aspect": 3}, "forces": {"repulsion": {}, "attraction": {}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 1.0}}, "dynamics": {"dt": 0.005}})",
                               "compressed");
    Prepared pr = prepare_scene(s);
    check_relaxed(pr, s.prepare.tolerance);
    check_healthy(run_steps(pr, 1000), 1e5);
  }
}

TEST_CASE("coincident and heavily overlapping bubbles separate along a defined direction") {
  // Two pairs of exactly coincident bubbles and one 90 % overlap, inside a
  // walled box; the minimiser is off, so the integrator meets d = 0 itself.
  std::vector<B> bs = {{10, 5, 1}, {10, 5, 1}, {14, 5, 1.2}, {14, 5, 0.8}, {18, 5, 1}, {18.2, 5, 1}};
  for (int k = 0; k < 15; ++k) { bs.push_back({1.0 + 2 * k, 0.5, 1, 0, 0, true}); bs.push_back({1.0 + 2 * k, 9.5, 1, 0, 0, true}); }
  Scene s = fjt::scene_of(30, 10, bs, R"({"repulsion": {}, "viscous": {}})", R"("dynamics": {"dt": 0.005, "mass": 0.1})");
  Prepared pr = prepare_scene(s);
  check_healthy(run_steps(pr, 2000), 1e3);
  // Every pair has come apart to at most a small overlap.
  double worst = 0;
  pr.sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double delta, double Rs) {
    if (i < pr.sys.p.n_mobile && j < pr.sys.p.n_mobile) worst = std::max(worst, delta / Rs);
  });
  CHECK(worst < 0.05);
}

TEST_CASE("polydispersity near its limit (w = 0.98, radii down to 0.02 <R>) and one bubble 6x the mean") {
  SUBCASE("w = 0.98") {
    Scene s = parse_scene_text(R"({"seed": 9, "geometry": {"N": 300, "phi": 0.95, "aspect": 3, "w": 0.98},
        "forces": {"repulsion": {}, "attraction": {}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.8}},
        "dynamics": {"dt": 0.002, "mass": 0.1}})", "polydisperse");
    Prepared pr = prepare_scene(s);
    double rmin = 1e9;
    for (double r : pr.sys.p.radius) rmin = std::min(rmin, r);
    CHECK(rmin < 0.2);  // the tail of the distribution is there
    check_healthy(run_steps(pr, 2500), 1e5);
  }
  SUBCASE("a bubble of radius 6 among unit bubbles") {
    std::vector<B> bs;
    const double Lx = 40, Ly = 22;
    for (int k = 0; k < 20; ++k) { bs.push_back({1.0 + 2 * k, 0.5, 1, 0, 0, true}); bs.push_back({1.0 + 2 * k, Ly - 0.5, 1, 0, 0, true}); }
    bs.push_back({20, 11, 6});
    for (int ix = 0; ix < 20; ++ix)
      for (int iy = 0; iy < 10; ++iy) {
        const double x = 1.0 + 2 * ix + (iy % 2), y = 2.4 + 1.8 * iy;
        if (std::hypot(x - 20, y - 11) > 6.8) bs.push_back({x, y, 1});
      }
    Scene s = fjt::scene_of(Lx, Ly, bs, R"({"repulsion": {}, "attraction": {}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.5, "H": 8}})",
                            R"("dynamics": {"dt": 0.005, "mass": 0.1}, "prepare": {"minimize": true})");
    Prepared pr = prepare_scene(s);
    check_healthy(run_steps(pr, 2000), 1e5);
  }
}

TEST_CASE("a long run keeps every bubble and wall: 20000 steps of the small paper channel") {
  Scene s = load_scene_file(FOAMJAM_TEST_DIR "/scenes/small.json");
  Prepared pr = prepare_scene(s);
  const std::size_t n = pr.sys.p.size(), nm = pr.sys.p.n_mobile;
  std::vector<double> wx(n), wy(n);
  for (std::size_t k = nm; k < n; ++k) { wx[pr.sys.p.id[k]] = pr.sys.p.x[k]; wy[pr.sys.p.id[k]] = pr.sys.p.y[k]; }
  check_healthy(run_steps(pr, 20000, 100), 1e4);
  CHECK(pr.sys.p.size() == n);
  CHECK(pr.sys.p.n_mobile == nm);
  std::vector<int> seen(n, 0);
  for (std::size_t k = 0; k < n; ++k) ++seen[pr.sys.p.id[k]];
  CHECK(std::count(seen.begin(), seen.end(), 1) == long(n));  // every id exactly once
  for (std::size_t k = nm; k < n; ++k) {  // walls did not move by a single bit
    CHECK(pr.sys.p.x[k] == wx[pr.sys.p.id[k]]);
    CHECK(pr.sys.p.y[k] == wy[pr.sys.p.id[k]]);
  }
}

TEST_CASE("near F_d^u: below it jams, above it flows, and a jammed packing restarts when the drive rises") {
  Scene s = small(R"({"repulsion": {}, "attraction": {"alpha": 1.0}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.05}})",
                  R"("run": {"transient": 0, "measure": 60})");
  const UnjamResult u = find_unjamming_force(s, 0.05);
  REQUIRE(u.bracketed);
  INFO("F_d^u in [" << u.lo << ", " << u.hi << "]");
  // Just below: the probe at lo jammed; run it again here and check it
  // comes to rest healthy. Just above: flows for the whole window.
  Scene below = s, above = s;
  below.drive.F_d = u.lo;
  above.drive.F_d = u.hi;
  // Mean v_x of the mobile bubbles averaged over the last 20 tau (the
  // detector's window).
  auto window_mean = [](Prepared& pr, long steps) {
    double acc = 0;
    long n = 0;
    const long start = steps - 2000;
    for (long k = 0; k < steps; ++k) {
      REQUIRE_FALSE(pr.integrator->step(pr.sys, false).bad);
      if (k < start || k % 10) continue;
      double m = 0;
      for (std::size_t i = 0; i < pr.sys.p.n_mobile; ++i) m += pr.sys.p.vx[i];
      acc += m / double(pr.sys.p.n_mobile);
      ++n;
    }
    return acc / double(n);
  };
  Prepared pb = prepare_scene(below);
  const double vb = window_mean(pb, 6000);
  Prepared pa = prepare_scene(above);
  const double va = window_mean(pa, 6000);
  std::string what;
  CHECK(pb.sys.find_bad_bubble(100, what) == -1);
  CHECK(pa.sys.find_bad_bubble(100, what) == -1);
  INFO("mean v_x over t = 40..60: below " << vb << ", above " << va);
  CHECK(vb < 2.5e-3);  // the jam threshold of the detector
  CHECK(va > 2.5e-3);
  // Restart: the jammed packing driven at twice F_d^u flows again.
  pb.sys.ff.params().F_p *= 2.0 * u.hi / u.lo;
  check_healthy(run_steps(pb, 3000), 1e4);
  double vr = 0;
  for (std::size_t i = 0; i < pb.sys.p.n_mobile; ++i) vr += pb.sys.p.vx[i];
  vr /= double(pb.sys.p.n_mobile);
  CHECK(vr > 2.5e-3);
}
