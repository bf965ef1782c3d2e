// Force terms: hand-computed pairs, Newton's third law to the bit, force =
// -dE/dr by central differences, momentum balance of the viscous terms,
// periodic wrap, and the fast loop against an O(N^2) reference.
#include <doctest/doctest.h>
#include <omp.h>

#include <array>
#include <functional>
#include <cstring>
#include <set>

#include "foamjam/core/rng.hpp"
#include "foamjam/integrators/integrator.hpp"
#include "foamjam/model/prepare.hpp"
#include "helpers.hpp"

using namespace foamjam;
using fjt::B;

namespace {

System two(const B& a, const B& b, const std::string& forces, double Lx = 40, double Ly = 20) {
  Scene s = fjt::scene_of(Lx, Ly, {a, b}, forces);
  System sys = build_system(s);
  set_drive_from_count(sys, s);
  sys.compute_forces(false);
  return sys;
}

bool bit_equal(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST_CASE("repulsion: hand-computed pair and exact third law") {
  // R = 1 and 1.5 at distance 2.2 along x: delta = 0.3, k_r = 1/2.5.
  System sys = two({10, 10, 1.0}, {12.2, 10, 1.5}, R"({"repulsion": {"F0": 1}})");
  auto f = fjt::forces_by_id(sys);
  const double expect = (1.0 / 2.5) * 0.3;  // pushes bubble 0 in -x
  CHECK(f[0][0] == doctest::Approx(-expect).epsilon(1e-14).scale(0));
  CHECK(f[0][1] == 0.0);
  CHECK(bit_equal(f[1][0], -f[0][0]));
  // F0 scales it linearly.
  System s2 = two({10, 10, 1.0}, {12.2, 10, 1.5}, R"({"repulsion": {"F0": 3}})");
  CHECK(fjt::forces_by_id(s2)[0][0] == doctest::Approx(-3 * expect).epsilon(1e-14).scale(0));
  // No overlap, no force.
  System s3 = two({10, 10, 1.0}, {12.6, 10, 1.5}, R"({"repulsion": {}})");
  CHECK(fjt::forces_by_id(s3)[0][0] == 0.0);
}

TEST_CASE("attraction: hard cutoff band, pull, and jump to zero") {
  const std::string F = R"({"repulsion": {}, "attraction": {"alpha": 0.7, "eps": 0.1, "cutoff": "hard"}})";
  // Gap 0.04 along a diagonal: delta = -0.04, k_a = 0.7/2, force pulls i towards j.
  const double c = std::sqrt(0.5), d = 2.04;
  System sys = two({10, 10, 1.0}, {10 + c * d, 10 + c * d, 1.0}, F);
  auto f = fjt::forces_by_id(sys);
  const double mag = 0.7 / 2.0 * 0.04;
  CHECK(f[0][0] == doctest::Approx(mag * c).epsilon(1e-12).scale(0));
  CHECK(f[0][1] == doctest::Approx(mag * c).epsilon(1e-12).scale(0));
  CHECK(bit_equal(f[1][0], -f[0][0]));
  CHECK(bit_equal(f[1][1], -f[0][1]));
  // Just inside the cutoff: -k_a eps; just outside: exactly zero.
  System in = two({10, 10, 1.0}, {12.0999, 10, 1.0}, F);
  CHECK(fjt::forces_by_id(in)[0][0] == doctest::Approx(0.35 * 0.0999).epsilon(1e-9).scale(0));
  System out = two({10, 10, 1.0}, {12.1001, 10, 1.0}, F);
  CHECK(fjt::forces_by_id(out)[0][0] == 0.0);
}

TEST_CASE("attraction: smooth cutoff is continuous and matches near contact") {
  const std::string F = R"({"attraction": {"alpha": 1, "eps": 0.1, "cutoff": "smooth"}})";
  System a = two({10, 10, 1.0}, {12.05, 10, 1.0}, F);  // delta = -0.05
  const double ka = 0.5;
  CHECK(fjt::forces_by_id(a)[0][0] == doctest::Approx(ka * 0.05 * (1 - 0.25)).epsilon(1e-12).scale(0));
  System b = two({10, 10, 1.0}, {12.0999999, 10, 1.0}, F);
  CHECK(std::abs(fjt::forces_by_id(b)[0][0]) < 1e-7);  // tends to 0 at the cutoff
}

TEST_CASE("viscous: contact and extended coefficients, momentum balance") {
  const std::string F = R"({"viscous": {"b": 2}, "viscous_extended": {"b": 2, "eta": 0.05, "eps_v": 0.1}})";
  // Overlapping (delta = 0.1): -b (v_i - v_j).
  System a = two({10, 10, 1.0, 0.3, -0.2}, {11.9, 10, 1.0, -0.1, 0.1}, F);
  auto f = fjt::forces_by_id(a);
  CHECK(f[0][0] == doctest::Approx(-2 * 0.4).epsilon(1e-14).scale(0));
  CHECK(f[0][1] == doctest::Approx(-2 * -0.3).epsilon(1e-14).scale(0));
  CHECK(bit_equal(f[1][0], -f[0][0]));
  // Gap 0.03 (delta = -0.03): factor eta/(eta - delta) = 0.05/0.08.
  System b = two({10, 10, 1.0, 0.3, 0}, {12.03, 10, 1.0, -0.1, 0}, F);
  CHECK(fjt::forces_by_id(b)[0][0] == doctest::Approx(-2 * 0.4 * 0.05 / 0.08).epsilon(1e-12).scale(0));
  // Beyond eps_v: nothing.
  System c = two({10, 10, 1.0, 0.3, 0}, {12.11, 10, 1.0, -0.1, 0}, F);
  CHECK(fjt::forces_by_id(c)[0][0] == 0.0);
  // Without the extended term the gap pair feels nothing.
  System d = two({10, 10, 1.0, 0.3, 0}, {12.03, 10, 1.0, -0.1, 0}, R"({"viscous": {"b": 2}})");
  CHECK(fjt::forces_by_id(d)[0][0] == 0.0);
}

TEST_CASE("drive: F_p on inlet bubbles only, from F_d Ly / N_d") {
  // Two mobile bubbles far apart; H = 5: only the first is in the inlet.
  Scene s = fjt::scene_of(40, 20, {{2, 10, 1.0}, {20, 10, 1.0}}, R"({"drive": {"F_d": 0.3, "H": 5}})");
  System sys = build_system(s);
  set_drive_from_count(sys, s);
  CHECK(sys.driven_initial == 1);
  sys.compute_forces(false);
  auto f = fjt::forces_by_id(sys);
  CHECK(f[0][0] == doctest::Approx(0.3 * 20 / 1).epsilon(1e-14).scale(0));
  CHECK(f[1][0] == 0.0);
}

TEST_CASE("periodic wrap: a pair across x = 0 interacts through the boundary") {
  // x = 0.4 and x = Lx - 0.5: distance 0.9 through the boundary, delta = 1.1.
  const double Lx = 30;
  System sys = two({0.4, 10, 1.0}, {Lx - 0.5, 10, 1.0}, R"({"repulsion": {}})", Lx);
  auto f = fjt::forces_by_id(sys);
  CHECK(f[0][0] == doctest::Approx(0.5 * 1.1).epsilon(1e-12).scale(0));  // pushed to +x
  CHECK(bit_equal(f[1][0], -f[0][0]));
}

TEST_CASE("coincident centres: finite, opposite forces along a defined direction") {
  System sys = two({10, 10, 1.0}, {10, 10, 1.0}, R"({"repulsion": {}})");
  auto f = fjt::forces_by_id(sys);
  CHECK(std::isfinite(f[0][0]));
  CHECK(std::abs(f[0][0]) == doctest::Approx(0.5 * 2.0).scale(0));
  CHECK(bit_equal(f[1][0], -f[0][0]));
}

namespace {


}  // namespace

TEST_CASE("fast loop equals an O(N^2) reference on a dense packing") {
  for (const char* cut : {"hard", "smooth"}) {
    fjt::Dense d = fjt::dense(cut);
    PairSums e = d.sys.compute_forces(true);
    fjt::Ref r = fjt::reference_forces(d.s, d.sys);
    double worst = 0;
    for (std::size_t i = 0; i < d.sys.p.size(); ++i) {
      worst = std::max(worst, std::abs(d.sys.p.fx[i] - r.fx[i]));
      worst = std::max(worst, std::abs(d.sys.p.fy[i] - r.fy[i]));
    }
    CHECK(worst < 1e-12);  // forces are O(1); only summation order differs
    CHECK(e.elastic == doctest::Approx(r.elastic).epsilon(1e-12).scale(0));
    CHECK(e.attractive == doctest::Approx(r.attractive).epsilon(1e-12).scale(0));
    CHECK(e.well == doctest::Approx(r.well).epsilon(1e-12).scale(0));
    CHECK(e.contacts > 300);  // it is a dense packing
  }
}

TEST_CASE("conservative forces are -dU/dr (central differences)") {
  for (const char* cut : {"hard", "smooth"}) {
    fjt::Dense d = fjt::dense(cut);
    System& sys = d.sys;
    const unsigned mask = sys.ff.params().mask & kConservativeTerms;
    // U = elastic + attractive - well (the continuous pair potential).
    auto U = [&] {
      PairSums e = sys.compute_forces_masked(mask, false, true);
      return e.elastic + e.attractive - e.well;
    };
    sys.compute_forces_masked(mask, false, false);
    std::vector<double> fx(sys.p.fx), fy(sys.p.fy);
    const double h = 1e-6;
    // The hard cutoff's force jumps at delta = -eps: a bubble with a pair
    // within 2h of it (a move of h changes delta by up to h) is skipped;
    // every other sampled coordinate must match.
    const double eps = sys.ff.params().attraction.eps;
    std::set<std::uint32_t> near_cut;
    if (std::string(cut) == "hard")
      sys.for_each_listed_pair([&](std::uint32_t i, std::uint32_t j, double, double, double, double delta, double) {
        if (std::abs(delta + eps) < 2 * h) { near_cut.insert(i); near_cut.insert(j); }
      });
    int checked = 0;
    for (std::size_t i = 0; i < sys.p.n_mobile; i += 7) {
      if (near_cut.count(std::uint32_t(i))) continue;
      for (int axis = 0; axis < 2; ++axis) {
        double& c = axis == 0 ? sys.p.x[i] : sys.p.y[i];
        const double c0 = c;
        c = c0 + h; const double up = U();
        c = c0 - h; const double um = U();
        c = c0;
        const double fd = -(up - um) / (2 * h);
        const double f = axis == 0 ? fx[i] : fy[i];
        CHECK(fd == doctest::Approx(f).epsilon(1e-5).scale(1e-3));
        ++checked;
      }
    }
    CHECK(checked > 70);  // nearly every sampled coordinate was checked
  }
}

TEST_CASE("viscous terms conserve momentum: they sum to zero without walls") {
  // Random mobile bubbles in a periodic box with no walls, velocities random.
  std::vector<B> bs;
  Rng rng(5);
  for (int i = 0; i < 200; ++i)
    bs.push_back({rng.uniform() * 30, 1 + rng.uniform() * 18, 0.8 + 0.6 * rng.uniform(), rng.uniform() - 0.5,
                  rng.uniform() - 0.5});
  Scene s = fjt::scene_of(30, 20, bs, R"({"viscous": {}, "viscous_extended": {}})");
  System sys = build_system(s);
  PairSums e = sys.compute_forces(true);
  double sx = 0, sy = 0, mag = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) { sx += sys.p.fx[i]; sy += sys.p.fy[i]; mag += std::abs(sys.p.fx[i]); }
  CHECK(mag > 10);  // there are viscous forces
  CHECK(std::abs(sx) < 1e-12 * mag);
  CHECK(std::abs(sy) < 1e-12 * mag);
  CHECK(e.dissipation > 0);  // viscous forces only dissipate
  // And the repulsion alone sums to zero too (pairwise, central).
  Scene s2 = fjt::scene_of(30, 20, bs, R"({"repulsion": {}})");
  System sys2 = build_system(s2);
  sys2.compute_forces(false);
  sx = 0;
  for (std::size_t i = 0; i < sys2.p.n_mobile; ++i) sx += sys2.p.fx[i];
  CHECK(std::abs(sx) < 1e-12 * 200);
}

TEST_CASE("a term the scene does not name changes nothing and is not in the loop") {
  fjt::Dense d = fjt::dense("hard");
  System& sys = d.sys;
  const unsigned full = sys.ff.params().mask;
  // Each term alone, summed, equals all terms together (to rounding).
  sys.compute_forces_masked(full, false, false);
  std::vector<double> all(sys.p.fx);
  std::vector<double> sum(all.size(), 0.0);
  for (unsigned t : {kRepulsion, kAttraction, kViscous, kViscousExtended}) {
    sys.compute_forces_masked(t, false, false);
    for (std::size_t i = 0; i < sum.size(); ++i) sum[i] += sys.p.fx[i];
  }
  double worst = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) worst = std::max(worst, std::abs(sum[i] - all[i]));
  CHECK(worst < 1e-12);
  // Dropping attraction changes exactly the attraction's share.
  sys.compute_forces_masked(kAttraction, false, false);
  std::vector<double> att(sys.p.fx);
  sys.compute_forces_masked(full & ~kAttraction, false, false);
  worst = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) worst = std::max(worst, std::abs(sys.p.fx[i] + att[i] - all[i]));
  CHECK(worst < 1e-12);
}

