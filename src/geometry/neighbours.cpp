// Cell grid, strips and half Verlet list. Why sorted: bubbles close in space
// are close in memory after a rebuild, so the pair loop streams neighbours
// from cache. Why a half list in coloured strips: each pair is evaluated
// once and applied to both bubbles (Newton's third law exactly), while no
// two threads ever write the same bubble and every sum has a fixed order.
#include "foamjam/core/intrinsics.hpp"  // first: see there

#include "foamjam/geometry/neighbours.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <type_traits>
#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "foamjam/core/parallel.hpp"

namespace foamjam {
namespace {

// The box's periods in single precision (the candidate test's).
struct FloatBox { float Lx, inv_Lx, Ly, inv_Ly; };

// Appends to out the items of one stencil range (cell-ordered positions
// [0, len) of the copies cx, cy, cr and items it) that are listed
// neighbours of bubble i: within the cutoff and not a fixed-fixed pair
// (cr holds the radius, negated for a fixed bubble). Returns the count.
// out needs 16 slots of slack past the count. The test runs in single
// precision on contiguous copies; both versions below do the same IEEE
// operations in the same order (no contraction), so they list the same
// pairs.
#if defined(__AVX512F__)
// Sixteen candidates per instruction: masked loads (no read past the
// range), a compare into a mask, and a compress of the items in a
// register (a compress straight to memory is microcoded on AMD Zen 4).
// kPy: the y-difference is a minimum image too (a periodic box).
template <bool kPy>
inline std::uint32_t collect_candidates(const float* cx, const float* cy, const float* cr, const std::uint32_t* it,
                                        std::uint32_t len, float xi, float yi, float ri, const FloatBox& b, bool fi,
                                        std::uint32_t* out) {
  const __m512 vxi = _mm512_set1_ps(xi), vyi = _mm512_set1_ps(yi), vri = _mm512_set1_ps(ri);
  const __m512 vLx = _mm512_set1_ps(b.Lx), vinv = _mm512_set1_ps(b.inv_Lx), zero = _mm512_setzero_ps();
  const __m512 vLy = _mm512_set1_ps(b.Ly), vinvy = _mm512_set1_ps(b.inv_Ly);
  std::uint32_t m = 0;
  for (std::uint32_t u = 0; u < len; u += 16) {
    const std::uint32_t rem = len - u;
    const __mmask16 valid = rem >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << rem) - 1u);
    __m512 dx = _mm512_sub_ps(vxi, _mm512_maskz_loadu_ps(valid, cx + u));
    const __m512 w = _mm512_roundscale_ps(_mm512_mul_ps(dx, vinv), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    dx = _mm512_sub_ps(dx, _mm512_mul_ps(vLx, w));
    __m512 dy = _mm512_sub_ps(vyi, _mm512_maskz_loadu_ps(valid, cy + u));
    if constexpr (kPy) {
      const __m512 wy = _mm512_roundscale_ps(_mm512_mul_ps(dy, vinvy), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
      dy = _mm512_sub_ps(dy, _mm512_mul_ps(vLy, wy));
    }
    const __m512 r = _mm512_maskz_loadu_ps(valid, cr + u);
    const __m512 cut = _mm512_add_ps(vri, _mm512_abs_ps(r));
    const __m512 d2 = _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy));
    __mmask16 k = _mm512_mask_cmp_ps_mask(valid, d2, _mm512_mul_ps(cut, cut), _CMP_LT_OQ);
    if (fi) k = __mmask16(k & ~_mm512_cmp_ps_mask(r, zero, _CMP_LT_OQ));
    const __m512i ids = _mm512_maskz_loadu_epi32(valid, it + u);
    _mm512_storeu_si512(out + m, _mm512_maskz_compress_epi32(k, ids));
    m += std::uint32_t(__builtin_popcount(unsigned(k)));
  }
  return m;
}
#else
template <bool kPy>
inline std::uint32_t collect_candidates(const float* cx, const float* cy, const float* cr, const std::uint32_t* it,
                                        std::uint32_t len, float xi, float yi, float ri, const FloatBox& b, bool fi,
                                        std::uint32_t* out) {
  std::uint32_t m = 0;
  for (std::uint32_t u = 0; u < len; ++u) {
    const float dx = Domain::min_image(xi - cx[u], b.Lx, b.inv_Lx);
    const float dy = kPy ? Domain::min_image(yi - cy[u], b.Ly, b.inv_Ly) : yi - cy[u];
    const float cut = ri + std::fabs(cr[u]);
    const bool ok = (dx * dx + dy * dy < cut * cut) & !(fi & (cr[u] < 0.0f));
    out[m] = it[u];
    m += ok;
  }
  return m;
}
#endif

}  // namespace

