// The domain (geometry/domain.hpp): minimum image, containment, the wall
// bubbles and the sizing, checked against their definitions.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "foamjam/core/rng.hpp"
#include "foamjam/geometry/domain.hpp"

using namespace foamjam;

TEST_CASE("domain: the minimum image is odd to the bit and lands in [-Lx/2, Lx/2]") {
  const Domain d(37.3, 12.1);
  Rng rng(5);
  for (int k = 0; k < 20000; ++k) {
    const double dx = (rng.uniform() - 0.5) * 4 * d.Lx;
    const double a = d.wrap_dx(dx), b = d.wrap_dx(-dx);
    const double nb = -b;
    CHECK(std::memcmp(&a, &nb, sizeof a) == 0);
    CHECK(std::abs(a) <= 0.5 * d.Lx * (1 + 1e-15));
    // The image differs from dx by a whole number of periods.
    CHECK(std::abs((dx - a) / d.Lx - std::round((dx - a) / d.Lx)) < 1e-12);
    // The float form used by the neighbour search agrees to float precision.
    const float af = Domain::min_image(float(dx), float(d.Lx), float(1.0 / d.Lx));
    CHECK(std::abs(double(af) - a) < 1e-4 * d.Lx);
    const double w = d.wrap_x(dx);
    CHECK(w >= 0);
    CHECK(w < d.Lx);
  }
}

TEST_CASE("domain: a centre on or beyond a wall line, or not a number, has escaped") {
  const Domain d(10, 5);
  CHECK_FALSE(d.escaped(2.5));
  CHECK_FALSE(d.escaped(1e-12));
  CHECK(d.escaped(0.0));
  CHECK(d.escaped(5.0));
  CHECK(d.escaped(-1.0));
  CHECK(d.escaped(std::nan("")));
  CHECK(d.escape_reason(6.0).find("escaped the channel") != std::string::npos);
  CHECK(d.mid_y() == 2.5);
}

TEST_CASE("domain: wall rows cover the period without a gap, on the wall lines, with fresh ids") {
  for (const double r : {1.0, 0.7, 1.3}) {
    const Domain d(23.5, 8.0);
    Particles p;
    p.resize(3);
    p.n_mobile = 3;
    for (std::uint32_t i = 0; i < 3; ++i) p.id[i] = 10 + i;
    d.append_wall_bubbles(p, r);
    const std::size_t nw = (p.size() - 3) / 2;
    CHECK(nw == std::size_t(std::ceil(d.Lx / (2 * r))));
    for (std::size_t k = 0; k < nw; ++k) {
      const std::size_t lo = 3 + k, hi = 3 + nw + k;
      CHECK(p.y[lo] == d.wall_lo());
      CHECK(p.y[hi] == d.wall_hi());
      CHECK(p.radius[lo] == r);
      CHECK(p.id[lo] == 13 + k);
      // Neighbours (periodic) at most 2 r apart: touching or overlapping.
      const std::size_t next = 3 + (k + 1) % nw;
      CHECK(std::abs(d.wrap_dx(p.x[next] - p.x[lo])) <= 2 * r * (1 + 1e-12));
    }
  }
}

TEST_CASE("domain: sized for a gas area at phi, it holds that gas area at phi") {
  const double gas = M_PI * 1000 * (1 + 0.75 * 0.75 / 6), phi = 0.95, aspect = 3;
  const Domain d = Domain::sized_for(gas, phi, aspect);
  CHECK(d.Lx / d.Ly == doctest::Approx(aspect).epsilon(1e-14).scale(0));
  CHECK(d.gas_area(phi) == doctest::Approx(gas).epsilon(1e-14).scale(0));
}

TEST_CASE("floor_exact is std::floor bit for bit (the periodic wrap depends on it)") {
  // Uniform values, half-integers (nearbyint rounds them to even), the
  // neighbours of integers, random bit patterns (NaN, inf, subnormals, huge
  // values), and signed zeros.
  std::uint64_t st = 0x9e3779b97f4a7c15ull;
  auto next = [&] { st ^= st << 13; st ^= st >> 7; st ^= st << 17; return st; };
  long mismatches = 0, checked = 0;
  auto check = [&](double v) {
    const double a = std::floor(v), b = floor_exact(v);
    ++checked;
    if (std::isnan(a) && std::isnan(b)) return;
    if (std::memcmp(&a, &b, sizeof a) != 0) ++mismatches;
  };
  check(0.0); check(-0.0); check(0.5); check(-0.5); check(1.5); check(-1.5); check(2.5); check(-2.5);
  for (int k = 0; k < 1000000; ++k) {
    const double u = double(next() >> 11) * 0x1p-53;
    const double n = double(std::int64_t(next() % 2001) - 1000);
    check(2000 * u - 1000);
    check(n + 0.5);
    check(n - 0.5);
    check(std::nextafter(n, 1e300));
    check(std::nextafter(n, -1e300));
    std::uint64_t bits = next();
    double r;
    std::memcpy(&r, &bits, sizeof r);
    check(r);
  }
  CHECK(checked == 6000008);
  CHECK(mismatches == 0);
}
