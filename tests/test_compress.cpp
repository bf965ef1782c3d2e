// The quasi-static protocols (sim/compress.hpp): a lattice jams where its
// discs touch and its pressure above is the lattice's by hand; random
// packings at their jamming point are isostatic; compressing and
// decompressing the bisection's packing unjams it at its phi_c; the
// pressure above phi_c grows as (phi - phi_c)^1; the same bits at any
// thread count; bad protocols refused.
#include <omp.h>

#include <cmath>
#include <string>

#include "foamjam/analysis/fits.hpp"
#include "foamjam/sim/compress.hpp"
#include "foamjam/sim/run.hpp"
#include "helpers.hpp"

using namespace foamjam;

namespace {

CompressResult protocol_on(const Scene& s, const CompressOptions& o) {
  Prepared pr = prepare_scene(s);
  CompressResult r;
  run_protocol(pr.sys, s, o, r);
  return r;
}

// A bidisperse (50:50, ratio 1.4) periodic packing of n discs at phi 0.8,
// FIRE to 1e-12 <R> and contacts above 1e-11 (R_i + R_j): residual
// overlaps of a relaxed unjammed packing are below 1e-11, a jammed one's
// at p = 1e-7 F0/<R> above 1e-9 (docs/jamming.md).
Scene random_box(long n, std::uint64_t seed) {
  return parse_scene_text(std::string(R"({"seed": )") + std::to_string(seed) + R"(, "domain": {"kind": "periodic_box"},
    "geometry": {"N": )" + std::to_string(n) + R"(, "phi": 0.8, "aspect": 1, "radii": "bidisperse"},
    "forces": {"repulsion": {}},
    "prepare": {"tolerance": 1e-12},
    "analysis": {"contact_number": {"min_overlap": 1e-11}}})", "test");
}

}  // namespace

TEST_CASE("compress: a triangular lattice jams where its discs touch, its pressure above by hand") {
  // Equal discs (R = 1) on a lattice of spacing 2.2 (phi = 2 pi / (sqrt 3
  // a^2) = 0.7495) touch at a = 2, phi = pi / (2 sqrt 3) = 0.906900. Above
  // it every disc keeps six contacts of overlap delta = 2 - a (the forces
  // cancel by symmetry), so p = (1/2A) sum_pairs a f = sqrt 3 f / a over
  // 3N pairs in A = N a^2 sqrt(3)/2, with f = delta/2 (harmonic, k_r =
  // F0/Rs) or (delta/2)^(3/2) (hertz). The bisection's phi_c is where p
  // reaches the threshold (for harmonic 2.5e-7 in phi above touching,
  // for hertz 4e-5): solved here for a by fixed-point iteration.
  for (const bool hertz : {false, true}) {
    CAPTURE(hertz);
    const fjt::Lattice lat = fjt::triangular_lattice(8, 6, 2.2, hertz ? R"({"repulsion": {"law": "hertz"}})" : R"({"repulsion": {}})");
    auto force = [&](double delta) { return hertz ? std::pow(delta / 2, 1.5) : delta / 2; };
    CompressOptions o;
    o.above_points = 3;
    o.above_min = 1e-3;
    o.above_max = 0.04;
    const CompressResult r = protocol_on(lat.s, o);
    REQUIRE(r.bracketed);
    double a = 2;
    for (int it = 0; it < 20; ++it)  // sqrt 3 f(2 - a) / a = p_threshold
      a = 2 - (hertz ? 2 * std::pow(o.p_threshold * a / std::sqrt(3.0), 2.0 / 3.0) : 2 * o.p_threshold * a / std::sqrt(3.0));
    const double phi_star = 2 * M_PI / (std::sqrt(3.0) * a * a);
    CHECK(r.phi_hi - r.phi_lo <= o.phi_tol);
    CHECK(std::abs(r.phi_c - phi_star) < o.phi_tol);
    CHECK(r.jammed.Z_nonrattler == 6);
    CHECK(r.jammed.rattlers == 0);
    CHECK(r.unconverged == 0);
    int above = 0;
    for (const CompressStep& k : r.steps) {
      if (k.stage != CompressStage::above) continue;
      ++above;
      const double ak = std::sqrt(2 * M_PI / (std::sqrt(3.0) * k.phi)), delta = 2 - ak;
      CAPTURE(k.phi);
      CHECK(k.pressure == doctest::Approx(std::sqrt(3.0) * force(delta) / ak).epsilon(1e-9));
      CHECK(k.sigma_xx == doctest::Approx(k.sigma_yy).epsilon(1e-9));
      CHECK(std::abs(k.sigma_xy) < 1e-12);
      // Three pairs per disc of k_r delta^2 / 2 (harmonic) or (2/5) F0 delta (delta/Rs)^(3/2) (hertz).
      CHECK(k.energy == doctest::Approx(hertz ? 1.2 * delta * force(delta) : 0.75 * delta * delta).epsilon(1e-9));
      CHECK(k.Z == 6);
    }
    CHECK(above == 3);
  }
}

