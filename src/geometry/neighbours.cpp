// Cell grid, strips and half Verlet list. Why sorted: bubbles close in space
// are close in memory after a rebuild, so the pair loop streams neighbours
// from cache. Why a half list in coloured strips: each pair is evaluated
// once and applied to both bubbles (Newton's third law exactly), while no
// two threads ever write the same bubble and every sum has a fixed order.
#include "foamjam/geometry/neighbours.hpp"

#include <algorithm>
#include <array>

#include "foamjam/core/parallel.hpp"

namespace foamjam {
namespace {

// ok[u] = 1 when item it[u] is a listed neighbour candidate of bubble i:
// within the cutoff, not a fixed-fixed pair, and (for the first own_len
// items, i's own cell) after i.
// A separate function with restrict pointers and no loop-carried state so
// the compiler vectorises it (gathers of x, y, R; with AVX-512 eight
// candidates at a time).
void candidate_mask(const std::uint32_t* __restrict it, std::uint32_t len, const double* __restrict x,
                    const double* __restrict y, const double* __restrict R, double xi, double yi, double ri,
                    double Lx, double inv_Lx, std::uint32_t ii, std::uint32_t unm, bool fi, std::uint32_t own_len,
                    std::uint32_t* __restrict ok) {
  for (std::uint32_t u = 0; u < len; ++u) {
    const std::uint32_t j = it[u];
    double dx = xi - x[j];
    dx -= Lx * std::nearbyint(dx * inv_Lx);
    const double dy = yi - y[j];
    const double cut = ri + R[j];
    ok[u] = std::uint32_t(dx * dx + dy * dy < cut * cut) & std::uint32_t(!(fi & (j >= unm))) &
            std::uint32_t((u >= own_len) | (j > ii));
  }
}

}  // namespace

void NeighbourList::build_grid(const Particles& p, const Box& box, double cell) {
  const std::size_t n = p.size();
  const double* py = p.y.data();
  const double ymax = py[0] + parallel_max(n, [&](std::size_t i) { return py[i] - py[0]; });
  const double ymin = py[0] - parallel_max(n, [&](std::size_t i) { return py[0] - py[i]; });
  ncx_ = std::max(1, static_cast<int>(box.Lx / cell));
  ncy_ = std::max(1, static_cast<int>((ymax - ymin) / cell));
  // Bubbles far apart in y (a sparse scene) must not make a huge grid.
  while (static_cast<double>(ncx_) * ncy_ > 4.0 * double(n) + 64) {
    if (ncy_ > 1) ncy_ = std::max(1, ncy_ / 2);
    else ncx_ = std::max(1, ncx_ / 2);
  }
  cwx_ = box.Lx / ncx_;
  y0_ = ymin;
  cwy_ = ymax > ymin ? (ymax - ymin) / ncy_ : cell;
  // Cells in x-major order (cx slowest), so a strip of columns is one
  // contiguous range of cells.
  const std::size_t ncell = std::size_t(ncx_) * ncy_;
  cell_of_.resize(n);
  cell_start_.assign(ncell + 1, 0);
  parallel_for(n, [&](std::size_t i) {
    int cx = static_cast<int>(box.wrap_x(p.x[i]) / cwx_);
    int cy = static_cast<int>((p.y[i] - y0_) / cwy_);
    cx = std::clamp(cx, 0, ncx_ - 1);
    cy = std::clamp(cy, 0, ncy_ - 1);
    cell_of_[i] = std::uint32_t(cx * ncy_ + cy);
  });
  for (std::size_t i = 0; i < n; ++i) ++cell_start_[cell_of_[i] + 1];
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_items_.resize(n);
  scratch_u32_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) cell_items_[scratch_u32_[cell_of_[i]]++] = std::uint32_t(i);
  // Strips: an even number of column groups (one strip below 4 columns).
  nstrips_ = ncx_ >= 4 ? (ncx_ & ~1) : 1;
  strip_items_.resize(std::size_t(nstrips_) + 1);
  for (int s = 0; s <= nstrips_; ++s) {
    const int cx = int((long(s) * ncx_) / nstrips_);
    strip_items_[std::size_t(s)] = cell_start_[std::size_t(cx) * ncy_];
  }
}