TEST_CASE("stability bound: the attraction's stiffness is max |dF/d delta| over the band, for both cutoffs") {
  // Gershgorin row of one band pair: K_i = 2 (k + |F_n| / d), k the
  // stiffness bound of the pair's law. k must be the largest |dF/d delta|
  // over the band -eps <= delta <= 0 (found here by central differences of
  // the evaluator on a fine grid), since a pair can sit anywhere in it.
  for (const std::string cutoff : {"hard", "smooth"}) {
    CAPTURE(cutoff);
    const double gap = 0.04;  // delta = -0.04, eps = 0.1
    System sys = two({10, 10, 1.0}, {12.0 + gap, 10, 1.0},
                     R"({"attraction": {"alpha": 2, "eps": 0.1, "cutoff": ")" + cutoff + R"("}})");
    const LocalRates r = sys.local_rates();
    const auto& at = sys.ff.params().attraction;
    const double inv_Rs = 0.5, d = 2.0 + gap;
    const bool smooth = cutoff == "smooth";
    auto F = [&](double delta) { return smooth ? at.force<true>(delta, inv_Rs) : at.force<false>(delta, inv_Rs); };
    double kmax = 0;
    const double h = 1e-6;
    for (int q = 0; q <= 1000; ++q) {
      const double delta = -at.eps + (at.eps - 2 * h) * q / 1000.0 + h;
      kmax = std::max(kmax, std::abs(F(delta + h) - F(delta - h)) / (2 * h));
    }
    const double k = r.K[0] / 2 - std::abs(F(-gap)) / d;
    // Central differences at the edge err by ~ 60 k_a h / eps (the law's
    // curvature there): 1e-4 holds them.
    CHECK(k == doctest::Approx(kmax).epsilon(1e-4).scale(0));
    CHECK(kmax == doctest::Approx((smooth ? 2.0 : 1.0) * 2 * inv_Rs).epsilon(1e-4).scale(0));  // k_a = alpha F0 / Rs = 1
  }
}

