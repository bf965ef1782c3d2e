// Topological neighbours from the power (radical) triangulation: a
// hand-worked four-bubble case where the weights decide the diagonal, a
// T1 swap counted as exactly one change, the six neighbours of every
// bubble of a triangular lattice on the torus, Euler's count on a random
// periodic packing, and invariance under a translation across the
// periodic boundaries.
#include <doctest/doctest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <tuple>
#include <utility>

#include "foamjam/analysis/analysis.hpp"
#include "foamjam/analysis/triangulation.hpp"
#include "foamjam/io/h5_read.hpp"
#include "foamjam/io/h5md.hpp"
#include "foamjam/model/system.hpp"
#include "foamjam/scene/scene.hpp"
#include "helpers.hpp"

using namespace foamjam;

namespace {

struct Config {
  std::vector<double> x, y, r;
  std::vector<std::uint32_t> id;
  void add(double px, double py, double pr) {
    x.push_back(px); y.push_back(py); r.push_back(pr); id.push_back(std::uint32_t(id.size()));
  }
  NeighbourEdges edges(double Lx, double Ly, bool periodic_y) const {
    NeighbourInput in;
    in.x = x.data(); in.y = y.data(); in.r = r.data(); in.id = id.data();
    in.n = in.n_counted = x.size();
    in.Lx = Lx; in.Ly = Ly; in.periodic_y = periodic_y;
    return power_neighbours(in);
  }
};

std::uint64_t key(std::uint64_t a, std::uint64_t b) { return a < b ? (a << 32 | b) : (b << 32 | a); }
bool has(const NeighbourEdges& e, std::uint64_t a, std::uint64_t b) {
  return std::binary_search(e.keys.begin(), e.keys.end(), key(a, b));
}

// A = (-1, 0), B = (0, 1.2), C = (1, 0), D = (0, -1.2) about (50, 10), in a
// box of 100 x 20 (far from the periodic ends). The diagonal AC is an edge
// of the regular triangulation unless D conflicts with the orthogonal
// circle of A, B, C: with weights a^2 on A, C and b^2 on B, D its centre is
// (0, k), k = (0.44 + a^2 - b^2) / 2.4, and D conflicts iff b^2 - a^2 > 0.44
// (worked in the comment of the test below).
Config rhombus(double a, double b) {
  Config c;
  c.add(49, 10, a);    // A = 0
  c.add(50, 11.2, b);  // B = 1
  c.add(51, 10, a);    // C = 2
  c.add(50, 8.8, b);   // D = 3
  return c;
}

}  // namespace

TEST_CASE("power triangulation: the weights decide the diagonal of a rhombus, as worked by hand") {
  // Power of D about the orthogonal circle of A, B, C: (1.2 + k)^2 - b^2
  // against the circle's 1 + k^2 - a^2; D conflicts when 1.44 + 2.4 k - b^2
  // < 1 - a^2, i.e. b^2 - a^2 > 0.44. Plain Delaunay (equal weights) keeps
  // AC, the shorter diagonal.
  for (const auto& [a, b, bd] : {std::tuple{0.8, 0.8, false}, std::tuple{0.8, 1.0, false},   // 0.36 < 0.44
                                 std::tuple{0.8, 1.1, true}, std::tuple{0.6, 1.0, true}}) {  // 0.57, 0.64 > 0.44
    CAPTURE(a);
    CAPTURE(b);
    const NeighbourEdges e = rhombus(a, b).edges(100, 20, false);
    CHECK(e.keys.size() == 5);  // the four sides and one diagonal
    CHECK(has(e, 0, 1)); CHECK(has(e, 1, 2)); CHECK(has(e, 2, 3)); CHECK(has(e, 3, 0));
    CHECK(has(e, 1, 3) == bd);
    CHECK(has(e, 0, 2) == !bd);
    CHECK(e.hidden == 0);
  }
  // A bubble can have no cell at all. A small one (r = 0.1) 0.5 from the
  // centre of one of r = 3 at (50, 15) beats it only beyond the radical
  // line x = 59.24, and a bubble of r = 1 at (55, 15) beats it everywhere
  // beyond x = 52.64: the small one is hidden.
  Config h = rhombus(0.8, 0.8);
  h.add(50, 15, 3.0);
  h.add(50.5, 15, 0.1);
  h.add(55, 15, 1.0);
  CHECK(h.edges(100, 20, false).hidden == 1);
}

