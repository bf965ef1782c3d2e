// The regular (power) triangulation of the bubbles with CGAL, and the
// neighbour pairs it gives (include/foamjam/analysis/triangulation.hpp).
#include "foamjam/analysis/triangulation.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Regular_triangulation_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <utility>

namespace foamjam {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vbase = CGAL::Regular_triangulation_vertex_base_2<K>;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<std::uint32_t, K, Vbase>;
using Fb = CGAL::Regular_triangulation_face_base_2<K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using Regular = CGAL::Regular_triangulation_2<K, Tds>;
using WPoint = K::Weighted_point_2;
using Point = K::Point_2;

double wrap(double v, double L) {
  const double w = v - L * std::floor(v / L);
  return w >= L ? w - L : w;
}

// A vertex's info: the bubble's index << 1, | 1 for an image copy.
constexpr std::uint32_t kImage = 1;

}  // namespace

NeighbourEdges power_neighbours(const NeighbourInput& in) {
  NeighbourEdges out;
  if (in.n == 0) return out;
  std::vector<double> wx(in.n), wy(in.n);
  double rmax = 0;
  for (std::size_t i = 0; i < in.n; ++i) {
    wx[i] = wrap(in.x[i], in.Lx);
    wy[i] = in.periodic_y ? wrap(in.y[i], in.Ly) : in.y[i];
    rmax = std::max(rmax, in.r[i]);
  }
  // Images reach one period on each side at most, so the margin is capped
  // at the period: a box smaller than that is fully imaged already.
  double margin = 6 * rmax;
  std::vector<std::pair<WPoint, std::uint32_t>> pts;
  for (;;) {
    const double mx = std::min(margin, in.Lx), my = in.periodic_y ? std::min(margin, in.Ly) : 0.0;
    pts.clear();
    pts.reserve(in.n + in.n / 4);
    const int ylo = in.periodic_y ? -1 : 0, yhi = in.periodic_y ? 1 : 0;
    for (std::size_t i = 0; i < in.n; ++i) {
      const double w = in.r[i] * in.r[i];
      const auto info = std::uint32_t(i) << 1;
      for (int sy = ylo; sy <= yhi; ++sy)
        for (int sx = -1; sx <= 1; ++sx) {
          const double px = wx[i] + sx * in.Lx, py = wy[i] + sy * in.Ly;
          const bool image = sx != 0 || sy != 0;
          if (image && (px < -mx || px > in.Lx + mx)) continue;
          if (image && in.periodic_y && (py < -my || py > in.Ly + my)) continue;
          pts.emplace_back(WPoint(Point(px, py), w), info | (image ? kImage : 0));
        }
    }
    Regular rt;
    rt.insert(pts.begin(), pts.end());

    // The margin holds when no bubble beyond the imaged region could be in
    // conflict with a triangle touching a bubble in the box: a weighted
    // point q (weight <= rmax^2) conflicts with a face whose orthogonal
    // circle has centre c and squared radius P only if |c - q|^2 < P +
    // rmax^2.
    bool enough = true;
    const bool capped = mx >= in.Lx && (!in.periodic_y || my >= in.Ly);
    if (!capped) {
      for (auto f : rt.finite_face_handles()) {
        bool touches = false;
        for (int k = 0; k < 3; ++k) touches = touches || !(f->vertex(k)->info() & kImage);
        if (!touches) continue;
        const Point c = rt.weighted_circumcenter(f);
        const WPoint& p0 = f->vertex(0)->point();
        const double P = CGAL::to_double(CGAL::squared_distance(c, p0.point())) - CGAL::to_double(p0.weight());
        const double reach = std::sqrt(std::max(P, 0.0) + rmax * rmax);
        const double cx = CGAL::to_double(c.x()), cy = CGAL::to_double(c.y());
        if (cx - reach < -mx || cx + reach > in.Lx + mx) enough = false;
        if (in.periodic_y && (cy - reach < -my || cy + reach > in.Ly + my)) enough = false;
        if (!enough) break;
      }
    }
    if (!enough) {
      margin *= 2;
      continue;
    }

    out.margin = margin;
    std::size_t present = 0;
    for (auto v : rt.finite_vertex_handles()) present += !(v->info() & kImage);
    out.hidden = in.n - present;
    out.keys.clear();
    for (auto e : rt.finite_edges()) {
      const auto a = e.first->vertex(Regular::cw(e.second))->info();
      const auto b = e.first->vertex(Regular::ccw(e.second))->info();
      if ((a & kImage) && (b & kImage)) continue;  // a copy of an edge that touches the box
      const std::size_t ia = a >> 1, ib = b >> 1;
      if (ia == ib || ia >= in.n_counted || ib >= in.n_counted) continue;
      const std::uint64_t u = in.id[ia], v = in.id[ib];
      out.keys.push_back(u < v ? (u << 32 | v) : (v << 32 | u));
    }
    std::sort(out.keys.begin(), out.keys.end());
    out.keys.erase(std::unique(out.keys.begin(), out.keys.end()), out.keys.end());
    return out;
  }
}

EdgeChanges compare_edges(const std::vector<std::uint64_t>& prev, const std::vector<std::uint64_t>& cur) {
  EdgeChanges c;
  std::size_t u = 0, v = 0;
  while (u < prev.size() || v < cur.size()) {
    if (v == cur.size() || (u < prev.size() && prev[u] < cur[v])) { ++c.lost; ++u; }
    else if (u == prev.size() || cur[v] < prev[u]) { ++c.formed; ++v; }
    else { ++u; ++v; }
  }
  return c;
}

}  // namespace foamjam