TEST_CASE("every conservative law: force = dE/d delta through its evaluator, stiffness = max |dF/d delta|") {
  // F is the normal force on i along n and delta = Rs - d, so F = -dE/dd =
  // dE/d delta. Central differences err by h^2 |E'''| / 6 (< 1e-11 here:
  // |E'''| <= 6 k_a / eps ~ 25) plus a few roundings of ulp(E) / (2h)
  // (E < 0.08: ~7e-12 each); forces are up to ~0.3, so 1e-10 absolute is
  // tight (3e-10 relative).
  Repulsion rep;
  rep.F0 = 1.3;
  const Attraction att(1.3, 0.7, 0.1);
  const double inv_Rs = 1 / 2.3, h = 1e-6;
  struct Law {
    const char* name;
    std::function<double(double)> F, E;
    double lo, hi, stiffness;
  };
  const std::vector<Law> laws = {
      {"repulsion", [&](double d) { return rep.force<0>(d, inv_Rs); }, [&](double d) { return rep.energy<0>(d, inv_Rs); }, 0,
       0.5, rep.stiffness<0>(0.0, inv_Rs)},
      {"attraction hard", [&](double d) { return att.force<false>(d, inv_Rs); },
       [&](double d) { return att.energy<false>(d, inv_Rs); }, -att.eps, 0, att.stiffness<0>(0.0, inv_Rs)},
      {"attraction smooth", [&](double d) { return att.force<true>(d, inv_Rs); },
       [&](double d) { return att.energy<true>(d, inv_Rs); }, -att.eps, 0, att.stiffness<1>(0.0, inv_Rs)},
  };
  for (const Law& law : laws) {
    CAPTURE(law.name);
    double kmax = 0;
    for (int q = 0; q <= 400; ++q) {
      const double d = law.lo + 2 * h + (law.hi - law.lo - 4 * h) * q / 400.0;
      const double dE = (law.E(d + h) - law.E(d - h)) / (2 * h);
      CHECK(std::abs(law.F(d) - dE) < 1e-10);
      kmax = std::max(kmax, std::abs(law.F(d + h) - law.F(d - h)) / (2 * h));
    }
    // The sampled maximum sits within 2h of the range's ends.
    CHECK(law.stiffness == doctest::Approx(kmax).epsilon(1e-4).scale(0));
  }
  // The well depth is E at the cutoff, for both cutoffs.
  CHECK(att.well<false>(inv_Rs) == doctest::Approx(att.energy<false>(-att.eps, inv_Rs)).epsilon(1e-14).scale(0));
  CHECK(att.well<true>(inv_Rs) == doctest::Approx(att.energy<true>(-att.eps, inv_Rs)).epsilon(1e-14).scale(0));
  // The viscous laws meet at contact: extended = contact value at delta = 0.
  ViscousContact vc;
  vc.b = 0.8;
  ViscousExtended ve{0.8, 0.05, 0.1};
  CHECK(ve.coefficient(0.0) == doctest::Approx(vc.coefficient(0.0)).epsilon(1e-15).scale(0));
  CHECK(ve.coefficient(-0.05) == doctest::Approx(0.4).epsilon(1e-14).scale(0));  // b eta / (2 eta)
}

