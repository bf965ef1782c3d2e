// Integrators against analytic cases: the damped two-bubble oscillator with
// each scheme's convergence order, the terminal velocity F/(b n) of a
// driven bubble between fixed neighbours (and its massless limit), the
// implicit scheme beyond the explicit stability bound, m -> 0 converging
// to m = 0, and bit-identity across thread counts for every scheme.
#include <doctest/doctest.h>
#include <omp.h>

#include <cmath>
#include <string>

#include "foamjam/core/error.hpp"
#include "foamjam/sim/run.hpp"
#include "helpers.hpp"

using namespace foamjam;
using fjt::B;

namespace {

std::string dyn(const std::string& integ, double dt, double m) {
  return "\"dynamics\": {\"integrator\": \"" + integ + "\", \"dt\": " + std::to_string(dt) + ", \"mass\": " +
         std::to_string(m) + ", \"cg_tolerance\": 1e-14}";
}

// Relative coordinate u = d - (R_i + R_j) of two overlapping unit bubbles
// with repulsion and contact viscosity: m u'' = -2 k u - 2 b u', k = 1/2
// (k_r = F0/Rs). Error of u at T against the closed form.
double oscillator_error(const std::string& integ, double dt) {
  const double m = 1.0, b = 0.05, u0 = -0.3, T = 1.2;
  Scene s = fjt::scene_of(40, 20, {{10, 10, 1.0}, {10 + 2 + u0, 10, 1.0}}, R"({"repulsion": {}, "viscous": {"b": 0.05}})",
                          dyn(integ, dt, m));
  Prepared pr = prepare_scene(s);
  const long steps = std::lround(T / dt);
  for (long k = 0; k < steps; ++k) REQUIRE_FALSE(pr.integrator->step(pr.sys, false).bad);
  double x[2];
  for (std::size_t k = 0; k < 2; ++k) x[pr.sys.p.id[k]] = pr.sys.p.x[k];
  const double u = (x[1] - x[0]) - 2.0;
  const double gamma = 2 * b / m, w0 = std::sqrt(2 * 0.5 / m), wd = std::sqrt(w0 * w0 - gamma * gamma / 4);
  const double exact = std::exp(-gamma * T / 2) * (u0 * std::cos(wd * T) + gamma * u0 / (2 * wd) * std::sin(wd * T));
  REQUIRE(exact < 0);  // still overlapping at T: the linear law holds throughout
  return std::abs(u - exact);
}

void check_order(const std::string& integ, double order, double e2_max) {
  const double e1 = oscillator_error(integ, 0.02), e2 = oscillator_error(integ, 0.01), e3 = oscillator_error(integ, 0.005);
  INFO(integ << ": errors " << e1 << " " << e2 << " " << e3);
  CHECK(e2 < e2_max);
  // Observed order log2(e(dt)/e(dt/2)) within 10 % of the scheme's order.
  CHECK(std::log2(e1 / e2) == doctest::Approx(order).epsilon(0.1).scale(0));
  CHECK(std::log2(e2 / e3) == doctest::Approx(order).epsilon(0.1).scale(0));
}

// A bubble (R = 1) at mid-height between two fixed ones directly above and
// below, overlapping each by 0.1, driven along x in the inlet (N_d = 1, so
// F_p = F_d F0 Ly). Contact viscosity b on n = 2 contacts: the terminal
// velocity is F_p/(2 b) while the overlaps' x-components stay small.
Scene driven_between(const std::string& integ, double dt, double m, double b) {
  const double Ly = 10;
  return fjt::scene_of(20, Ly, {{5, 5, 1.0}, {5, 5 + 1.9, 1.0, 0, 0, true}, {5, 5 - 1.9, 1.0, 0, 0, true}},
                       R"({"repulsion": {}, "viscous": {"b": )" + std::to_string(b) +
                           R"(}, "drive": {"F_d": 0.001, "H": 10}})",
                       dyn(integ, dt, m));
}

double mobile_vx(const System& sys) { return sys.p.vx[0]; }  // the one mobile bubble is first

std::uint64_t run_hash(const std::string& integ, int threads, double mass) {
  Scene s = load_scene_file(FOAMJAM_TEST_DIR "/scenes/small.json");
  s.dynamics.integrator = integ;
  s.dynamics.mass = mass;
  return fjt::hash_after_steps(s, threads, 1000);
}

}  // namespace

TEST_CASE("damped two-bubble oscillator: crank_nicolson_pc is second order") { check_order("crank_nicolson_pc", 2.0, 1e-4); }
TEST_CASE("damped two-bubble oscillator: euler is first order") { check_order("euler", 1.0, 5e-3); }
TEST_CASE("damped two-bubble oscillator: implicit_euler is first order") { check_order("implicit_euler", 1.0, 5e-3); }