void NeighbourList::build_grid(const Particles& p, const Domain& box, double cell) {
  // One parallel region: the y extent, each bubble's cell, a counting sort
  // with one histogram per thread (thread t's bubbles, an ascending index
  // range, go after those of threads < t in every cell, so each cell's
  // items ascend exactly as in a serial sort), and the strips.
  rebalance();
  const std::size_t n = p.size();
  const double* py = p.y.data();
  const int nt = team_threads();
  struct alignas(64) Ext { double up = 0, down = 0; };
  std::vector<Ext> ext(static_cast<std::size_t>(nt));
  std::size_t ncell = 0;
  int H = 1;  // histograms: one per thread, or one (thread 0 sorts alone)
  team_run([&](const Team& tm) {
    const auto [a, b] = tm.range(n);
    {
      Ext e;  // max of y_i - y_0 and of y_0 - y_i (both >= 0: i = 0 is in range 0)
      for (std::size_t i = a; i < b; ++i) {
        e.up = std::max(e.up, py[i] - py[0]);
        e.down = std::max(e.down, py[0] - py[i]);
      }
      ext[std::size_t(tm.t)] = e;
    }
    tm.sync();
    if (tm.t == 0) {
      double up = 0, down = 0;  // max is exact in any order
      for (int u = 0; u < tm.n; ++u) { up = std::max(up, ext[std::size_t(u)].up); down = std::max(down, ext[std::size_t(u)].down); }
      // A channel's grid spans the bubbles' y extent; a periodic box's is
      // the period, at least 3 rows (build_system refuses a box too
      // short for them).
      const double ymax = box.periodic_y ? box.Ly : py[0] + up, ymin = box.periodic_y ? 0.0 : py[0] - down;
      const int min_rows = box.periodic_y ? 3 : 1;
      ncx_ = std::max(1, static_cast<int>(box.Lx / cell));
      ncy_ = std::max(min_rows, static_cast<int>((ymax - ymin) / cell));
      // Bubbles far apart in y (a sparse scene) must not make a huge grid.
      while (static_cast<double>(ncx_) * ncy_ > 4.0 * double(n) + 64) {
        if (ncy_ > min_rows) ncy_ = std::max(min_rows, ncy_ / 2);
        else if (ncx_ > 1) ncx_ = std::max(1, ncx_ / 2);
        else break;
      }
      cwx_ = box.Lx / ncx_;
      y0_ = ymin;
      cwy_ = ymax > ymin ? (ymax - ymin) / ncy_ : cell;
      // Cells in x-major order (cx slowest), so a strip of columns is one
      // contiguous range of cells.
      ncell = std::size_t(ncx_) * ncy_;
      cell_of_.resize(n);
      cell_items_.resize(n);
      cell_start_.resize(ncell + 1);
      // One histogram per thread while they stay small (at most 16 bytes a
      // bubble in all); with many threads and a fine grid, thread 0 sorts
      // alone. The item order is the same either way.
      H = std::size_t(tm.n) * ncell <= 4 * n + 1024 ? tm.n : 1;
      hist_.assign(std::size_t(H) * ncell, 0);
      nstrips_ = ncx_ >= 4 ? (ncx_ & ~1) : 1;  // an even number of column groups
      strip_items_.resize(std::size_t(nstrips_) + 1);
      strip_mobile_.resize(std::size_t(nstrips_) + 1);
    }
    tm.sync();
    // The bubbles this thread sorts: its range, or all of them (H = 1).
    const std::size_t sa = H == tm.n ? a : 0, sb = H == tm.n ? b : (tm.t == 0 ? n : 0);
    std::uint32_t* h = hist_.data() + std::size_t(H == tm.n ? tm.t : 0) * ncell;
    const int ncx = ncx_, ncy = ncy_;
    const double cwx = cwx_, cwy = cwy_, y0 = y0_;
    for (std::size_t i = a; i < b; ++i) {
      int cx = static_cast<int>(box.box_x(p.x[i], p.y[i]) / cwx);
      int cy = static_cast<int>((box.wrap_y(p.y[i]) - y0) / cwy);
      cx = std::clamp(cx, 0, ncx - 1);
      cy = std::clamp(cy, 0, ncy - 1);
      cell_of_[i] = std::uint32_t(cx * ncy + cy);
    }
    tm.sync();
    for (std::size_t i = sa; i < sb; ++i) ++h[cell_of_[i]];
    tm.sync();
    // Cell totals over threads, then (thread 0) their prefix sum.
    const auto [c0, c1] = tm.range(ncell);
    for (std::size_t c = c0; c < c1; ++c) {
      std::uint32_t tot = 0;
      for (int u = 0; u < H; ++u) tot += hist_[std::size_t(u) * ncell + c];
      cell_start_[c + 1] = tot;
    }
    tm.sync();
    if (tm.t == 0) {
      cell_start_[0] = 0;
      for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
    }
    tm.sync();
    // Each thread's first slot in each cell, then the scatter.
    for (std::size_t c = c0; c < c1; ++c) {
      std::uint32_t off = cell_start_[c];
      for (int u = 0; u < H; ++u) {
        std::uint32_t& hc = hist_[std::size_t(u) * ncell + c];
        const std::uint32_t cnt = hc;
        hc = off;
        off += cnt;
      }
    }
    tm.sync();
    for (std::size_t i = sa; i < sb; ++i) cell_items_[h[cell_of_[i]]++] = std::uint32_t(i);
    tm.sync();
    // Strips (one below 4 columns) and the mobile bubbles before each
    // (the integrators' ownership).
    const auto [s0, s1] = tm.range(std::size_t(nstrips_) + 1);
    for (std::size_t st = s0; st < s1; ++st) {
      const int cx = int((long(st) * ncx) / nstrips_);
      strip_items_[st] = cell_start_[std::size_t(cx) * ncy];
    }
    tm.sync();
    const auto [q0, q1] = tm.range(std::size_t(nstrips_));
    for (std::size_t st = q0; st < q1; ++st) {
      std::uint32_t m = 0;
      for (std::uint32_t k = strip_items_[st]; k < strip_items_[st + 1]; ++k) m += cell_items_[k] < p.n_mobile;
      strip_mobile_[st + 1] = m;
    }
    tm.sync();
    if (tm.t == 0) {
      strip_mobile_[0] = 0;
      for (int st = 0; st < nstrips_; ++st) strip_mobile_[std::size_t(st) + 1] += strip_mobile_[std::size_t(st)];
    }
  });
}