TEST_CASE("the implicit scheme's matrix times a velocity is the pair loop's explicit viscous force") {
  // Dense packing with both viscous laws (pairs in contact and in the
  // extended band), random velocities; -B v from implicit_euler's own matrix
  // against compute_forces with only the viscous terms.
  fjt::Dense d = fjt::dense("hard");
  System& sys = d.sys;
  Rng rng(11);
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
    sys.p.vx[i] = rng.uniform() - 0.5;
    sys.p.vy[i] = rng.uniform() - 0.5;
  }
  Scene s = d.s;
  s.dynamics.integrator = "implicit_euler";
  s.dynamics.mass = 0.3;
  sys.mass = s.dynamics.mass;
  auto integ = make_integrator(s);
  const std::vector<double> vx(sys.p.vx.begin(), sys.p.vx.begin() + long(sys.p.n_mobile)),
      vy(sys.p.vy.begin(), sys.p.vy.begin() + long(sys.p.n_mobile));
  std::vector<double> ix, iy;
  REQUIRE(integ->implicit_viscous_force(sys, vx, vy, ix, iy));
  sys.compute_forces_masked(sys.ff.params().mask & kViscousTerms, false, false);
  double worst = 0, scale = 0;
  int coupled = 0;
  for (std::size_t i = 0; i < sys.p.n_mobile; ++i) {
    worst = std::max({worst, std::abs(ix[i] - sys.p.fx[i]), std::abs(iy[i] - sys.p.fy[i])});
    scale = std::max(scale, std::abs(sys.p.fx[i]));
    coupled += sys.p.fx[i] != 0;
  }
  CHECK(coupled > int(sys.p.n_mobile) / 2);  // most bubbles have viscous pairs
  CHECK(scale > 0.1);
  CHECK(worst < 1e-12 * std::max(1.0, scale) * 10);  // rounding of a sum of ~10 terms
}

