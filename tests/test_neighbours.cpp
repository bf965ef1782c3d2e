// The neighbour list (geometry/neighbours.hpp): complete while bubbles
// move, its layout (each pair once, grouped, strips of whole groups), the
// same at any thread count, and the threads' ownership of it.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <set>

#include "foamjam/integrators/integrator.hpp"
#include "helpers.hpp"

using namespace foamjam;

TEST_CASE("the list stays complete while bubbles move: sorted and unsorted rebuilds") {
  // Fast random velocities force many rebuilds within 200 steps; between
  // sorts (sort_every = 4) the list is rebuilt without reordering. After
  // every step the forces must still equal the O(N^2) reference.
  fjt::Dense d = fjt::dense("hard");
  d.sys.sort_every = 4;
  for (std::size_t i = 0; i < d.sys.p.n_mobile; ++i) { d.sys.p.vx[i] *= 20; d.sys.p.vy[i] *= 20; }
  auto integ = make_integrator(d.s);
  const long b0 = d.sys.nl.builds();
  double worst = 0;
  for (int k = 0; k < 200; ++k) {
    REQUIRE_FALSE(integ->step(d.sys, false).bad);
    if (k % 10 != 9) continue;
    d.sys.compute_forces(false);
    fjt::Ref r = fjt::reference_forces(d.s, d.sys);
    for (std::size_t i = 0; i < d.sys.p.size(); ++i)
      worst = std::max({worst, std::abs(d.sys.p.fx[i] - r.fx[i]), std::abs(d.sys.p.fy[i] - r.fy[i])});
  }
  const long builds = d.sys.nl.builds() - b0;
  INFO("rebuilds: " << builds);
  CHECK(builds >= 8);  // sorted and unsorted builds both happened
  CHECK(worst < 1e-11);
  for (std::size_t i = 0; i < d.sys.p.n_mobile; ++i) {  // x stays wrapped into the box (within a skin)
    CHECK(d.sys.p.x[i] >= -d.sys.skin);
    CHECK(d.sys.p.x[i] < d.sys.domain.Lx + d.sys.skin);
  }
}

TEST_CASE("the list's layout: each pair once, grouped by i, strips of whole groups, the same at any thread count") {
  // An independent walk over the list after a sorted build and after an
  // in-place one (bubbles moved, memory order kept).
  fjt::Dense d = fjt::dense("hard");
  NeighbourList& nl = d.sys.nl;
  for (int pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      for (std::size_t i = 0; i < d.sys.p.n_mobile; ++i) d.sys.p.x[i] += 0.05 * double(i % 7);
      d.sys.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now);
    }
    const auto* pi = nl.pair_i();
    const auto* pj = nl.pair_j();
    const std::size_t np = nl.pairs();
    REQUIRE(np > 0);
    REQUIRE(nl.strips() >= 2);  // the scene is wide enough to have strips
    CHECK(nl.strip_begin(0) == 0);
    CHECK(nl.strip_begin(nl.strips()) == np);
    const auto& p = d.sys.p;
    bool ok = true;
    std::set<std::pair<std::uint32_t, std::uint32_t>> seen;
    std::set<std::uint32_t> listing;  // a bubble's pairs are one run (group)
    for (int st = 0; st < nl.strips(); ++st) {
      const std::uint32_t q0 = nl.strip_begin(st), q1 = nl.strip_begin(st + 1);
      REQUIRE(q0 <= q1);
      // A strip's listing bubbles are its own items, in item order.
      std::vector<std::uint32_t> mine(nl.items() + nl.strip_items_begin(st), nl.items() + nl.strip_items_begin(st + 1));
      std::size_t at = 0;
      for (std::uint32_t q = q0; q < q1; ++q) {
        const std::uint32_t i = pi[q], j = pj[q];
        if (q == q0 || pi[q - 1] != i) {
          ok &= listing.insert(i).second;
          while (at < mine.size() && mine[at] != i) ++at;
          ok &= at < mine.size();
        }
        ok &= i != j && !(p.is_fixed(i) && p.is_fixed(j));
        ok &= seen.insert({std::min(i, j), std::max(i, j)}).second;
      }
    }
    CHECK(ok);
    // Every pair within reach is listed.
    const double reach = d.sys.ff.params().range;
    std::size_t within = 0, missing = 0;
    for (std::uint32_t i = 0; i < p.size(); ++i)
      for (std::uint32_t j = i + 1; j < p.size(); ++j) {
        if (p.is_fixed(i) && p.is_fixed(j)) continue;
        const double dx = d.sys.domain.wrap_dx(p.x[i] - p.x[j]), dy = p.y[i] - p.y[j];
        if (std::hypot(dx, dy) >= p.radius[i] + p.radius[j] + reach) continue;
        ++within;
        missing += seen.count({i, j}) == 0;
      }
    CHECK(within > 500);
    CHECK(missing == 0);
    // The same list built by the other thread count (the build splits the strips).
    const std::vector<std::uint32_t> i1(pi, pi + np), j1(pj, pj + np);
    const int before = omp_get_max_threads();
    omp_set_num_threads(before == 1 ? 2 : 1);
    d.sys.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now);
    omp_set_num_threads(before);
    CHECK(std::vector<std::uint32_t>(nl.pair_i(), nl.pair_i() + nl.pairs()) == i1);
    CHECK(std::vector<std::uint32_t>(nl.pair_j(), nl.pair_j() + nl.pairs()) == j1);
  }
}

