#include "matchers/fast_bm_search.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>
#include <type_traits>
#include <vector>

#include "stereoloop/simd.h"
#ifdef STEREOLOOP_HAVE_AVX2_KERNELS
#include "matchers/fast_bm_search_avx2.h"
#endif

namespace stereoloop::matchers::fast_bm {
namespace {

#include "matchers/fast_bm_finish_row.h"  // FinishRow, for the build's baseline instruction set.

// One pixel's disparity decisions on 16-bit SADs, with OpenCV's universal intrinsics (128-bit
// lanes, so that nd, a multiple of 16, always fills whole vectors): moves the window SAD `sad`
// one column right (when `add` is given), and finds the smallest SAD, its first index and the
// smallest SAD outside that index±1, in one pass over the disparities.
//
// Per lane it keeps the smallest value v1 (first index i1, by a strict compare) and the smallest
// value at any other position v2. The three excluded indices mind-1, mind, mind+1 fall into
// three different lanes (8 lanes), so each lane holds at most one of them: a lane whose i1 is
// excluded contributes v2, any other lane v1 (its minimum sits at an allowed index).
inline void BestAndSecond16(uint16_t* sad, const uint16_t* add, const uint16_t* sub, int nd,
                            uint16_t* best, int* best_index, uint16_t* second) {
  const cv::v_uint16x8 eight = cv::v_setall_u16(8);
  cv::v_uint16x8 v1 = cv::v_setall_u16(0xffff), v2 = v1, i1 = cv::v_setzero_u16();
  cv::v_uint16x8 idx(0, 1, 2, 3, 4, 5, 6, 7);
  for (int d = 0; d < nd; d += 8) {
    cv::v_uint16x8 v = cv::v_load(sad + d);
    if (add != nullptr) {
      v = cv::v_sub_wrap(cv::v_add_wrap(v, cv::v_load(add + d)), cv::v_load(sub + d));
      cv::v_store(sad + d, v);
    }
    const cv::v_uint16x8 smaller = v < v1;
    v2 = cv::v_select(smaller, v1, cv::v_min(v2, v));
    i1 = cv::v_select(smaller, idx, i1);
    v1 = cv::v_min(v1, v);
    idx = cv::v_add_wrap(idx, eight);
  }
  const uint16_t m = cv::v_reduce_min(v1);
  const int mind = static_cast<int>(
      cv::v_reduce_min(cv::v_select(v1 == cv::v_setall_u16(m), i1, cv::v_setall_u16(0xffff))));
  // i1 within mind±1: (i1 - (mind - 1)) mod 2^16 <= 2.
  const cv::v_uint16x8 excluded =
      cv::v_sub_wrap(i1, cv::v_setall_u16(static_cast<uint16_t>(mind - 1))) < cv::v_setall_u16(3);
  *best = m;
  *best_index = mind;
  *second = cv::v_reduce_min(cv::v_select(excluded, v2, v1));
}

// Column sums V[i][d] of |left - right| over the window rows, for every window column i, are
// kept per row band and moved down a row at a time; the window SAD S[d] then slides along the
// row. T is uint16_t when no SAD can reach 2^16 (blockSize^2 * 2 * preFilterCap < 2^16): the
// add-then-subtract updates wrap but every final sum is exact. Otherwise int32_t.
//
// The inner loops run over the disparities, contiguous in memory and a multiple of 16 long, with
// no dependence between iterations: GCC vectorises them (SSE2 at the default -O3 of Release;
// checked with -fopt-info-vec). Unsigned 8-bit max/min/sub gives |a - b| without widening.
//
// kAvx2: the two innermost loops of the 16-bit path (the row move's column update and the
// per-pixel scan) from fast_bm_search_avx2.cc, in 256-bit vectors; the rest is shared.
template <typename T, bool kAvx2>
void SearchBand(const cv::Mat& left, const cv::Mat& right, const BmParams& p, const BmGeometry& g,
                int y_begin, int y_end, bool right_view, SearchResult* out) {
  const int nd = p.num_disparities, half = g.half, w = g.width;
  const int xc0 = g.search_x0 - half;
  const int ncols = (g.search_x1 + half) - xc0;
  std::vector<int> lcol(static_cast<std::size_t>(ncols)), rcol(static_cast<std::size_t>(ncols));
  for (int i = 0; i < ncols; ++i) {
    const int xc = xc0 + i;
    lcol[i] = std::clamp(xc, 0, w - 1);
    // OpenCV reads right columns rofs + clamp(x, -rofs, width - nd - rofs) + d.
    rcol[i] = std::clamp(xc - g.max_disparity, 0, w - nd);
  }
  std::vector<T> columns(static_cast<std::size_t>(ncols) * nd, T(0));
  std::vector<T> sad_buffer(static_cast<std::size_t>(nd));
  // Per searched pixel of the current row, for FinishRow.
  const std::size_t row_pixels = static_cast<std::size_t>(std::max(0, g.search_x1 - g.search_x0));
  std::vector<int> row_second(row_pixels), row_prev(row_pixels), row_next(row_pixels),
      row_index(row_pixels);
  T* const sad = sad_buffer.data();
  // The right view's winner per right column of the row: the least SAD any searched left pixel
  // gives it (ties: the larger disparity, as BM's left winner) and that disparity.
  std::vector<T> right_best_buffer(right_view ? static_cast<std::size_t>(w) : 0);
  std::vector<short> right_disparity_buffer(right_view ? static_cast<std::size_t>(w) : 0);

  auto add_row = [&](int r) {
    const uchar* lrow = left.ptr<uchar>(r);
    const uchar* rrow = right.ptr<uchar>(r);
    for (int i = 0; i < ncols; ++i) {
      const uchar l = lrow[lcol[i]];
      const uchar* __restrict rr = rrow + rcol[i];
      T* __restrict v = columns.data() + static_cast<std::size_t>(i) * nd;
      for (int d = 0; d < nd; ++d) {
        const uchar a = static_cast<uchar>(std::max(l, rr[d]) - std::min(l, rr[d]));
        v[d] = static_cast<T>(v[d] + a);
      }
    }
  };
  auto move_down = [&](int r_add, int r_sub) {
    const uchar* la_row = left.ptr<uchar>(r_add);
    const uchar* ra_row = right.ptr<uchar>(r_add);
    const uchar* ls_row = left.ptr<uchar>(r_sub);
    const uchar* rs_row = right.ptr<uchar>(r_sub);
    if constexpr (std::is_same_v<T, uint16_t> && kAvx2) {
#ifdef STEREOLOOP_HAVE_AVX2_KERNELS
      avx2::MoveRow16(columns.data(), ncols, nd, lcol.data(), rcol.data(), la_row, ra_row, ls_row,
                      rs_row);
#endif
      return;
    }
    for (int i = 0; i < ncols; ++i) {
      const uchar la = la_row[lcol[i]], ls = ls_row[lcol[i]];
      const uchar* __restrict ra = ra_row + rcol[i];
      const uchar* __restrict rs = rs_row + rcol[i];
      T* __restrict v = columns.data() + static_cast<std::size_t>(i) * nd;
      if constexpr (std::is_same_v<T, uint16_t>) {
        const cv::v_uint8x16 vla = cv::v_setall_u8(la), vls = cv::v_setall_u8(ls);
        for (int d = 0; d < nd; d += 16) {
          cv::v_uint16x8 a0, a1, s0, s1;
          cv::v_expand(cv::v_absdiff(vla, cv::v_load(ra + d)), a0, a1);
          cv::v_expand(cv::v_absdiff(vls, cv::v_load(rs + d)), s0, s1);
          cv::v_store(v + d, cv::v_sub_wrap(cv::v_add_wrap(cv::v_load(v + d), a0), s0));
          cv::v_store(v + d + 8, cv::v_sub_wrap(cv::v_add_wrap(cv::v_load(v + d + 8), a1), s1));
        }
      } else {
        for (int d = 0; d < nd; ++d) {
          const uchar a = static_cast<uchar>(std::max(la, ra[d]) - std::min(la, ra[d]));
          const uchar s = static_cast<uchar>(std::max(ls, rs[d]) - std::min(ls, rs[d]));
          v[d] = static_cast<T>(v[d] + a - s);
        }
      }
    }
  };

  for (int r = y_begin - half; r <= y_begin + half; ++r) add_row(r);
  for (int y = y_begin; y < y_end; ++y) {
    if (y > y_begin) move_down(y + half, y - half - 1);
    short* out_disp = out->disparity16.ptr<short>(y);
    int* out_best = out->best.ptr<int>(y);
    uchar* out_ratio = out->rejecting_ratio.ptr<uchar>(y);
    float* out_margin = out->margin.ptr<float>(y);
    int* out_curvature = out->curvature.ptr<int>(y);
    float* out_value = out->value.ptr<float>(y);

    T* const right_best = right_best_buffer.data();
    short* const right_disparity = right_disparity_buffer.data();
    if (right_view) std::fill(right_best, right_best + w, std::numeric_limits<T>::max());
    std::fill(sad, sad + nd, T(0));
    for (int i = 0; i <= 2 * half; ++i) {
      const T* __restrict v = columns.data() + static_cast<std::size_t>(i) * nd;
      for (int d = 0; d < nd; ++d) sad[d] = static_cast<T>(sad[d] + v[d]);
    }
    bool scanned = false;
    if constexpr (std::is_same_v<T, uint16_t> && kAvx2) {
#ifdef STEREOLOOP_HAVE_AVX2_KERNELS
      // The whole row's scan in one call (no call per pixel), the right view's update with it.
      const avx2::RightView view{right_best, right_disparity, w, g.max_disparity, g.search_x0};
      avx2::ScanRow16(sad, columns.data(), nd, half, g.search_x0 - xc0,
                      g.search_x1 - g.search_x0, out_best + g.search_x0, row_second.data(),
                      row_prev.data(), row_next.data(), row_index.data(),
                      right_view ? &view : nullptr);
      scanned = true;
#endif
    }
    for (int x = g.search_x0; x < g.search_x1 && !scanned; ++x) {
      const T* add = nullptr;
      const T* sub = nullptr;
      if (x > g.search_x0) {
        const int i = x - xc0;
        add = columns.data() + static_cast<std::size_t>(i + half) * nd;
        sub = columns.data() + static_cast<std::size_t>(i - half - 1) * nd;
      }
      T m;
      int mind;
      T s2;
      if constexpr (std::is_same_v<T, uint16_t> && kAvx2) {
#ifdef STEREOLOOP_HAVE_AVX2_KERNELS
        avx2::BestAndSecond16(sad, add, sub, nd, &m, &mind, &s2);
#endif
      } else if constexpr (std::is_same_v<T, uint16_t>) {
        BestAndSecond16(sad, add, sub, nd, &m, &mind, &s2);
      } else {
        if (add != nullptr) {
          for (int d = 0; d < nd; ++d) sad[d] = static_cast<T>(sad[d] + add[d] - sub[d]);
        }
        m = sad[0];
        for (int d = 1; d < nd; ++d) m = std::min(m, sad[d]);
        mind = 0;
        while (sad[mind] != m) ++mind;
        s2 = std::numeric_limits<T>::max();
        for (int d = 0; d < mind - 1; ++d) s2 = std::min(s2, sad[d]);
        for (int d = mind + 2; d < nd; ++d) s2 = std::min(s2, sad[d]);
      }
      // What the row's finish needs (FinishRow, after the scan): the best SAD, the runner-up,
      // the neighbours of the best, mirrored at the ends of the range (OpenCV sets
      // sad[-1] = sad[1] and sad[nd] = sad[nd - 2]), and the best's index.
      const int j = x - g.search_x0;
      out_best[x] = static_cast<int>(m);
      row_second[j] = static_cast<int>(s2);
      row_next[j] = static_cast<int>(sad[mind + 1 < nd ? mind + 1 : nd - 2]);
      row_prev[j] = static_cast<int>(sad[mind > 0 ? mind - 1 : 1]);
      row_index[j] = mind;
      if (right_view) {
        // sad[k] is the cost of right column x - maxD + k at disparity maxD - k: one contiguous
        // slice of the right row, updated by a vector min. (Left of x = maxD + half OpenCV
        // clamps the window's right columns to the image; the right pixels those costs reach
        // are left of xr0 below, and masked.)
        const int base = x - g.max_disparity;
        const int k0 = std::max(0, -base);
        const int k1 = std::min(nd, w - base);
        T* __restrict rb = right_best + base;
        short* __restrict rd = right_disparity + base;
        const T* __restrict sk = sad;
        const short top = static_cast<short>(g.max_disparity);
        int j = k0;
        if constexpr (std::is_same_v<T, uint16_t>) {
          const cv::v_int16x8 step = cv::v_setall_s16(8);
          cv::v_int16x8 disparity = cv::v_setall_s16(static_cast<short>(top - j)) -
                                    cv::v_int16x8(0, 1, 2, 3, 4, 5, 6, 7);
          for (; j + 8 <= k1; j += 8) {
            const cv::v_uint16x8 cost = cv::v_load(sk + j), held = cv::v_load(rb + j);
            const cv::v_int16x8 take = cv::v_reinterpret_as_s16(cost <= held);
            cv::v_store(rb + j, cv::v_min(cost, held));
            cv::v_store(rd + j, cv::v_select(take, disparity, cv::v_load(rd + j)));
            disparity = disparity - step;
          }
        }
        for (; j < k1; ++j) {
          const bool take = sk[j] <= rb[j];
          rb[j] = take ? sk[j] : rb[j];
          rd[j] = take ? static_cast<short>(top - j) : rd[j];
        }
      }
    }
    {
      const int j0 = g.search_x0, count = g.search_x1 - g.search_x0;
      if constexpr (kAvx2) {
#ifdef STEREOLOOP_HAVE_AVX2_KERNELS
        avx2::FinishRow(out_best + j0, row_second.data(), row_prev.data(), row_next.data(),
                        row_index.data(), count, nd, p.min_disparity, out_disp + j0,
                        out_value + j0, out_curvature + j0, out_ratio + j0, out_margin + j0);
#endif
      } else {
        FinishRow(out_best + j0, row_second.data(), row_prev.data(), row_next.data(),
                  row_index.data(), count, nd, p.min_disparity, out_disp + j0, out_value + j0,
                  out_curvature + j0, out_ratio + j0, out_margin + j0);
      }
    }
    if (right_view) {
      // A right pixel has a winner only where every disparity of the range was searched on true
      // costs, with no window column clamped to the image: x_r + minD >= maxD + half and
      // x_r + maxD + half < search_x1.
      float* out_right = out->right_value.ptr<float>(y);
      const int xr0 = std::max(0, g.max_disparity + half - p.min_disparity);
      const int xr1 = std::min(w, g.search_x1 - half - g.max_disparity);
      for (int xr = 0; xr < w; ++xr) {
        out_right[xr] = xr >= xr0 && xr < xr1 && right_best[xr] != std::numeric_limits<T>::max()
                            ? static_cast<float>(right_disparity[xr])
                            : std::numeric_limits<float>::quiet_NaN();
      }
    }
  }
}

// Zeroes a CV_32FC1 map outside the searched region (rows [rows_y0, rows_y1), columns
// [search_x0, search_x1)): the search writes every pixel inside it.
void ZeroOutsideSearch(const BmGeometry& g, cv::Mat* m) {
  const int x0 = std::clamp(g.search_x0, 0, m->cols);
  const int x1 = std::clamp(g.search_x1, x0, m->cols);
  const int y0 = std::clamp(g.rows_y0, 0, m->rows);
  const int y1 = std::clamp(g.rows_y1, y0, m->rows);
  for (int y = 0; y < m->rows; ++y) {
    float* row = m->ptr<float>(y);
    if (y < y0 || y >= y1 || x0 >= x1) {
      std::fill(row, row + m->cols, 0.0f);
    } else {
      std::fill(row, row + x0, 0.0f);
      std::fill(row + x1, row + m->cols, 0.0f);
    }
  }
}

// texture = a box sum over blockSize x blockSize of |left - cap| with replicated edges, exact in
// 32-bit integers, then saturated to 16 bits (what BM's textureThreshold compares). Stripes of
// rows run in parallel: each filters its rows with blockSize / 2 rows of context either side,
// which cv::boxFilter reads from around a ROI, so the stripes equal one call on the whole image.
void Texture(const cv::Mat& left, int cap, int block, cv::Mat* texture) {
  texture->create(left.size(), CV_16UC1);
  const int h = left.rows, r = block / 2;
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 64), [&](const tbb::blocked_range<int>& range) {
    const int y0 = range.begin(), y1 = range.end();
    const int c0 = std::max(0, y0 - r), c1 = std::min(h, y1 + r);
    cv::Mat centred, sums;
    cv::absdiff(left.rowRange(c0, c1), cv::Scalar::all(cap), centred);
    cv::boxFilter(centred.rowRange(y0 - c0, y1 - c0), sums, CV_32S, cv::Size(block, block),
                  cv::Point(-1, -1), false, cv::BORDER_REPLICATE);
    cv::Mat rows = texture->rowRange(y0, y1);
    sums.convertTo(rows, CV_16U);  // Saturating.
  });
}

}  // namespace