TEST_CASE("the pair loop computes the evaluators' laws, for every term set") {
  // The pair loop assembles each pair (wrap, 1/d and 1/Rs from one
  // division, the direction, the reach mask, the chunked sums) around the
  // evaluators; here its forces and energies must agree with the
  // evaluators of terms.hpp, summed by normal_force / viscous_coefficient /
  // pair_energy from this test's own geometry, for every subset
  // of the terms and both cutoffs, across contact, the attraction and
  // extended-viscosity bands and beyond. Tolerance: the loop forms 1/Rs as
  // d / (Rs d) and its own d, each a rounding away from this test's: 1e-14
  // relative, plus the stiffness (< 2) times a rounding of d (~4e-16) for
  // forces and the force (< 0.5) times it for energies.
  for (const std::string cutoff : {"hard", "smooth"}) {
    for (int q = 0; q <= 80; ++q) {
      const double delta_set = 0.6 - 0.8 * q / 80.0;  // 0.6 .. -0.2
      const double Rs = 2.2, dist = Rs - delta_set, th = 0.3;
      const B a{10, 10, 1.0, 0.3, -0.1}, b{10 + dist * std::cos(th), 10 + dist * std::sin(th), 1.2, 0.0, 0.2};
      System sys = two(a, b, R"({"repulsion": {}, "attraction": {"alpha": 1.3, "eps": 0.1, "cutoff": ")" + cutoff +
                                 R"("}, "viscous": {"b": 0.7}, "viscous_extended": {"eta": 0.05, "eps_v": 0.12}})");
      const ForceParams& fp = sys.ff.params();
      for (unsigned m = 0; m < kTermMaskCount; ++m) {
        if ((m & fp.mask) != m) continue;  // a subset of the scene's terms
        CAPTURE(cutoff);
        CAPTURE(delta_set);
        CAPTURE(m);
        const PairSums e = sys.compute_forces_masked(m, false, true);
        // The mobile bubble at (10, 10) is whichever has x = 10.
        const std::size_t i = std::abs(sys.p.x[0] - 10) < 1e-12 ? 0 : 1, j = 1 - i;
        const double dx = sys.p.x[i] - sys.p.x[j], dy = sys.p.y[i] - sys.p.y[j], d = std::sqrt(dx * dx + dy * dy);
        const double delta = sys.p.radius[i] + sys.p.radius[j] - d, inv_Rs = 1 / (sys.p.radius[i] + sys.p.radius[j]);
        const double fn = normal_force(fp, m, delta, inv_Rs), g = viscous_coefficient(fp, m, delta);
        const double fx = fn * dx / d - g * (sys.p.vx[i] - sys.p.vx[j]), fy = fn * dy / d - g * (sys.p.vy[i] - sys.p.vy[j]);
        const double scale = 1e-14 * (std::abs(fn) + std::abs(g)) + 1e-15;
        CHECK(std::abs(sys.p.fx[i] - fx) <= scale);
        CHECK(std::abs(sys.p.fy[i] - fy) <= scale);
        CHECK(sys.p.fx[j] == -sys.p.fx[i]);  // and the third law (values: +0 and -0 are equal)
        const PairEnergy pe = pair_energy(fp, m, delta, inv_Rs);
        CHECK(std::abs(e.elastic - pe.elastic) <= 1e-14 * pe.elastic + 2e-16);
        CHECK(std::abs(e.attractive - pe.attractive) <= 1e-14 * pe.attractive + 2e-16);
        CHECK(std::abs(e.well - pe.well) <= 1e-14 * pe.well + 2e-16);
        CHECK(e.contacts == long(pe.contact));
        CHECK(e.band_pairs == long(pe.band));
      }
    }
  }
}

// ---- Plate drag (one-body): F_i = -b_p (v_i - v_bg(y_i)) ----