void NeighbourList::rebuild_sorted(Particles& p, const Box& box, double range, double skin) {
  const std::size_t n = p.size();
  parallel_for(p.n_mobile, [&](std::size_t i) { p.x[i] = box.wrap_x(p.x[i]); });
  double rmax = 0;
  for (double r : p.radius) rmax = std::max(rmax, r);
  build_grid(p, box, 2 * rmax + range + skin);
  // New order: mobile bubbles in cell order, then fixed ones in cell order.
  std::vector<std::uint32_t>& perm = scratch_u32_;
  perm.clear();
  for (std::uint32_t k : cell_items_) if (k < p.n_mobile) perm.push_back(k);
  for (std::uint32_t k : cell_items_) if (k >= p.n_mobile) perm.push_back(k);
  p.for_each_field([&](auto& field) {
    using T = typename std::decay_t<decltype(field)>::value_type;
    if constexpr (sizeof(T) == 8) {
      scratch_f64_.resize(n);
      double* tmp = scratch_f64_.data();
      parallel_for(n, [&](std::size_t k) { tmp[k] = field[perm[k]]; });
      field.swap(scratch_f64_);
    } else {
      std::vector<T> tmp(n);
      for (std::size_t k = 0; k < n; ++k) tmp[k] = field[perm[k]];
      field.swap(tmp);
    }
  });
  // The grid of the new order is the same grid relabelled: within a cell
  // the old items were ascending (mobile before fixed) and the permutation
  // keeps that order, so item k becomes inv[item k]. Cells and strips are
  // unchanged.
  pos_.resize(n);
  for (std::size_t k = 0; k < n; ++k) pos_[perm[k]] = std::uint32_t(k);  // inverse permutation
  count_.resize(n);
  for (std::size_t k = 0; k < n; ++k) count_[pos_[k]] = cell_of_[k];
  cell_of_.swap(count_);
  for (auto& it : cell_items_) it = pos_[it];
  finish_build(p, box, range, skin);
  sorted_at_ = builds_;
}

void NeighbourList::rebuild(const Particles& p, const Box& box, double range, double skin) {
  double rmax = 0;
  for (double r : p.radius) rmax = std::max(rmax, r);
  build_grid(p, box, 2 * rmax + range + skin);
  finish_build(p, box, range, skin);
}

void NeighbourList::finish_build(const Particles& p, const Box& box, double range, double skin) {
  skin_ = skin;
  fill(p, box, range + skin);
  x_ref_.assign(p.x.begin(), p.x.begin() + p.n_mobile);
  y_ref_.assign(p.y.begin(), p.y.begin() + p.n_mobile);
  built_ = true;
  ++builds_;
}

void NeighbourList::fill(const Particles& p, const Box& box, double extra) {
  const std::size_t n = p.size();
  const int ncx = ncx_, ncy = ncy_;
  // Forward stencil of cell (cx, cy): the cell itself (later items only),
  // (cx, cy+1), and (cx+1, cy-1..cy+1) with periodic cx. Cells are in
  // x-major order, so the stencil is two contiguous ranges of items: the own
  // column's cells cy..cy+1 and the next column's cy-1..cy+1. A grid of one
  // or two columns must not meet the same column pair twice.
  auto stencil = [&](std::uint32_t c, std::array<std::uint32_t, 4>& out) {
    const int cx = int(c) / ncy, cy = int(c) % ncy;
    out[0] = cell_start_[c];
    out[1] = cell_start_[std::size_t(cx * ncy + std::min(cy + 1, ncy - 1)) + 1];
    const bool next_col = ncx >= 3 || (ncx == 2 && cx == 0);
    if (!next_col) return 1;
    const int nx = (cx + 1) % ncx;
    out[2] = cell_start_[std::size_t(nx * ncy + std::max(cy - 1, 0))];
    out[3] = cell_start_[std::size_t(nx * ncy + std::min(cy + 1, ncy - 1)) + 1];
    return 2;
  };
  const double* x = p.x.data();
  const double* y = p.y.data();
  const double* R = p.radius.data();
  const std::size_t nm = p.n_mobile;
  std::size_t max_cell = 1;
  for (std::size_t c = 0; c + 1 < cell_start_.size(); ++c)
    max_cell = std::max<std::size_t>(max_cell, cell_start_[c + 1] - cell_start_[c]);
  // collect(i, buf, ok): i's half-neighbours into buf in list order;
  // returns the count. Two phases per stencil range: a branch-free distance
  // test over the range's items into ok[] (no loop-carried dependency, so
  // the compiler vectorises it), then a compaction. Within a cell the items
  // are ascending (mobile before fixed, both in index order), so "items
  // after i in its own cell" is exactly "items j > i": no search for i's slot.
  auto collect = [&](std::size_t i, std::uint32_t* buf, std::uint32_t* ok) {
    std::array<std::uint32_t, 4> st;
    const std::uint32_t c = cell_of_[i];
    const int m = stencil(c, st);
    const bool fi = i >= nm;
    const double xi = x[i], yi = y[i], ri = R[i] + extra;
    const std::uint32_t* items = cell_items_.data();
    const std::uint32_t ii = std::uint32_t(i), unm = std::uint32_t(nm);
    const double Lx = box.Lx, inv_Lx = box.inv_Lx;
    std::uint32_t cnt = 0;
    for (int s = 0; s < m; ++s) {
      const std::uint32_t k0 = st[2 * s], len = st[2 * s + 1] - k0;
      const std::uint32_t* it = items + k0;
      // In the first range, the own cell's items are subject to j > i.
      const std::uint32_t own_len = s == 0 ? cell_start_[c + 1] - k0 : 0;
      candidate_mask(it, len, x, y, R, xi, yi, ri, Lx, inv_Lx, ii, unm, fi, own_len, ok);
      for (std::uint32_t u = 0; u < len; ++u) {
        buf[cnt] = it[u];
        cnt += ok[u];
      }
    }
    return cnt;
  };
  // One distance pass: each thread collects the half-neighbours of a fixed
  // contiguous range of bubbles into its own buffer, in bubble order. Then
  // the pairs are laid out strip by strip (in cell-item order) and copied.
  // The layout depends only on the counts, never on the thread count.
  count_.resize(n);
  pos_.resize(n);
  const int nt = one_thread() ? 1 : omp_get_max_threads();
  if (int(thread_pairs_.size()) < nt) thread_pairs_.resize(std::size_t(nt));
  auto range_of = [&](int t) { return std::pair<std::size_t, std::size_t>(n * std::size_t(t) / std::size_t(nt), n * std::size_t(t + 1) / std::size_t(nt)); };
  auto collect_range = [&](int t) {
    std::vector<std::uint32_t> buf(5 * max_cell + 1);
    std::vector<std::uint32_t> ok(3 * max_cell + 1);
    // A thread-local vector while filling: the vector headers of
    // thread_pairs_ share a cache line, and writing them from two threads
    // made this loop scale 1.4x instead of 2x.
    std::vector<std::uint32_t> out;
    out.swap(thread_pairs_[std::size_t(t)]);
    out.clear();
    const auto [a, b] = range_of(t);
    for (std::size_t i = a; i < b; ++i) {
      const std::uint32_t cnt = collect(i, buf.data(), ok.data());
      count_[i] = cnt;
      out.insert(out.end(), buf.begin(), buf.begin() + cnt);
    }
    out.swap(thread_pairs_[std::size_t(t)]);
  };
  auto copy_range = [&](int t) {
    const auto& in = thread_pairs_[std::size_t(t)];
    const auto [a, b] = range_of(t);
    std::size_t lo = 0;
    for (std::size_t i = a; i < b; ++i) {
      const std::uint32_t q = pos_[i], cnt = count_[i];
      for (std::uint32_t u = 0; u < cnt; ++u) { pi_[q + u] = std::uint32_t(i); pj_[q + u] = in[lo + u]; }
      lo += cnt;
    }
  };
  if (nt == 1) collect_range(0);
  else {
#pragma omp parallel num_threads(nt)
    collect_range(omp_get_thread_num());
  }
  strip_pairs_.assign(std::size_t(nstrips_) + 1, 0);
  std::uint32_t total = 0;
  for (int st = 0; st < nstrips_; ++st) {
    strip_pairs_[std::size_t(st)] = total;
    for (std::uint32_t k = strip_items_[std::size_t(st)]; k < strip_items_[std::size_t(st) + 1]; ++k) {
      const std::uint32_t i = cell_items_[k];
      pos_[i] = total;
      total += count_[i];
    }
  }
  strip_pairs_[std::size_t(nstrips_)] = total;
  pi_.resize(total);
  pj_.resize(total);
  if (nt == 1) copy_range(0);
  else {
#pragma omp parallel num_threads(nt)
    copy_range(omp_get_thread_num());
  }
}