TEST_CASE("compress: the pure-shear modulus of a compressed triangular lattice by hand") {
  // A Bravais lattice deforms affinely (every site a centre of symmetry:
  // no relaxation). For the strain diag(e, -e) a bond at angle theta
  // stretches by a e cos 2 theta to first order, and its contribution
  // f_n r_a r_b / r to A tau changes by k a^2 e cos^2 2 theta - f a e
  // (2 - cos^2 2 theta) in the xx - yy component (f the compressive bond
  // force, k = F0/Rs = 1/2 its stiffness). Over the three bonds of a site,
  // with A = a^2 sqrt(3)/2 per site: tau_xx - tau_yy = sqrt 3 e (k - 3 f / a),
  // so G = (sqrt 3 / 4)(k - 3 f / a) = (sqrt 3 / 4) k - (3/4) p.
  const fjt::Lattice lat = fjt::triangular_lattice(8, 6, 1.95);  // phi = 0.954, delta = 0.05
  CompressOptions o;
  o.protocol.set("compress");
  o.phi_end = 0.97;
  o.points = 2;
  o.shear_strain = 1e-5;
  const CompressResult r = protocol_on(lat.s, o);
  REQUIRE(r.steps.size() == 3);
  CHECK(std::isnan(r.steps[0].G));  // the start: not measured
  for (std::size_t k = 1; k < 3; ++k) {
    const double a = std::sqrt(2 * M_PI / (std::sqrt(3.0) * r.steps[k].phi)), f = (2 - a) / 2;
    CAPTURE(r.steps[k].phi);
    CHECK(r.steps[k].G == doctest::Approx(std::sqrt(3.0) / 4 * (0.5 - 3 * f / a)).epsilon(1e-6));
    CHECK(r.steps[k].G == doctest::Approx(std::sqrt(3.0) / 8 - 0.75 * r.steps[k].pressure).epsilon(1e-6));
  }
}

TEST_CASE("compress: the simple-shear modulus of the lattice by hand equals the pure-shear one") {
  // Simple shear x += g y of the same lattice (through Lees-Edwards images
  // at rest): a bond at angle theta contributes f_n r_x r_y / r to A
  // tau_xy; to first order in g its change is k a^2 g cos^2 sin^2 -
  // f a g (sin^2 - cos^2 sin^2) (f compressive). Over the three bonds
  // (sum cos^2 sin^2 = 3/8, sum sin^2 = 3/2) with A = a^2 sqrt(3)/2:
  // G = (sqrt 3 / 4)(k - 3 f / a), the pure-shear value (a triangular
  // lattice is isotropic).
  const fjt::Lattice lat = fjt::triangular_lattice(8, 6, 1.95);
  CompressOptions o;
  o.protocol.set("compress");
  o.phi_end = 0.97;
  o.points = 2;
  o.shear_strain = 1e-5;
  o.shear.set("simple");
  const CompressResult r = protocol_on(lat.s, o);
  REQUIRE(r.steps.size() == 3);
  for (std::size_t k = 1; k < 3; ++k) {
    const double a = std::sqrt(2 * M_PI / (std::sqrt(3.0) * r.steps[k].phi)), f = (2 - a) / 2;
    CAPTURE(r.steps[k].phi);
    CHECK(r.steps[k].G == doctest::Approx(std::sqrt(3.0) / 4 * (0.5 - 3 * f / a)).epsilon(1e-6));
  }
}