TEST_CASE("plate drag: hand-computed force and power on lone bubbles, a sheared background, nothing in the minimiser") {
  // Ly = 20, so y_mid = y - 10. v_bg = (0.2 + 0.04 y_mid, -0.1).
  const std::string F = R"({"plate_drag": {"b_p": 0.5, "vx_bg": 0.2, "vy_bg": -0.1, "shear_rate": 0.04}})";
  System sys = two({10, 10, 1.0, 0.3, -0.2}, {20, 15, 1.0, -0.1, 0.1}, F);
  auto f = fjt::forces_by_id(sys);
  CHECK(f[0][0] == doctest::Approx(-0.5 * (0.3 - 0.2)).epsilon(1e-14).scale(0));
  CHECK(f[0][1] == doctest::Approx(-0.5 * (-0.2 + 0.1)).epsilon(1e-14).scale(0));
  CHECK(f[1][0] == doctest::Approx(-0.5 * (-0.1 - (0.2 + 0.04 * 5))).epsilon(1e-14).scale(0));
  CHECK(f[1][1] == doctest::Approx(-0.5 * (0.1 + 0.1)).epsilon(1e-14).scale(0));
  // Its power F . v, summed: the observable plate_drag_power.
  double power = 0;
  for (std::size_t k = 0; k < 2; ++k) power += sys.p.fx[k] * sys.p.vx[k] + sys.p.fy[k] * sys.p.vy[k];
  CHECK(sys.energies().body_power[0] == doctest::Approx(power).epsilon(1e-14).scale(0));
  // The minimiser's evaluation (no drive) has no one-body terms either.
  sys.compute_forces_masked(sys.ff.params().mask, false, false);
  CHECK(sys.p.fx[0] == 0.0);
  CHECK(sys.p.fy[1] == 0.0);
  // Off unless named, and refused out of range, naming the field.
  CHECK_FALSE(std::get<PlateDrag>(parse_scene_text("{}", "t").body).on);
  try {
    parse_scene_text(R"({"forces": {"plate_drag": {"b_p": 0}}})", "t");
    FAIL("expected an error");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find("forces.plate_drag.b_p: got 0") != std::string::npos);
  }
}

namespace {
// 24 interacting bubbles (overlapping neighbours, repulsion and contact
// viscosity), no walls, a body force on each and the plate drag.
Scene drag_cluster(const char* integrator) {
  std::vector<B> bs;
  Rng rng(11);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 4; ++j)
      bs.push_back({5 + 1.9 * i + 0.3 * (j % 2), 12 + 1.8 * j, 0.9 + 0.2 * rng.uniform(), 0.4 * (rng.uniform() - 0.5),
                    0.4 * (rng.uniform() - 0.5)});
  return fjt::scene_of(40, 30, bs,
                       R"({"repulsion": {}, "viscous": {}, "drive": {"mode": "body", "F_d": 0.01},
                           "plate_drag": {"b_p": 0.5, "vx_bg": 0.15, "vy_bg": -0.05}})",
                       std::string(R"("dynamics": {"dt": 0.01, "mass": 0.1, "cg_tolerance": 1e-14, "integrator": ")") +
                           integrator + "\"}");
}
}  // namespace

TEST_CASE("plate drag: the centre of mass relaxes to F_p/b_p + v_bg at each scheme's exact discrete rate") {
  // Pair forces cancel in the sum over bubbles (no walls), so the mean
  // velocity V obeys m dV/dt = F_p - b_p (V - v_bg) whatever the bubbles
  // do: V - v_t shrinks by the scheme's amplification factor per step,
  // a = b_p dt/m: Heun 1 - a + a^2/2, forward Euler 1 - a, the implicit
  // scheme 1/(1 + a). A drag left out of any evaluation, or a wrong
  // coefficient in the implicit matrix, breaks it at the first step.
  const double b_p = 0.5, dt = 0.01, m = 0.1, a = b_p * dt / m;
  for (const auto& [integ, g] : {std::pair{"crank_nicolson_pc", 1 - a + a * a / 2}, std::pair{"euler", 1 - a},
                                 std::pair{"implicit_euler", 1 / (1 + a)}}) {
    INFO(integ);
    Prepared pr = prepare_scene(drag_cluster(integ));
    System& sys = pr.sys;
    const std::size_t n = sys.p.n_mobile;
    REQUIRE(n == 24);
    const double Fp = sys.ff.params().F_p, vtx = Fp / b_p + 0.15, vty = -0.05;
    auto mean = [&](const std::vector<double>& v) {
      double s = 0;
      for (std::size_t i = 0; i < n; ++i) s += v[i];
      return s / double(n);
    };
    double ex = mean(sys.p.vx) - vtx, ey = mean(sys.p.vy) - vty;
    double contacts = 0;
    for (int k = 0; k < 60; ++k) {
      const StepResult r = pr.integrator->step(sys, true);
      REQUIRE_FALSE(r.bad);
      contacts += double(r.pair.contacts);
      ex *= g;
      ey *= g;
      CHECK(mean(sys.p.vx) - vtx == doctest::Approx(ex).epsilon(1e-9).scale(1e-12));
      CHECK(mean(sys.p.vy) - vty == doctest::Approx(ey).epsilon(1e-9).scale(1e-12));
    }
    CHECK(contacts > 60 * 10);  // the bubbles do interact all along
  }
}

