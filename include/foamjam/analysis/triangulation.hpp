#pragma once
// Topological neighbours of the bubbles: the edges of the regular (power,
// or radical) Delaunay triangulation of the centres weighted by R_i^2,
// the dual of the radical Voronoi tessellation in which a foam's bubbles
// are cells (each point closer, in power distance |x - x_i|^2 - R_i^2,
// to its own centre than to any other). Two bubbles are neighbours when
// their cells share an edge; a T1 (neighbour swap of four bubbles) is one
// edge flip: one pair stops being neighbours, one starts.
//
// The triangulation is CGAL's Regular_triangulation_2 with exact
// predicates (Debian's libcgal-dev), compiled in one translation unit
// (src/analysis/triangulation.cpp) so that only it pays for the headers.
// Periodic directions are handled by image copies of the bubbles within a
// margin of each periodic boundary; the margin is checked after the build
// (every triangle touching a bubble in the box must have its orthogonal
// circle, grown by the largest radius, inside the imaged region, so no
// bubble outside it could change that triangle) and doubled until it
// holds.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace foamjam {

struct NeighbourInput {
  const double* x = nullptr;  // centres (x taken modulo Lx; y modulo Ly when periodic_y)
  const double* y = nullptr;
  const double* r = nullptr;  // radii: the weights are r^2
  const std::uint32_t* id = nullptr;
  std::size_t n = 0;          // all bubbles, fixed ones included (they bound the foam)
  std::size_t n_counted = 0;  // edges are kept only between two of [0, n_counted) (the mobile bubbles)
  double Lx = 1, Ly = 1;
  bool periodic_y = false;    // x is always periodic
};

struct NeighbourEdges {
  // Sorted, unique keys (id_lo << 32 | id_hi) of the edges between two
  // counted bubbles (a pair across a periodic boundary counted once).
  std::vector<std::uint64_t> keys;
  double margin = 0;      // the image margin the build settled on [<R>]
  std::size_t hidden = 0; // bubbles with no cell (a weighted point inside the others' power cells)
};

NeighbourEdges power_neighbours(const NeighbourInput& in);

// Pairs in `prev` and not in `cur` (lost) and the reverse (formed), both
// sorted unique key lists.
struct EdgeChanges {
  long lost = 0, formed = 0;
};
EdgeChanges compare_edges(const std::vector<std::uint64_t>& prev, const std::vector<std::uint64_t>& cur);

}  // namespace foamjam