TEST_CASE("compress: stepped compression and decompression of the lattice follow the same states") {
  // Below touching the lattice carries no force (p = 0); above, the
  // pressure by hand at each step; decompressing retraces it (a lattice
  // has no history).
  const fjt::Lattice lat = fjt::triangular_lattice(8, 6, 1.95);  // phi = 0.9542
  CompressOptions o;
  o.protocol.set("decompress");
  o.phi_end = 0.85;
  o.points = 4;
  const CompressResult r = protocol_on(lat.s, o);
  REQUIRE(r.steps.size() == 5);
  for (const CompressStep& k : r.steps) {
    const double a = std::sqrt(2 * M_PI / (std::sqrt(3.0) * k.phi)), delta = 2 - a;
    CAPTURE(k.phi);
    if (delta > 0) CHECK(k.pressure == doctest::Approx(std::sqrt(3.0) * delta / (2 * a)).epsilon(1e-9));
    else CHECK(k.pressure == 0);
  }
  CHECK(r.steps.back().phi == doctest::Approx(0.85).epsilon(1e-14));
  CHECK(r.steps[1].stage == CompressStage::step);
}

TEST_CASE("bisect: random packings at their jamming point are isostatic, N_c = 2 (N' - 1) + 1") {
  // In a periodic box in 2D a packing at jamming has d N' - d + 1 = 2 N' - 1
  // contacts among its N' non-rattlers (the global translations removed,
  // one extra for the pressure): Z_c = 4 - 2/N'.
  CompressOptions o;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    CAPTURE(seed);
    const CompressResult r = protocol_on(random_box(64, seed), o);
    REQUIRE(r.bracketed);
    CHECK(r.unconverged == 0);
    CHECK(r.jammed.pressure > o.p_threshold);
    CHECK(r.phi_hi - r.phi_lo <= o.phi_tol);
    CHECK(r.excess_contacts == 0);
    CHECK(r.jammed.Z_nonrattler == doctest::Approx(4 - 2.0 / double(r.jammed.non_rattlers)).epsilon(1e-12));
    CHECK(r.phi_c > 0.80);  // 50:50 bidisperse at N = 64: 0.83 +- 0.01 (O'Hern et al. 2003)
    CHECK(r.phi_c < 0.86);
    // Every state the bisection left below phi_lo is unjammed, every one
    // at or above phi_hi jammed (the bracket is consistent).
    for (const CompressStep& k : r.steps) {
      if (k.stage != CompressStage::bisect) continue;
      if (k.phi <= r.phi_lo + 1e-15) CHECK(k.pressure <= o.p_threshold);
      if (k.phi >= r.phi_hi - 1e-15) CHECK(k.pressure > o.p_threshold);
    }
  }
}

TEST_CASE("compress and decompress reproduce the bisection's phi_c on its jammed packing") {
  // The bisection leaves the jammed packing at phi_hi. Compressed by 2e-4
  // and decompressed in steps of 1e-6, the same packing unjams (p falls to
  // the threshold) within a step of the bisection's phi_c: near phi_c the
  // pressure of one contact network is linear in phi - phi_c and vanishes
  // at it. (From the scene's packing instead, a compression in small
  // steps takes another path than the bisection's 0.01 steps and jams
  // elsewhere, by up to 0.01 at N = 64: docs/jamming.md.)
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    CAPTURE(seed);
    const Scene s = random_box(64, seed);
    Prepared pr = prepare_scene(s);
    CompressResult b, up, down;
    const CompressOptions bisect;
    run_protocol(pr.sys, s, bisect, b);
    REQUIRE(b.bracketed);
    CompressOptions o;
    o.protocol.set("compress");
    o.phi_end = b.phi_c + 2e-4;
    o.points = 1;
    run_protocol(pr.sys, s, o, up);
    CHECK(up.steps.back().pressure > 100 * bisect.p_threshold);
    o.protocol.set("decompress");
    o.phi_end = b.phi_c - 2e-4;
    o.points = 400;
    run_protocol(pr.sys, s, o, down);
    double unjammed = 0;
    for (const CompressStep& k : down.steps)
      if (k.pressure <= bisect.p_threshold) { unjammed = k.phi; break; }
    CHECK(std::abs(unjammed - b.phi_c) < 2e-6);
  }
}