Top2 NeighbourList::max_displacements2(const Particles& p) const {
  const double* x = p.x.data();
  const double* y = p.y.data();
  const double* xr = x_ref_.data();
  const double* yr = y_ref_.data();
  return parallel_top2(p.n_mobile, [&](std::size_t i) {
    const double dx = x[i] - xr[i], dy = y[i] - yr[i];
    return dx * dx + dy * dy;
  });
}

bool NeighbourList::needs_rebuild(const Particles& p) const {
  if (!built_) return true;
  return !valid_for_squared(max_displacements2(p));
}

void NeighbourList::state(StateIO& a) {
  a.io("nl.pi", pi_); a.io("nl.pj", pj_); a.io("nl.strip_pairs", strip_pairs_);
  a.io("nl.strip_items", strip_items_); a.io("nl.nstrips", nstrips_);
  a.io("nl.x_ref", x_ref_); a.io("nl.y_ref", y_ref_);
  a.io("nl.cell_start", cell_start_); a.io("nl.cell_items", cell_items_); a.io("nl.cell_of", cell_of_);
  a.io("nl.ncx", ncx_); a.io("nl.ncy", ncy_); a.io("nl.y0", y0_); a.io("nl.cwx", cwx_); a.io("nl.cwy", cwy_);
  a.io("nl.skin", skin_); a.io("nl.built", built_); a.io("nl.builds", builds_); a.io("nl.sorted_at", sorted_at_);
  // pos_, count_, thread_pairs_ and the scratch vectors are rebuilt by the
  // next build; they carry nothing between builds.
}

std::size_t NeighbourList::bytes() const {
  std::size_t tp = 0;
  for (const auto& v : thread_pairs_) tp += v.capacity();
  return 4 * (pi_.capacity() + pj_.capacity() + pos_.capacity() + count_.capacity() + tp + cell_start_.capacity() + cell_items_.capacity() +
              cell_of_.capacity() + scratch_u32_.capacity() + strip_pairs_.capacity() + strip_items_.capacity()) +
         8 * (x_ref_.capacity() + y_ref_.capacity() + scratch_f64_.capacity());
}

}  // namespace foamjam