TEST_CASE("neighbour changes: a T1 swap of four bubbles counts exactly one change, then none") {
  // The rhombus with equal radii, first long along x (diagonal BD, the
  // shorter), then long along y (diagonal AC): one pair stops being
  // neighbours (B-D), one starts (A-C).
  Scene s = fjt::scene_of(100, 20, {{48.8, 10, 1.0}, {50, 11, 1.0}, {51.2, 10, 1.0}, {50, 9, 1.0}},
                          R"({"repulsion": {}})");
  System sys = build_system(s);
  AnalysisSpec spec;
  spec.neighbour_changes = NeighbourChangesSpec{};
  spec.neighbour_changes->every = 1;
  auto an = build_analyses(spec, AnalysisContext{100, 20, 4, 0.01, 10});
  auto place = [&](std::uint32_t id, double x, double y) {
    for (std::size_t k = 0; k < sys.p.size(); ++k)
      if (sys.p.id[k] == id) { sys.p.x[k] = x; sys.p.y[k] = y; }
  };
  an[0]->sample(1, 0.01, sys, nullptr);
  place(0, 49, 10); place(1, 50, 11.2); place(2, 51, 10); place(3, 50, 8.8);
  an[0]->sample(2, 0.02, sys, nullptr);
  an[0]->sample(3, 0.03, sys, nullptr);
  const std::string path =
      (std::filesystem::temp_directory_path() / ("foamjam_test_" + std::to_string(getpid()) + "_t1.h5")).string();
  {
    H5mdWriter w(path, true, sys.domain.label(), sys.p, "{}");
    an[0]->write(w);
    w.finish("complete");
  }
  const auto lost = h5_read_doubles(path, "/analysis/neighbour_changes/lost");
  const auto formed = h5_read_doubles(path, "/analysis/neighbour_changes/formed");
  const auto changes = h5_read_doubles(path, "/analysis/neighbour_changes/changes");
  const auto pairs = h5_read_doubles(path, "/analysis/neighbour_changes/neighbour_pairs");
  REQUIRE(changes.size() == 2);
  CHECK(lost[0] == 1); CHECK(formed[0] == 1); CHECK(changes[0] == 1);
  CHECK(changes[1] == 0);
  CHECK(pairs[0] == 5); CHECK(pairs[1] == 5);
  CHECK(std::stod(h5_read_attr(path, "/analysis/neighbour_changes", "mean_changes")) == 0.5);
  std::filesystem::remove(path);
}

TEST_CASE("power triangulation on the torus: a triangular lattice gives six neighbours each, at any offset") {
  // 8 x 6 sites of spacing 2 fill Lx = 16, Ly = 6 sqrt(3) exactly; every
  // site's neighbours are its six lattice neighbours (through the periodic
  // boundaries too), 3 N pairs in all. The lattice is not degenerate (its
  // rhombi have angles 60 and 120 degrees, never cocircular).
  // With spacing 20 (a dilute lattice) the first image margin, 6 rmax =
  // 5.4, is too thin: the triangles at the box's edges have orthogonal
  // circles of radius ~11.5 reaching beyond it, so the build must double
  // the margin until they fit, and still stop short of imaging a whole
  // period.
  const int nx = 8, ny = 6;
  for (const double a : {2.0, 20.0})
  for (const auto& [ox, oy] : {std::pair{0.3, 0.2}, std::pair{15.9, 10.3}, std::pair{-7.7, 4.1}}) {
    const double Lx = nx * a, Ly = ny * a * std::sqrt(3.0) / 2;
    CAPTURE(a);
    CAPTURE(ox);
    CAPTURE(oy);
    Config c;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) c.add(ox + a * (i + 0.5 * (j % 2)), oy + j * a * std::sqrt(3.0) / 2, 0.9);
    const NeighbourEdges e = c.edges(Lx, Ly, true);
    if (a > 10) {
      CHECK(e.margin > 6 * 0.9);
      CHECK(e.margin < Ly);
    }
    CHECK(e.keys.size() == std::size_t(3 * nx * ny));
    auto site = [&](int i, int j) { return std::uint64_t(((j + ny) % ny) * nx + (i + nx) % nx); };
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int s = j % 2;  // odd rows sit half a spacing to the right
        CHECK(has(e, site(i, j), site(i + 1, j)));
        CHECK(has(e, site(i, j), site(i - 1 + s, j + 1)));
        CHECK(has(e, site(i, j), site(i + s, j + 1)));
      }
  }
}

TEST_CASE("power triangulation of a random periodic packing: 3 N pairs (Euler on the torus), unchanged by a shift") {
  // On a torus a triangulation of V vertices has exactly 3 V edges; a
  // missing or doubled pair across the boundaries would break the count.
  // Shifting every bubble by the same vector (across both boundaries)
  // changes no neighbour.
  Scene s = parse_scene_text(R"({"seed": 3, "domain": {"kind": "periodic_box"}, "geometry": {"N": 400, "phi": 0.9,
      "aspect": 1.5, "w": 0.75}, "forces": {"repulsion": {}}})", "test");
  System sys = build_system(s);
  Config c;
  for (std::size_t k = 0; k < sys.p.size(); ++k) {
    c.x.push_back(sys.p.x[k]); c.y.push_back(sys.p.y[k]); c.r.push_back(sys.p.radius[k]); c.id.push_back(sys.p.id[k]);
  }
  const double Lx = sys.domain.Lx, Ly = sys.domain.Ly;
  const NeighbourEdges e = c.edges(Lx, Ly, true);
  CHECK(e.hidden == 0);
  CHECK(e.keys.size() == 3 * sys.p.size());
  Config shifted = c;
  for (std::size_t k = 0; k < c.x.size(); ++k) { shifted.x[k] += 0.37 * Lx; shifted.y[k] -= 0.61 * Ly; }
  const NeighbourEdges f = shifted.edges(Lx, Ly, true);
  const EdgeChanges d = compare_edges(e.keys, f.keys);
  CHECK(d.lost == 0);
  CHECK(d.formed == 0);
  // compare_edges by hand.
  const EdgeChanges h = compare_edges({1, 3, 5, 7}, {1, 4, 5, 8, 9});
  CHECK(h.lost == 2);   // 3, 7
  CHECK(h.formed == 3); // 4, 8, 9
}
