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

// ok[u] = 1 when the bubble at cell-ordered position u of a stencil range
// is a listed neighbour candidate of bubble i: within the cutoff (tested
// on the cell-ordered float copies, contiguous loads, sixteen at a time
// with AVX-512) and not a fixed-fixed pair. A separate function with
// restrict pointers and no loop-carried state, so the compiler vectorises
// it.
void candidate_mask(const float* __restrict cx, const float* __restrict cy, const float* __restrict cr,
                    const std::uint32_t* __restrict it, std::uint32_t len, float xi, float yi, float ri, float Lx,
                    float inv_Lx, std::uint32_t unm, bool fi, std::uint32_t* __restrict ok) {
  for (std::uint32_t u = 0; u < len; ++u) {
    float dx = xi - cx[u];
    dx -= Lx * std::nearbyint(dx * inv_Lx);
    const float dy = yi - cy[u];
    const float cut = ri + cr[u];
    ok[u] = std::uint32_t(dx * dx + dy * dy < cut * cut) & std::uint32_t(!(fi & (it[u] >= unm)));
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
  // The grid of the new order is the same grid relabelled: new bubble k
  // lies in cell cell_of_[perm[k]], and within a cell the new indices
  // ascend (mobile before fixed, each in the old item order), so a
  // counting sort over k in the same cells gives the new cell_items_.
  // Cells and strips are unchanged.
  cnt_.resize(n);
  for (std::size_t k = 0; k < n; ++k) cnt_[k] = cell_of_[perm[k]];
  cell_of_.swap(cnt_);
  perm.assign(cell_start_.begin(), cell_start_.end() - 1);  // per-cell cursor
  for (std::size_t k = 0; k < n; ++k) cell_items_[perm[cell_of_[k]]++] = std::uint32_t(k);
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
  const std::size_t ncell = std::size_t(ncx) * ncy;
  const double* x = p.x.data();
  const double* y = p.y.data();
  const double* R = p.radius.data();
  const std::uint32_t unm = std::uint32_t(p.n_mobile);
  const std::uint32_t* items = cell_items_.data();
  const std::uint32_t* start = cell_start_.data();
  std::uint32_t max_cell = 1;
  for (std::size_t c = 0; c < ncell; ++c) max_cell = std::max(max_cell, start[c + 1] - start[c]);
  // The candidate test runs in single precision on cell-ordered copies,
  // widened by a tolerance far above its rounding error (coordinates up to
  // Lx + Ly, relative error 2^-24 each): it may list a few pairs just
  // beyond the cutoff, never miss one inside it. A listed pair beyond
  // reach contributes an exact zero, so the forces do not depend on it.
  const float tol = float((box.Lx + box.Ly + 2 * extra) * 0x1p-19);
  fx_.resize(n); fy_.resize(n); fr_.resize(n);
  float* fx = fx_.data(); float* fy = fy_.data(); float* fr = fr_.data();
  const float fLx = float(box.Lx), finv = float(1.0 / box.Lx), fextra = float(extra) + tol;
  cnt_.resize(n);
  std::uint32_t* cnt = cnt_.data();
  const int nt = team_threads();
  if (int(thread_pairs_.size()) < nt) thread_pairs_.resize(std::size_t(nt));
  totals_.assign(std::size_t(nt) + 1, 0);
  strip_pairs_.assign(std::size_t(nstrips_) + 1, 0);
  // One parallel region, four phases: float copies; candidates per cell
  // into the thread's buffer; the list sized; the buffers copied in place.
  // Thread t owns the cells from the first one at or after item n t/nt,
  // so its pairs are one contiguous run of the final list, which is in
  // cell-item order for any thread count (the strips' layout).
  team_run([&](const Team& tm) {
    const auto [k0, k1] = tm.range(n);
    for (std::size_t k = k0; k < k1; ++k) {
      const std::uint32_t i = items[k];
      fx[k] = float(x[i]); fy[k] = float(y[i]); fr[k] = float(R[i]);
    }
    const std::size_t c0 = std::size_t(std::lower_bound(start, start + ncell, std::uint32_t(k0)) - start);
    const std::size_t c1 = std::size_t(std::lower_bound(start, start + ncell, std::uint32_t(k1)) - start);
    const std::size_t c_end = tm.t + 1 == tm.n ? ncell : c1;
    tm.sync();
    std::vector<std::uint32_t> buf(5 * std::size_t(max_cell) + 1), ok(3 * std::size_t(max_cell) + 1);
    // A thread-local vector while filling: the vector headers of
    // thread_pairs_ share a cache line, and writing them from two threads
    // made this loop scale 1.4x instead of 2x.
    std::vector<std::uint32_t> out;
    out.swap(thread_pairs_[std::size_t(tm.t)]);
    out.clear();
    for (std::size_t c = c0; c < c_end; ++c) {
      // Forward stencil of cell (cx, cy): the cell itself (later items
      // only), (cx, cy+1), and (cx+1, cy-1..cy+1) with periodic cx. Cells
      // are in x-major order, so it is two contiguous ranges of items. A
      // grid of one or two columns must not meet the same column pair
      // twice.
      const int cx = int(c) / ncy, cy = int(c) % ncy;
      const std::uint32_t a_end = start[std::size_t(cx * ncy + std::min(cy + 1, ncy - 1)) + 1];
      const bool next_col = ncx >= 3 || (ncx == 2 && cx == 0);
      const int nx = (cx + 1) % ncx;
      const std::uint32_t b0 = next_col ? start[std::size_t(nx * ncy + std::max(cy - 1, 0))] : 0;
      const std::uint32_t b1 = next_col ? start[std::size_t(nx * ncy + std::min(cy + 1, ncy - 1)) + 1] : 0;
      for (std::uint32_t k = start[c]; k < start[c + 1]; ++k) {
        const bool fi = items[k] >= unm;
        std::uint32_t m = 0;
        // Within a cell the items ascend, so "after i in its own cell" is
        // "after position k".
        const std::uint32_t ranges[2][2] = {{k + 1, a_end}, {b0, b1}};
        for (const auto& rg : ranges) {
          const std::uint32_t len = rg[1] - rg[0];
          candidate_mask(fx + rg[0], fy + rg[0], fr + rg[0], items + rg[0], len, fx[k], fy[k], fr[k] + fextra,
                         fLx, finv, unm, fi, ok.data());
          for (std::uint32_t u = 0; u < len; ++u) {
            buf[m] = items[rg[0] + u];
            m += ok[u];
          }
        }
        cnt[k] = m;
        out.insert(out.end(), buf.begin(), buf.begin() + m);
      }
    }
    totals_[std::size_t(tm.t) + 1] = std::uint32_t(out.size());
    out.swap(thread_pairs_[std::size_t(tm.t)]);
    tm.sync();
    if (tm.t == 0) {
      for (int u = 0; u < tm.n; ++u) totals_[std::size_t(u) + 1] += totals_[std::size_t(u)];
      pi_.resize(totals_[std::size_t(tm.n)]);
      pj_.resize(totals_[std::size_t(tm.n)]);
    }
    tm.sync();
    // Copy, recording where each strip's pairs begin (a strip begins at a
    // cell, so in exactly one thread's item range, or at the end).
    const std::uint32_t* in = thread_pairs_[std::size_t(tm.t)].data();
    std::uint32_t q = totals_[std::size_t(tm.t)];
    const std::uint32_t kb = start[c0], ke = start[c_end];
    int sn = int(std::lower_bound(strip_items_.begin(), strip_items_.end(), kb) - strip_items_.begin());
    std::size_t lo = 0;
    for (std::uint32_t k = kb; k < ke; ++k) {
      while (sn <= nstrips_ && strip_items_[std::size_t(sn)] == k) strip_pairs_[std::size_t(sn++)] = q;
      const std::uint32_t i = items[k];
      for (std::uint32_t u = 0; u < cnt[k]; ++u) { pi_[q + u] = i; pj_[q + u] = in[lo + u]; }
      q += cnt[k];
      lo += cnt[k];
    }
  });
  const std::uint32_t total = std::uint32_t(pi_.size());
  for (int st = nstrips_; st >= 0 && strip_items_[std::size_t(st)] == n; --st) strip_pairs_[std::size_t(st)] = total;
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
  // cnt_, totals_, thread_pairs_ and the scratch vectors are rebuilt by the
  // next build; they carry nothing between builds.
}

std::size_t NeighbourList::bytes() const {
  std::size_t tp = 0;
  for (const auto& v : thread_pairs_) tp += v.capacity();
  return 4 * (pi_.capacity() + pj_.capacity() + cnt_.capacity() + tp + totals_.capacity() + cell_start_.capacity() +
              cell_items_.capacity() + cell_of_.capacity() + scratch_u32_.capacity() + strip_pairs_.capacity() +
              strip_items_.capacity() + fx_.capacity() + fy_.capacity() + fr_.capacity()) +
         8 * (x_ref_.capacity() + y_ref_.capacity() + scratch_f64_.capacity());
}

}  // namespace foamjam