TEST_CASE("plate drag: the stability bounds gain b_p on the viscous diagonal; 1 and 2 threads give the same bits") {
  Scene with = drag_cluster("crank_nicolson_pc");
  Scene without = with;
  std::get<PlateDrag>(without.body).on = false;
  System a = build_system(with), b = build_system(without);
  a.compute_forces(false);
  b.compute_forces(false);
  CHECK(a.damping_lambda_max() == doctest::Approx(b.damping_lambda_max() + 0.5).epsilon(1e-14).scale(0));
  const LocalRates ra = a.local_rates(), rb = b.local_rates();
  for (std::size_t i = 0; i < a.p.n_mobile; ++i) {
    CHECK(ra.B[i] == doctest::Approx(rb.B[i] + 0.5).epsilon(1e-14).scale(0));
    CHECK(ra.K[i] == rb.K[i]);
  }
  for (const char* integ : {"crank_nicolson_pc", "euler", "implicit_euler"}) {
    INFO(integ);
    const Scene s = drag_cluster(integ);
    CHECK(fjt::hash_after_steps(s, 1, 80) == fjt::hash_after_steps(s, 2, 80));
  }
}

TEST_CASE("hertz repulsion: hand-computed pair, exact third law, its energy") {
  // R = 1 and 1.5 at d = 2.2: delta = 0.3, Rs = 2.5, delta/Rs = 0.12;
  // F = F0 0.12^(3/2), E = (2/5) F0 delta 0.12^(3/2), F0 = 2.
  System sys = two({10, 10, 1.0}, {12.2, 10, 1.5}, R"({"repulsion": {"F0": 2, "law": "hertz"}})");
  const double x = 0.3 / 2.5, F = 2 * x * std::sqrt(x);
  CHECK(sys.p.fx[1] == doctest::Approx(F).epsilon(1e-14).scale(0));
  CHECK(bit_equal(sys.p.fx[0], -sys.p.fx[1]));
  CHECK(sys.p.fy[0] == 0.0);
  CHECK(sys.p.fy[1] == 0.0);
  const PairSums e = sys.compute_forces_masked(sys.ff.params().mask, false, true);
  CHECK(e.elastic == doctest::Approx(0.4 * 2 * 0.3 * x * std::sqrt(x)).epsilon(1e-14).scale(0));
  CHECK(e.contacts == 1);
  // Apart: no force (the root of a negative overlap is never taken).
  System apart = two({10, 10, 1.0}, {12.6, 10, 1.5}, R"({"repulsion": {"law": "hertz"}})");
  CHECK(apart.p.fx[0] == 0.0);
  CHECK(apart.p.fx[1] == 0.0);
}

TEST_CASE("hertz repulsion: force = dE/d delta, stiffness bound = max |dF/d delta| up to delta") {
  // Central differences err by h^2 |E'''| / 6 with |E'''| = (3/4) F0
  // Rs^(-3/2) delta^(-1/2) <= 200 here (delta >= 2h): < 4e-11, plus
  // roundings of ulp(E)/(2h) (~1e-12).
  Repulsion rep;
  rep.F0 = 1.3;
  rep.law.set("hertz");
  REQUIRE(rep.variant() == 1);
  const double inv_Rs = 1 / 2.3, h = 1e-6;
  double kmax = 0;
  for (int q = 0; q <= 400; ++q) {
    const double d = 2 * h + (0.5 - 4 * h) * q / 400.0;
    const double dE = (rep.energy<1>(d + h, inv_Rs) - rep.energy<1>(d - h, inv_Rs)) / (2 * h);
    CHECK(std::abs(rep.force<1>(d, inv_Rs) - dE) < 1e-10);
    const double k = std::abs(rep.force<1>(d + h, inv_Rs) - rep.force<1>(d - h, inv_Rs)) / (2 * h);
    kmax = std::max(kmax, k);
    // The bound the stability checks use at this overlap covers the slope
    // at every smaller overlap (the law stiffens as it is compressed).
    CHECK(rep.stiffness<1>(d + h, inv_Rs) >= kmax * (1 - 1e-6));
    // The slope's central difference errs by ~ h^2 / (8 d^2) relative
    // (the root's curvature): < 1e-6 from the second point on.
    if (q > 0) CHECK(rep.stiffness<1>(d, inv_Rs) == doctest::Approx(k).epsilon(1e-5).scale(0));
  }
  // The laws meet at delta = Rs.
  CHECK(rep.force<1>(2.3, inv_Rs) == doctest::Approx(rep.force<0>(2.3, inv_Rs)).epsilon(1e-15).scale(0));
}