void NeighbourList::rebuild_sorted(Particles& p, const Domain& box, double range, double skin) {
  const std::size_t n = p.size();
  parallel_for(p.n_mobile, [&](std::size_t i) { box.wrap_counted(p.x[i], p.y[i], p.vx[i], p.image_x[i], p.image_y[i]); });
  if (track_fixed_)
    for (std::size_t i = p.n_mobile; i < n; ++i) box.wrap_x_counted(p.x[i], p.image_x[i]);
  double rmax = 0;
  for (double r : p.radius) rmax = std::max(rmax, r);
  build_grid(p, box, 2 * rmax + range + skin);
  if (canonical_) {
    const std::uint32_t* id = p.id.data();
    const std::size_t ncell = cell_start_.size() - 1;
    parallel_for(ncell, [&](std::size_t c) {
      std::sort(cell_items_.begin() + cell_start_[c], cell_items_.begin() + cell_start_[c + 1],
                [&](std::uint32_t a, std::uint32_t b) { return id[a] < id[b]; });
    });
  }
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

void NeighbourList::rebuild(const Particles& p, const Domain& box, double range, double skin) {
  double rmax = 0;
  for (double r : p.radius) rmax = std::max(rmax, r);
  build_grid(p, box, 2 * rmax + range + skin);
  finish_build(p, box, range, skin);
}

void NeighbourList::finish_build(const Particles& p, const Domain& box, double range, double skin) {
  skin_ = skin;
  shear_ref_ = box.le_offset;
  shear_drift_ = 0;
  fill(p, box, range + skin);  // also records the reference positions
  if (track_fixed_ && p.size() > p.n_mobile) fixed_ref_x_ = p.x[p.n_mobile];
  built_ = true;
  ++builds_;
}

void NeighbourList::fill(const Particles& p, const Domain& box, double extra) {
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
  const FloatBox fbox{float(box.Lx), float(1.0 / box.Lx), float(box.Ly), float(1.0 / box.Ly)};
  const float fextra = float(extra) + tol;
  cnt_.resize(n);
  std::uint32_t* cnt = cnt_.data();
  const int nt = team_threads();
  if (int(thread_pairs_.size()) < nt) thread_pairs_.resize(std::size_t(nt));
  totals_.assign(std::size_t(nt) + 1, 0);
  // strip_pairs_ keeps the previous list's offsets until the copy phase
  // overwrites every entry: owned() weighs strips by them.
  if (strip_pairs_.size() != std::size_t(nstrips_) + 1) strip_pairs_.assign(std::size_t(nstrips_) + 1, 0);
  // One parallel region, four phases: float copies; candidates per cell
  // into the thread's buffer; the list sized; the buffers copied in place.
  // Thread t owns the cells from the first one at or after item n t/nt,
  // so its pairs are one contiguous run of the final list, which is in
  // cell-item order for any thread count (the strips' layout).
  x_ref_.resize(unm);
  y_ref_.resize(unm);
  double* xr = x_ref_.data();
  double* yr = y_ref_.data();
  team_run([&](const Team& tm) {
    // Thread t works on the bubbles it owns in a step (owned(): the same
    // partition as the force evaluation and the integrators), so the data
    // it writes here stay in its cache for the steps that follow.
    const Owned own = owned(tm.t, tm.n);
    const std::uint32_t k0 = own.k0, k1 = own.k1;
    // With Lees-Edwards boundaries the copies are of each bubble's copy in
    // the box (Domain::box_x), so the strips' candidate tests are plain
    // (periodic in x only) and the pairs across y are fill_boundary's.
    const bool le = box.lees_edwards;
    for (std::uint32_t k = k0; k < k1; ++k) {
      const std::uint32_t i = items[k];
      fx[k] = float(le ? box.box_x(x[i], y[i]) : x[i]);
      fy[k] = float(le ? box.wrap_y(y[i]) : y[i]);
      fr[k] = i < unm ? float(R[i]) : -float(R[i]);
      if (i < unm) { xr[i] = x[i]; yr[i] = y[i]; }
    }
    // Cells of the owned strips (a strip is a range of whole columns).
    auto first_cell = [&](int st) { return std::size_t((long(st) * ncx) / nstrips_) * std::size_t(ncy); };
    const std::size_t c0 = nstrips_ == 1 ? (tm.t == 0 ? 0 : ncell) : first_cell(2 * own.u0);
    const std::size_t c_end = nstrips_ == 1 ? ncell : first_cell(2 * own.u1);
    tm.sync();
    std::vector<std::uint32_t> buf(5 * std::size_t(max_cell) + 32);
    // A thread-local vector while filling: the vector headers of
    // thread_pairs_ share a cache line, and writing them from two threads
    // made this loop scale 1.4x instead of 2x.
    std::vector<std::uint32_t> out;
    out.swap(thread_pairs_[std::size_t(tm.t)]);
    out.clear();
    // Forward stencil of cell (cx, cy): the cell itself (later items
    // only), (cx, cy+1), and (cx+1, cy-1..cy+1) with periodic cx. Cells
    // are in x-major order, so in a channel it is two contiguous ranges of
    // items. A grid of one or two columns must not meet the same column
    // pair twice. Periodic in y (a grid of at least 3 rows, so no cell is
    // met twice), the rows wrap: the top cell's (cx, cy+1) is (cx, 0), and
    // the next column's row -1 or ncy is a third range.
    auto cells = [&](auto py) {
      constexpr bool kPy = decltype(py)::value;
      for (std::size_t c = c0; c < c_end; ++c) {
        const int cx = int(c) / ncy, cy = int(c) % ncy;
        const std::uint32_t a_end = start[std::size_t(cx * ncy + std::min(cy + 1, ncy - 1)) + 1];
        const bool next_col = ncx >= 3 || (ncx == 2 && cx == 0);
        const int nx = (cx + 1) % ncx;
        const std::uint32_t b0 = next_col ? start[std::size_t(nx * ncy + std::max(cy - 1, 0))] : 0;
        const std::uint32_t b1 = next_col ? start[std::size_t(nx * ncy + std::min(cy + 1, ncy - 1)) + 1] : 0;
        // The wrapped ranges (empty in a channel, and away from the rows 0
        // and ncy - 1): (cx, 0) above the top row, and the next column's
        // row ncy - 1 below row 0 or its row 0 above the top row.
        std::uint32_t e0 = 0, e1 = 0, w0 = 0, w1 = 0;
        if constexpr (kPy) {
          if (cy == ncy - 1) { e0 = start[std::size_t(cx * ncy)]; e1 = start[std::size_t(cx * ncy) + 1]; }
          const int wy = cy == 0 ? ncy - 1 : (cy == ncy - 1 ? 0 : -1);
          if (next_col && wy >= 0) { w0 = start[std::size_t(nx * ncy + wy)]; w1 = start[std::size_t(nx * ncy + wy) + 1]; }
        }
        for (std::uint32_t k = start[c]; k < start[c + 1]; ++k) {
          const bool fi = fr[k] < 0.0f;
          const float ri = std::fabs(fr[k]) + fextra;
          // Within a cell the items ascend, so "after i in its own cell" is
          // "after position k".
          std::uint32_t m = collect_candidates<kPy>(fx + k + 1, fy + k + 1, fr + k + 1, items + k + 1, a_end - k - 1,
                                                    fx[k], fy[k], ri, fbox, fi, buf.data());
          m += collect_candidates<kPy>(fx + b0, fy + b0, fr + b0, items + b0, b1 - b0, fx[k], fy[k], ri, fbox, fi,
                                       buf.data() + m);
          if constexpr (kPy) {
            m += collect_candidates<kPy>(fx + e0, fy + e0, fr + e0, items + e0, e1 - e0, fx[k], fy[k], ri, fbox, fi,
                                         buf.data() + m);
            m += collect_candidates<kPy>(fx + w0, fy + w0, fr + w0, items + w0, w1 - w0, fx[k], fy[k], ri, fbox, fi,
                                         buf.data() + m);
          }
          cnt[k] = m;
          out.insert(out.end(), buf.begin(), buf.begin() + m);
        }
      }
    };
    if (box.periodic_y && !box.lees_edwards) cells(std::true_type{});
    else cells(std::false_type{});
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
  bpi_.clear();
  bpj_.clear();
  if (box.lees_edwards) fill_boundary(box, fextra);
}

// The pairs across y = 0 under Lees-Edwards boundaries: every bubble of
// the grid's top row of cells against every bubble of its bottom row, the
// latter's image one period up (y + Ly, x + le_offset), by the strips'
// single-precision test on the box copies (the same tolerance). Only these
// rows can meet across y: a cell is at least one cutoff tall and a
// periodic grid has at least 3 rows. Serial, in cell order, so the list
// (and the force loop's order over it) does not depend on the threads.
// Cost: (N / rows)^2 tests a build, against the strips' ~N times the
// stencil's candidates.
void NeighbourList::fill_boundary(const Domain& box, float fextra) {
  const int ncx = ncx_, ncy = ncy_;
  const std::uint32_t* items = cell_items_.data();
  const std::uint32_t* start = cell_start_.data();
  const float* fx = fx_.data(); const float* fy = fy_.data(); const float* fr = fr_.data();
  const float Lx = float(box.Lx), inv_Lx = float(1.0 / box.Lx), Ly = float(box.Ly), off = float(box.le_offset);
  // The bottom row's items, in cell order (cells (cx, 0) are not contiguous).
  std::vector<std::uint32_t>& bottom = scratch_u32_;
  bottom.clear();
  for (int cx = 0; cx < ncx; ++cx)
    for (std::uint32_t m = start[std::size_t(cx * ncy)]; m < start[std::size_t(cx * ncy) + 1]; ++m) bottom.push_back(m);
  for (int cx = 0; cx < ncx; ++cx) {
    const std::size_t c = std::size_t(cx * ncy + ncy - 1);
    for (std::uint32_t k = start[c]; k < start[c + 1]; ++k) {
      const bool fi = fr[k] < 0.0f;
      const float ri = std::fabs(fr[k]) + fextra;
      for (std::uint32_t m : bottom) {
        const float dx = Domain::min_image(fx[k] - (fx[m] + off), Lx, inv_Lx);
        const float dy = fy[k] - (fy[m] + Ly);
        const float cut = ri + std::fabs(fr[m]);
        if ((dx * dx + dy * dy < cut * cut) && !(fi && fr[m] < 0.0f)) {
          bpi_.push_back(items[k]);
          bpj_.push_back(items[m]);
        }
      }
    }
  }
}

NeighbourList::Owned NeighbourList::owned(int t, int n) const {
  const std::uint32_t nitems = strip_items_.empty() ? 0 : strip_items_.back();
  const std::uint32_t nmob = strip_mobile_.empty() ? 0 : strip_mobile_.back();
  if (nstrips_ == 1 || n == 1)
    return t == 0 ? Owned{0, nstrips_ / 2, 0, nitems, 0, nmob} : Owned{0, 0, nitems, nitems, nmob, nmob};
  const int units = nstrips_ / 2;
  // Weight of the strips before unit u: their bubbles plus their pairs
  // (both prefix sums; the pairs are those of the last completed build,
  // so during a build they are the previous list's, close to the new
  // ones). Thread tt starts at the first unit whose preceding weight
  // reaches tt/n of the total (a binary search).
  const bool pairs = strip_pairs_.size() == std::size_t(nstrips_) + 1;
  auto W = [&](int u) {
    const std::size_t s = std::size_t(2 * u);
    return std::uint64_t(strip_items_[s]) + (pairs ? std::uint64_t(strip_pairs_[s]) : 0);
  };
  const std::uint64_t total = W(units);
  const bool cuts = cut_.size() == std::size_t(n) + 1;
  // The boundary is the unit edge nearest the target weight (units are
  // coarse at small N: at N = 1e3 there are 12, the inlet's the heaviest,
  // and always rounding up gave thread 0 62 % of the pairs).
  auto first = [&](int tt) {
    if (tt <= 0) return 0;
    if (tt >= n) return units;
    const double lo = cuts ? double(total) * cut_[std::size_t(tt)] : double(total) * double(tt) / double(n);
    int a = 0, b = units;  // smallest u with W(u) >= lo
    while (a < b) {
      const int m = (a + b) / 2;
      if (double(W(m)) >= lo) b = m;
      else a = m + 1;
    }
    if (a > 0 && lo - double(W(a - 1)) < double(W(a)) - lo) --a;
    return a;
  };
  const int u0 = first(t), u1 = std::max(u0, first(t + 1));
  return Owned{u0, u1, strip_items_[std::size_t(2 * u0)], strip_items_[std::size_t(2 * u1)],
               strip_mobile_[std::size_t(2 * u0)], strip_mobile_[std::size_t(2 * u1)]};
}

BusySlot* NeighbourList::busy_slots(int n) {
  if (busy_.size() != std::size_t(n)) { busy_.assign(std::size_t(n), BusySlot{}); cut_.clear(); }
  return busy_.data();
}

void NeighbourList::rebalance() {
  // Called before a build overwrites the strips, and between steps: the
  // weights each thread owned since the last decision are those of
  // owned() now (a decision between builds moves the cut, and resets the
  // slots, so the weights and busy times always belong together). A
  // decision waits for 20 ms of busy time (a few builds' worth is too noisy), and
  // the cut moves only when the target differs by more than 2 % of the
  // work: every move hands a band of bubbles, and their cache lines, to
  // the other thread.
  const int n = int(busy_.size());
  if (n < 2 || nstrips_ < 2 || !built_) return;
  double least = 1e300;
  for (const auto& b : busy_) least = std::min(least, b.seconds);
  if (!(least >= kRebalanceBusy)) return;
  std::vector<double> speed(static_cast<std::size_t>(n));
  double total = 0;
  for (int t = 0; t < n; ++t) {
    const Owned o = owned(t, n);
    const double w = double(o.k1 - o.k0) + double(strip_pairs_[std::size_t(2 * o.u1)] - strip_pairs_[std::size_t(2 * o.u0)]);
    if (!(w > 0)) { for (auto& b : busy_) b.seconds = 0; return; }
    speed[std::size_t(t)] = w / busy_[std::size_t(t)].seconds;
    total += speed[std::size_t(t)];
  }
  for (auto& b : busy_) b.seconds = 0;
  if (cut_.size() != std::size_t(n) + 1) {
    cut_.resize(std::size_t(n) + 1);
    for (int t = 0; t <= n; ++t) cut_[std::size_t(t)] = double(t) / double(n);
  }
  // Target shares proportional to speed (equal busy times), each at least
  // a quarter of the even share.
  double sum = 0;
  for (auto& v : speed) sum += v = std::max(0.25 / double(n), v / total);
  std::vector<double> target(static_cast<std::size_t>(n) + 1);
  double moved = 0;
  for (int t = 0; t < n; ++t) {
    target[std::size_t(t) + 1] = target[std::size_t(t)] + speed[std::size_t(t)] / sum;
    moved = std::max(moved, std::fabs(target[std::size_t(t) + 1] - cut_[std::size_t(t) + 1]));
  }
  target[std::size_t(n)] = 1;
  if (moved > 0.02) cut_ = target;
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
  Top2 t = max_displacements2(p);
  if (track_fixed_) t.add(fixed_displacement2(p));
  return !valid_for_squared(t);
}

void NeighbourList::state(StateIO& a) {
  a.io("nl.pi", pi_); a.io("nl.pj", pj_); a.io("nl.strip_pairs", strip_pairs_);
  a.io("nl.strip_items", strip_items_); a.io("nl.strip_mobile", strip_mobile_); a.io("nl.nstrips", nstrips_);
  a.io("nl.x_ref", x_ref_); a.io("nl.y_ref", y_ref_);
  a.io("nl.cell_start", cell_start_); a.io("nl.cell_items", cell_items_); a.io("nl.cell_of", cell_of_);
  a.io("nl.ncx", ncx_); a.io("nl.ncy", ncy_); a.io("nl.y0", y0_); a.io("nl.cwx", cwx_); a.io("nl.cwy", cwy_);
  a.io("nl.bpi", bpi_); a.io("nl.bpj", bpj_); a.io("nl.shear_ref", shear_ref_); a.io("nl.shear_drift", shear_drift_);
  a.io("nl.skin", skin_); a.io("nl.built", built_); a.io("nl.builds", builds_); a.io("nl.sorted_at", sorted_at_);
  if (track_fixed_) a.io("nl.fixed_ref_x", fixed_ref_x_);  // track_fixed is set by the scene before a restore
  // cnt_, totals_, thread_pairs_ and the scratch vectors are rebuilt by the
  // next build; they carry nothing between builds.
}

std::size_t NeighbourList::bytes() const {
  std::size_t tp = 0;
  for (const auto& v : thread_pairs_) tp += v.capacity();
  return 4 * (pi_.capacity() + pj_.capacity() + bpi_.capacity() + bpj_.capacity() + cnt_.capacity() + tp + totals_.capacity() + cell_start_.capacity() +
              cell_items_.capacity() + cell_of_.capacity() + scratch_u32_.capacity() + strip_pairs_.capacity() +
              strip_items_.capacity() + strip_mobile_.capacity() + hist_.capacity() + fx_.capacity() + fy_.capacity() + fr_.capacity()) +
         8 * (x_ref_.capacity() + y_ref_.capacity() + scratch_f64_.capacity());
}

}  // namespace foamjam