TEST_CASE("compress above phi_c: p ~ (phi - phi_c)^1 for a harmonic packing") {
  // E ~ delta^2 gives p ~ delta ~ phi - phi_c: the slope of log p against
  // log (phi - phi_c) of one 64-disc packing over 1e-5 .. 1e-2, where its
  // contact network barely changes. (A small packing can also rearrange
  // into an unjammed state above its phi_c; the study counts those:
  // docs/jamming.md.)
  CompressOptions o;
  o.above_points = 7;
  o.above_min = 1e-5;
  o.above_max = 1e-2;
  const CompressResult r = protocol_on(random_box(64, 2), o);
  REQUIRE(r.bracketed);
  std::vector<double> x, y;
  for (const CompressStep& k : r.steps)
    if (k.stage == CompressStage::above) { x.push_back(std::log(k.phi - r.phi_c)); y.push_back(std::log(k.pressure)); }
  REQUIRE(x.size() == 7);
  CHECK(fit_line(x, y).slope == doctest::Approx(1.0).epsilon(0.05));
}

TEST_CASE("compress: the same bits at 1 and 2 threads") {
  const Scene s = random_box(300, 5);
  CompressOptions o;
  o.above_points = 3;
  auto at = [&](int threads) {
    const int saved = omp_get_max_threads();
    omp_set_num_threads(threads);
    const CompressResult r = protocol_on(s, o);
    omp_set_num_threads(saved);
    return r;
  };
  const CompressResult a = at(1), b = at(2);
  REQUIRE(a.steps.size() == b.steps.size());
  CHECK(a.phi_c == b.phi_c);
  for (std::size_t k = 0; k < a.steps.size(); ++k) {
    CHECK(a.steps[k].pressure == b.steps[k].pressure);
    CHECK(a.steps[k].iterations == b.steps[k].iterations);
    CHECK(a.steps[k].contacts == b.steps[k].contacts);
  }
}

TEST_CASE("compress: bad protocols are refused naming the field") {
  CompressOptions o;
  auto message = [&](const Scene& s) {
    try {
      check_compress(s, o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const Scene box = random_box(64, 1);
  o.protocol.set("compress");
  o.phi_end = 0.7;
  CHECK(message(box).find("compress.phi_end: got 0.7; compress: expected more than the packing's phi = 0.8") == 0);
  o.protocol.set("decompress");
  o.phi_end = 0.9;
  CHECK(message(box).find("compress.phi_end") == 0);
  o.phi_end = 0.5;
  CHECK(message(box).empty());
  o.protocol.set("bisect");
  CHECK(message(random_box(20, 1)).find("compress.phi_max: got 0.99") == 0);  // 20 discs: the box breaks the minimum image at phi 1.03
  o = CompressOptions{};
  const Scene channel = parse_scene_text(R"({"geometry": {"N": 100}, "forces": {"repulsion": {}}})", "test");
  CHECK(message(channel).find("domain.kind: got \"channel\"") == 0);
  const Scene driven = parse_scene_text(R"({"domain": {"kind": "periodic_box"}, "geometry": {"N": 100, "aspect": 1},
    "forces": {"repulsion": {}, "drive": {"mode": "body", "F_d": 0.1}}})", "test");
  CHECK(message(driven).find("forces.drive") == 0);
}

