// Cell grid and Verlet list. Why sorted: bubbles that are close in space
// are close in memory after a rebuild, so the pair loop streams neighbours
// from cache. Why a full list: each bubble sums its own force in a fixed
// order (a gather), so no two threads ever write the same bubble and the sum
// does not depend on the thread count (docs/determinism.md).
#include "foamjam/geometry/neighbours.hpp"

#include <algorithm>
#include <array>

namespace foamjam {

void NeighbourList::build_grid(const Particles& p, const Box& box, double cell) {
  const std::size_t n = p.size();
  double ymin = p.y[0], ymax = p.y[0];
  for (std::size_t i = 1; i < n; ++i) {
    ymin = std::min(ymin, p.y[i]);
    ymax = std::max(ymax, p.y[i]);
  }
  ncx_ = std::max(1, static_cast<int>(box.Lx / cell));
  ncy_ = std::max(1, static_cast<int>((ymax - ymin) / cell));
  // Bubbles far apart in y (a sparse scene) must not make a huge grid.
  while (static_cast<double>(ncx_) * ncy_ > 4.0 * double(n) + 64) {
    ncx_ = std::max(1, ncx_ / 2);
    ncy_ = std::max(1, ncy_ / 2);
  }
  cwx_ = box.Lx / ncx_;
  y0_ = ymin;
  cwy_ = ymax > ymin ? (ymax - ymin) / ncy_ : cell;
  x_fastest_ = ncx_ <= ncy_;  // the shorter side runs fastest in memory
  const std::size_t ncell = std::size_t(ncx_) * ncy_;
  cell_of_.resize(n);
  cell_start_.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    int cx = static_cast<int>(box.wrap_x(p.x[i]) / cwx_);
    int cy = static_cast<int>((p.y[i] - y0_) / cwy_);
    cx = std::clamp(cx, 0, ncx_ - 1);
    cy = std::clamp(cy, 0, ncy_ - 1);
    const std::uint32_t c = x_fastest_ ? std::uint32_t(cy * ncx_ + cx) : std::uint32_t(cx * ncy_ + cy);
    cell_of_[i] = c;
    ++cell_start_[c + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_items_.resize(n);
  scratch_u32_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) cell_items_[scratch_u32_[cell_of_[i]]++] = std::uint32_t(i);
}

void NeighbourList::rebuild_sorted(Particles& p, const Box& box, double range, double skin) {
  const std::size_t n = p.size();
  for (std::size_t i = 0; i < p.n_mobile; ++i) p.x[i] = box.wrap_x(p.x[i]);
  double rmax = 0;
  for (double r : p.radius) rmax = std::max(rmax, r);
  build_grid(p, box, 2 * rmax + range + skin);
  // New order: mobile bubbles in cell order, then fixed ones in cell order.
  std::vector<std::uint32_t> perm;
  perm.reserve(n);
  for (std::uint32_t k : cell_items_) if (k < p.n_mobile) perm.push_back(k);
  for (std::uint32_t k : cell_items_) if (k >= p.n_mobile) perm.push_back(k);
  p.for_each_field([&](auto& field) {
    using T = typename std::decay_t<decltype(field)>::value_type;
    std::vector<T> tmp(n);
    for (std::size_t k = 0; k < n; ++k) tmp[k] = field[perm[k]];
    field.swap(tmp);
  });
  rebuild(p, box, range, skin);
}

void NeighbourList::rebuild(const Particles& p, const Box& box, double range, double skin) {
  skin_ = skin;
  double rmax = 0;
  for (double r : p.radius) rmax = std::max(rmax, r);
  build_grid(p, box, 2 * rmax + range + skin);
  fill(p, box, range + skin);
  x_ref_.assign(p.x.begin(), p.x.begin() + p.n_mobile);
  y_ref_.assign(p.y.begin(), p.y.begin() + p.n_mobile);
  built_ = true;
  ++builds_;
}

void NeighbourList::fill(const Particles& p, const Box& box, double extra) {
  const std::size_t n = p.size();
  offset_.assign(n + 1, 0);
  const int ncx = ncx_, ncy = ncy_;
  const bool xf = x_fastest_;
  auto cell_xy = [&](std::uint32_t c, int& cx, int& cy) {
    if (xf) { cy = int(c) / ncx; cx = int(c) % ncx; }
    else { cx = int(c) / ncy; cy = int(c) % ncy; }
  };
  auto cell_id = [&](int cx, int cy) {
    return xf ? std::uint32_t(cy * ncx + cx) : std::uint32_t(cx * ncy + cy);
  };
  // Stencil of cell c in a fixed order, periodic in x, without duplicates
  // (a grid only 1 or 2 cells wide would otherwise list a cell twice).
  auto stencil = [&](std::uint32_t c, std::array<std::uint32_t, 9>& out) {
    int cx, cy;
    cell_xy(c, cx, cy);
    int m = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      const int y = cy + dy;
      if (y < 0 || y >= ncy) continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = ((cx + dx) % ncx + ncx) % ncx;
        const std::uint32_t id = cell_id(x, y);
        bool dup = false;
        for (int k = 0; k < m; ++k) dup |= out[k] == id;
        if (!dup) out[m++] = id;
      }
    }
    return m;
  };
  const double* x = p.x.data();
  const double* y = p.y.data();
  const double* R = p.radius.data();
  const std::size_t nm = p.n_mobile;
  // visit(i, f): calls f(j) for each listed neighbour j of i, in list order.
  auto visit = [&](std::size_t i, auto&& f) {
    std::array<std::uint32_t, 9> st;
    const int m = stencil(cell_of_[i], st);
    const bool fi = i >= nm;
    for (int s = 0; s < m; ++s) {
      for (std::uint32_t k = cell_start_[st[s]]; k < cell_start_[st[s] + 1]; ++k) {
        const std::uint32_t j = cell_items_[k];
        if (j == i || (fi && j >= nm)) continue;
        const double dx = box.wrap_dx(x[i] - x[j]);
        const double dy = y[i] - y[j];
        const double cut = R[i] + R[j] + extra;
        if (dx * dx + dy * dy < cut * cut) f(j);
      }
    }
  };
#pragma omp parallel for schedule(static, 256)
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t c = 0;
    visit(i, [&](std::uint32_t) { ++c; });
    offset_[i + 1] = c;
  }
  for (std::size_t i = 0; i < n; ++i) offset_[i + 1] += offset_[i];
  index_.resize(offset_[n]);
#pragma omp parallel for schedule(static, 256)
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t k = offset_[i];
    visit(i, [&](std::uint32_t j) { index_[k++] = j; });
  }
}

double NeighbourList::max_displacement2(const Particles& p) const {
  double m = 0;
  const std::size_t nm = p.n_mobile;
  const double* x = p.x.data();
  const double* y = p.y.data();
  const double* xr = x_ref_.data();
  const double* yr = y_ref_.data();
  // max is exact in any order, so this reduction is deterministic.
#pragma omp parallel for reduction(max : m) schedule(static)
  for (std::size_t i = 0; i < nm; ++i) {
    const double dx = x[i] - xr[i], dy = y[i] - yr[i];
    m = std::max(m, dx * dx + dy * dy);
  }
  return m;
}

std::size_t NeighbourList::bytes() const {
  return 4 * (offset_.capacity() + index_.capacity() + cell_start_.capacity() + cell_items_.capacity() +
              cell_of_.capacity() + scratch_u32_.capacity()) +
         8 * (x_ref_.capacity() + y_ref_.capacity() + scratch_f64_.capacity());
}

}  // namespace foamjam