TEST_CASE("hertz vs harmonic packings: the pressure above jamming grows as (phi - phi_c)^1.5 against ^1") {
  // O'Hern, Silbert, Liu & Nagel, PRE 68, 011306 (2003): for a pair
  // energy ~ delta^a the pressure above jamming is P ~ (phi - phi_c)^(a-1),
  // with phi_c the same for every a. FIRE-relaxed packings of the 50:50
  // bidisperse mix (ratio 1.4), 400 bubbles in a periodic box, seeds 1-4,
  // phi = 0.85 ... 0.89 (all above phi_c ~ 0.84). P is computed here from
  // the relaxed positions, independently of the engine's stress analysis:
  // P = sum_pairs F_n d / (2 A), every pair by minimum image. Per seed,
  // harmonic P is fitted linear in phi (its zero: phi_c), and the hertz
  // exponent is the log-log slope of P_hertz against phi - phi_c and,
  // independently of phi_c, the slope of log P_hertz against log
  // P_harmonic (P_harmonic ~ phi - phi_c). Each seed's packings are
  // noisy at N = 400 (per seed: harmonic 0.91-1.03, hertz 1.37-1.59, against
  // P_harmonic 1.43-1.73); the means over the four
  // seeds must lie within 0.1 of the exponent.
  const double phis[] = {0.85, 0.86, 0.87, 0.88, 0.89};
  auto pressure = [](double phi, std::uint64_t seed, const char* law) {
    Scene s = parse_scene_text(R"({"seed": )" + std::to_string(seed) + R"(, "domain": {"kind": "periodic_box"},
        "geometry": {"N": 400, "phi": )" + std::to_string(phi) + R"(, "aspect": 1, "radii": "bidisperse"},
        "forces": {"repulsion": {"law": ")" + law + R"("}}})", "hertz test");
    System sys = build_system(s);
    REQUIRE(minimize_fire(sys, s.prepare.tolerance, s.prepare.max_iterations).converged);
    const auto& p = sys.p;
    const double Lx = sys.domain.Lx, Ly = sys.domain.Ly;
    double virial = 0;
    for (std::size_t i = 0; i < p.n_mobile; ++i)
      for (std::size_t j = i + 1; j < p.n_mobile; ++j) {
        double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j];
        dx -= Lx * std::round(dx / Lx);
        dy -= Ly * std::round(dy / Ly);
        const double d = std::sqrt(dx * dx + dy * dy), Rs = p.radius[i] + p.radius[j], delta = Rs - d;
        if (delta <= 0) continue;
        const double F = std::string(law) == "hertz" ? std::pow(delta / Rs, 1.5) : delta / Rs;
        virial += F * d;
      }
    return virial / (2 * Lx * Ly);
  };
  double mean_harmonic = 0, mean_hertz = 0, mean_ratio = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    std::vector<double> Ph, Pz;
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (double phi : phis) {
      Ph.push_back(pressure(phi, seed, "harmonic"));
      Pz.push_back(pressure(phi, seed, "hertz"));
      REQUIRE(Ph.back() > 0);
      REQUIRE(Pz.back() > 0);
      sx += phi; sy += Ph.back(); sxx += phi * phi; sxy += phi * Ph.back();
    }
    const double n = 5, a = (n * sxy - sx * sy) / (n * sxx - sx * sx), phi_c = -(sy - a * sx) / n / a;
    auto slope = [](const std::vector<double>& u, const std::vector<double>& v) {
      double su = 0, sv = 0, suu = 0, suv = 0;
      const double m = double(u.size());
      for (std::size_t k = 0; k < u.size(); ++k) { su += u[k]; sv += v[k]; suu += u[k] * u[k]; suv += u[k] * v[k]; }
      return (m * suv - su * sv) / (m * suu - su * su);
    };
    std::vector<double> ldphi, lh, lz;
    for (std::size_t k = 0; k < 5; ++k) {
      ldphi.push_back(std::log(phis[k] - phi_c));
      lh.push_back(std::log(Ph[k]));
      lz.push_back(std::log(Pz[k]));
    }
    CAPTURE(seed);
    CAPTURE(phi_c);
    REQUIRE(phi_c > 0.80);
    REQUIRE(phi_c < 0.85);
    mean_harmonic += slope(ldphi, lh) / 4;
    mean_hertz += slope(ldphi, lz) / 4;
    mean_ratio += slope(lh, lz) / 4;
    CAPTURE(slope(ldphi, lh));
    CAPTURE(slope(ldphi, lz));
  }
  CHECK(std::abs(mean_harmonic - 1.0) < 0.1);
  CHECK(std::abs(mean_hertz - 1.5) < 0.1);
  CHECK(std::abs(mean_ratio - 1.5) < 0.1);
}