TEST_CASE("ownership: owned() tiles strips, items and mobile bubbles; a skewed load moves the cut, never the bits") {
  const Scene s = parse_scene_text(
      R"({"seed": 3, "geometry": {"N": 1500, "phi": 0.95, "aspect": 3, "w": 0.75},
          "forces": {"repulsion": {}, "attraction": {"alpha": 1.0}, "viscous": {}, "viscous_extended": {}, "drive": {"F_d": 0.5}},
          "dynamics": {"dt": 0.01, "mass": 0.1}, "prepare": {"tolerance": 1e-3}})",
      "ownership test");
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  Prepared pr = prepare_scene(s);
  for (int k = 0; k < 200; ++k) REQUIRE_FALSE(pr.integrator->step(pr.sys, false).bad);
  System& sys = pr.sys;
  sys.refresh_neighbours(System::ListOrder::sort_when_due, System::ListRebuild::now);
  if (sys.nl.builds_since_sort() != 0) sys.nl.rebuild_sorted(sys.p, sys.domain, sys.ff.params().range, sys.skin);
  const NeighbourList& nl = sys.nl;
  REQUIRE(nl.strips() >= 8);
  const std::uint32_t nitems = std::uint32_t(sys.p.size()), nm = std::uint32_t(sys.p.n_mobile);
  for (int n = 1; n <= 4; ++n) {
    int u = 0;
    std::uint32_t k = 0, m = 0;
    for (int t = 0; t < n; ++t) {
      const NeighbourList::Owned o = nl.owned(t, n);
      CAPTURE(n); CAPTURE(t);
      CHECK(o.u0 == u); CHECK(o.k0 == k); CHECK(o.m0 == m);
      CHECK(o.k0 == nl.strip_items_begin(2 * o.u0));
      CHECK(o.k1 == nl.strip_items_begin(2 * o.u1));
      // Right after a sorted build the index range is exactly the owned
      // strips' mobile bubbles.
      std::uint32_t lo = nm, hi = 0, count = 0;
      for (std::uint32_t q = o.k0; q < o.k1; ++q) {
        const std::uint32_t i = nl.items()[q];
        if (i < nm) { lo = std::min(lo, i); hi = std::max(hi, i + 1); ++count; }
      }
      CHECK(count == o.m1 - o.m0);
      if (count > 0) { CHECK(lo == o.m0); CHECK(hi == o.m1); }
      u = o.u1; k = o.k1; m = o.m1;
    }
    CHECK(u == nl.strips() / 2); CHECK(k == nitems); CHECK(m == nm);
  }
  // A thread reported twice as busy gets less work at the next build.
  const std::uint64_t h1 = [&] {
    System a = sys;
    a.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now);  // the same build history as b below
    auto integ = make_integrator(s);
    a.compute_forces(false);
    for (int q = 0; q < 300; ++q) REQUIRE_FALSE(integ->step(a, false).bad);
    return fjt::state_hash(a);
  }();
  omp_set_num_threads(2);
  System b = sys;
  const std::uint32_t even_k1 = b.nl.owned(0, 2).k1;
  BusySlot* busy = b.nl.busy_slots(2);
  busy[0].seconds = 0.2;
  busy[1].seconds = 0.1;
  b.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now);
  CHECK(b.nl.owned(0, 2).k1 < even_k1);
  auto integ = make_integrator(s);
  b.compute_forces(false);
  for (int q = 0; q < 300; ++q) REQUIRE_FALSE(integ->step(b, false).bad);
  CHECK(fjt::state_hash(b) == h1);
  // Between builds too: the reference integrator's steps in one region
  // (advance) let the balance decide between two steps, so a thread slowed
  // by the host loses work within a step, not at the next build.
  {
    System c = sys;
    c.refresh_neighbours(System::ListOrder::keep, System::ListRebuild::now);
    auto ic = make_integrator(s);
    c.compute_forces(false);
    const long builds = c.nl.builds();
    const std::uint32_t k1 = c.nl.owned(0, 2).k1;
    BusySlot* bs = c.nl.busy_slots(2);
    bs[0].seconds = 0.1;  // thread 1 reported twice as fast
    bs[1].seconds = 0.05;
    long done = 0;
    REQUIRE_FALSE(ic->advance(c, 2, done).bad);
    REQUIRE(c.nl.builds() == builds);  // no build in between: the move happened between the steps
    CHECK(c.nl.owned(0, 2).k1 < k1);
    REQUIRE_FALSE(ic->advance(c, 298, done).bad);
    CHECK(fjt::state_hash(c) == h1);
  }
  omp_set_num_threads(saved);
}