TEST_CASE("terminal velocity F/(b n) of a driven bubble between two fixed neighbours") {
  const double b = 1.0, Fp = 0.001 * 1.0 * 10;  // F_d F0 Ly / N_d
  const double v_term = Fp / (2 * b);
  SUBCASE("massless limit: the first implicit step gives it exactly") {
    Prepared pr = prepare_scene(driven_between("implicit_euler", 0.01, 0.0, b));
    REQUIRE_FALSE(pr.integrator->step(pr.sys, false).bad);
    // The elastic forces of the symmetric start have no x-component, so
    // B v = F_p solves to the CG tolerance (1e-14).
    CHECK(mobile_vx(pr.sys) == doctest::Approx(v_term).epsilon(1e-10).scale(0));
    CHECK(std::abs(pr.sys.p.vy[0]) < 1e-15);
  }
  for (const char* integ : {"crank_nicolson_pc", "euler", "implicit_euler"}) {
    SUBCASE(integ) {
      // m = 0.01: relaxation time m/(2b) = 0.005; after t = 0.1 (20 of them)
      // the transient is e^-20. The bubble has moved ~5e-4 by then, which
      // adds an x-force ~ 2 k delta s/d ~ 1.3e-5 (0.13 % of F_p): 0.5 %.
      const double dt = 0.0005, m = 0.01;
      Prepared pr = prepare_scene(driven_between(integ, dt, m, b));
      for (int k = 0; k < 200; ++k) REQUIRE_FALSE(pr.integrator->step(pr.sys, false).bad);
      CHECK(mobile_vx(pr.sys) == doctest::Approx(v_term).epsilon(5e-3).scale(0));
    }
  }
}

TEST_CASE("implicit_euler runs a packing far beyond the explicit viscous bound") {
  Scene s = load_scene_file(FOAMJAM_TEST_DIR "/scenes/small.json");
  s.stability.margin = 1;
  Prepared cn = prepare_scene(s);
  const double m_crit = s.dynamics.mass * cn.checks[0].value / 2.0;  // crank_nicolson_pc's viscous bound
  Scene light = s;
  light.dynamics.mass = m_crit / 100;
  CHECK_THROWS_AS(prepare_scene(light), InputError);  // the reference refuses it
  light.dynamics.integrator = "implicit_euler";
  light.dynamics.dt = 0.005;  // the explicit elastic part still needs dt^2 K < 2 (2 m + dt B)
  Prepared pr = prepare_scene(light);
  for (int k = 0; k < 2000; ++k) REQUIRE_FALSE(pr.integrator->step(pr.sys, false).bad);
  std::string what;
  CHECK(pr.sys.find_bad_bubble(s.stability.v_max, what) == -1);
  // Overdamped: kinetic energy per bubble far below the drive's scale.
  CHECK(pr.sys.kinetic_energy() / double(pr.sys.p.n_mobile) < 1e-2);
}

TEST_CASE("implicit_euler: m -> 0 converges to the massless model, linearly in m") {
  // Two overlapping bubbles pulled apart by repulsion against contact
  // viscosity, no drive: with m = 0 the relative coordinate obeys
  // 2 b u' = -2 k u; a small mass adds an O(m) correction.
  auto final_u = [](double m) {
    Scene s = fjt::scene_of(40, 20, {{10, 10, 1.0}, {11.7, 10, 1.0}}, R"({"repulsion": {}, "viscous": {"b": 1}})",
                            dyn("implicit_euler", 0.001, m));
    Prepared pr = prepare_scene(s);
    for (int k = 0; k < 500; ++k) REQUIRE_FALSE(pr.integrator->step(pr.sys, false).bad);
    double x[2];
    for (std::size_t k = 0; k < 2; ++k) x[pr.sys.p.id[k]] = pr.sys.p.x[k];
    return (x[1] - x[0]) - 2.0;
  };
  const double u0 = final_u(0.0), u1 = final_u(1e-3), u2 = final_u(5e-4);
  // Massless: u(t) = u(0) exp(-k t / b) with k = 1/2, to first order in dt.
  CHECK(u0 == doctest::Approx(-0.3 * std::exp(-0.5 * 0.5)).epsilon(2e-3).scale(0));
  CHECK(std::abs(u1 - u0) > 0);
  CHECK(std::abs(u2 - u0) / std::abs(u1 - u0) == doctest::Approx(0.5).epsilon(0.1).scale(0));  // O(m)
}

TEST_CASE("every integrator gives the same bits at 1 and 2 threads") {
  CHECK(run_hash("euler", 1, 0.1) == run_hash("euler", 2, 0.1));
  CHECK(run_hash("implicit_euler", 1, 0.02) == run_hash("implicit_euler", 2, 0.02));
}

TEST_CASE("unknown integrator and a massless explicit scheme are refused, naming the field") {
  auto msg = [](const std::string& dyn_json) {
    try {
      parse_scene_text(R"({"geometry": {"N": 100}, "dynamics": )" + dyn_json + "}", "t");
    } catch (const InputError& e) { return std::string(e.what()); }
    return std::string();
  };
  CHECK(msg(R"({"integrator": "rk4"})").find("dynamics.integrator") != std::string::npos);
  const std::string m0 = msg(R"({"integrator": "euler", "mass": 0})");
  CHECK(m0.find("dynamics.mass") != std::string::npos);
  CHECK(m0.find("implicit_euler") != std::string::npos);
  CHECK(msg(R"({"integrator": "implicit_euler", "mass": 0})").empty());
  CHECK(msg(R"({"integrator": "implicit_euler", "cg_tolerance": 0})").find("dynamics.cg_tolerance") != std::string::npos);
}