std::size_t SearchResult::Bytes() const {
  return disparity16.total() * disparity16.elemSize() + value.total() * value.elemSize() +
         best.total() * best.elemSize() + texture.total() * texture.elemSize() +
         rejecting_ratio.total() * rejecting_ratio.elemSize() + margin.total() * margin.elemSize() +
         curvature.total() * curvature.elemSize() + right_value.total() * right_value.elemSize();
}

SearchResult Search(const cv::Mat& left, const cv::Mat& right, const BmParams& p,
                    const SearchResult* reuse, bool right_view) {
  CV_Assert(left.type() == CV_8UC1 && right.type() == CV_8UC1 && left.size() == right.size());
  const BmGeometry g(left.size(), p);
  SearchResult out;
  if (reuse != nullptr) out = *reuse;  // Shares the buffers; create() below keeps them.
  out.disparity16.create(left.size(), CV_16SC1);
  out.best.create(left.size(), CV_32SC1);
  out.curvature.create(left.size(), CV_32SC1);
  if (right_view) {
    out.right_value.create(left.size(), CV_32FC1);
    out.right_value.setTo(std::numeric_limits<float>::quiet_NaN());  // Rows outside the search.
  } else {
    out.right_value.release();
  }
  out.rejecting_ratio.create(left.size(), CV_8UC1);
  out.margin.create(left.size(), CV_32FC1);
  out.value.create(left.size(), CV_32FC1);
  ZeroOutsideSearch(g, &out.value);
  ZeroOutsideSearch(g, &out.margin);

  Texture(left, p.prefilter_cap, p.block_size, &out.texture);

  const int rows = g.rows_y1 - g.rows_y0;
  if (rows <= 0 || g.search_x1 <= g.search_x0) return out;
  // Bands: each starts by summing blockSize rows (the cost of blockSize / 2 row moves), so they
  // are at most 10 * (blockSize - 1) rows high only where that gives one per thread or more, as
  // cv::StereoBM's stripes (at most about 10 % extra work), and never under 2 · blockSize + 8.
  const int threads = tbb::this_task_arena::max_concurrency();
  int bands = 1;
  if (threads > 1) {
    const int tall = (rows + 10 * (p.block_size - 1) - 1) / (10 * (p.block_size - 1));
    const int most = std::max(1, rows / (2 * p.block_size + 8));  // Bands of 2·blockSize + 8 rows.
    // A multiple of the thread count: 3 equal bands on 2 threads leave one thread idle for a
    // third of the search (the 640x480 pair at blockSize 21).
    bands = std::min(most, (std::max(tall, threads) + threads - 1) / threads * threads);
    if (bands > threads) bands -= bands % threads;
  }
  const bool shorts =
      static_cast<long>(p.block_size) * p.block_size * 2 * p.prefilter_cap < (1L << 16);
#ifdef STEREOLOOP_HAVE_AVX2_KERNELS
  const bool avx2 = ActiveSimdLevel() == SimdLevel::kAvx2;
#else
  const bool avx2 = false;
#endif
  tbb::parallel_for(tbb::blocked_range<int>(0, bands, 1), [&](const tbb::blocked_range<int>& r) {
    for (int b = r.begin(); b < r.end(); ++b) {
      const int y0 = g.rows_y0 + static_cast<int>(static_cast<long>(rows) * b / bands);
      const int y1 = g.rows_y0 + static_cast<int>(static_cast<long>(rows) * (b + 1) / bands);
      if (y0 >= y1) continue;
      if (shorts && avx2) {
#ifdef STEREOLOOP_HAVE_AVX2_KERNELS
        SearchBand<uint16_t, true>(left, right, p, g, y0, y1, right_view, &out);
#endif
      } else if (shorts) {
        SearchBand<uint16_t, false>(left, right, p, g, y0, y1, right_view, &out);
      } else {
        SearchBand<int32_t, false>(left, right, p, g, y0, y1, right_view, &out);
      }
    }
  });
  return out;
}

}  // namespace stereoloop::matchers::fast_bm
