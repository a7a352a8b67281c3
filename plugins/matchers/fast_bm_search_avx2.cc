// fast-bm's search loops for AVX2 (fast_bm_search_avx2.h). Only the code between the target
// pragmas is compiled for AVX2: every header is included before them, so no inline function
// another translation unit shares is emitted here with AVX2 instructions. Called only where the
// CPU has AVX2 (stereoloop/simd.h).
#include "matchers/fast_bm_search_avx2.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#if defined(__clang__)
#pragma clang attribute push(__attribute__((target("avx2"))), apply_to = function)
#elif defined(__GNUC__)
#pragma GCC push_options
#pragma GCC target("avx2")
#endif

namespace stereoloop::matchers::fast_bm::avx2 {
namespace {

// |a - b| of unsigned bytes.
inline __m256i AbsDiff8(__m256i a, __m256i b) {
  return _mm256_or_si256(_mm256_subs_epu8(a, b), _mm256_subs_epu8(b, a));
}

// Every lane set to the smallest of v's 16 unsigned 16-bit lanes, without leaving the vector
// registers (a round trip through a general register would lengthen each pixel's chain).
inline __m256i BroadcastMinU16(__m256i v) {
  const __m128i m = _mm_min_epu16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  return _mm256_broadcastw_epi16(_mm_minpos_epu16(m));
}

// The smallest of 16 unsigned 16-bit lanes.
inline std::uint16_t MinU16(__m256i v) {
  const __m128i m = _mm_min_epu16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  return static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_minpos_epu16(m)) & 0xffff);
}

// BestAndSecond16's body, inlined where a whole row is scanned (ScanRow16).
inline __attribute__((always_inline)) void Scan(std::uint16_t* sad, const std::uint16_t* add,
                                                const std::uint16_t* sub, int nd,
                                                std::uint16_t* best, int* best_index,
                                                std::uint16_t* second) {
  // Per lane (16 of them) the smallest value v1, its first index i1 (strict compare) and the
  // smallest value at any other index v2. mind - 1, mind, mind + 1 fall into three different
  // lanes, so a lane whose i1 is one of them contributes v2 to the second best, any other v1.
  const __m256i all = _mm256_set1_epi16(static_cast<short>(0xffff));
  const __m256i sixteen = _mm256_set1_epi16(16);
  __m256i v1 = all, v2 = all, i1 = _mm256_setzero_si256();
  __m256i idx = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (int d = 0; d < nd; d += 16) {
    __m256i* p = reinterpret_cast<__m256i*>(sad + d);
    __m256i v = _mm256_loadu_si256(p);
    if (add != nullptr) {
      v = _mm256_sub_epi16(
          _mm256_add_epi16(v, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(add + d))),
          _mm256_loadu_si256(reinterpret_cast<const __m256i*>(sub + d)));
      _mm256_storeu_si256(p, v);
    }
    // held: v1 <= v, i.e. v is not smaller than the lane's minimum so far (unsigned, from
    // min(v1, v) == v1: no sign flips).
    const __m256i lower = _mm256_min_epu16(v1, v);
    const __m256i held = _mm256_cmpeq_epi16(lower, v1);
    v2 = _mm256_blendv_epi8(v1, _mm256_min_epu16(v2, v), held);
    i1 = _mm256_blendv_epi8(idx, i1, held);
    v1 = lower;
    idx = _mm256_add_epi16(idx, sixteen);
  }
  const __m256i m = BroadcastMinU16(v1);
  const __m256i mind = BroadcastMinU16(_mm256_blendv_epi8(all, i1, _mm256_cmpeq_epi16(v1, m)));
  // i1 within mind +- 1: (i1 - (mind - 1)) mod 2^16 <= 2, i.e. min(offset, 2) == offset.
  const __m256i offset = _mm256_sub_epi16(_mm256_add_epi16(i1, _mm256_set1_epi16(1)), mind);
  const __m256i excluded =
      _mm256_cmpeq_epi16(_mm256_min_epu16(offset, _mm256_set1_epi16(2)), offset);
  *best = static_cast<std::uint16_t>(_mm256_extract_epi16(m, 0));
  *best_index = static_cast<std::uint16_t>(_mm256_extract_epi16(mind, 0));
  *second = MinU16(_mm256_blendv_epi8(v1, v2, excluded));
}

}  // namespace

namespace {

// Calls f(std::integral_constant<int, nd / 16>) for the common ranges (16 to 256 disparities:
// BM's default 64, the street scenes' 128, ...), so that the kernels' loops over the
// disparities have a constant trip count and unroll; f(std::integral_constant<int, 0>) (any nd)
// for the others.
template <typename F>
inline void WithVectorCount(int nd, F&& f) {
  switch (nd) {
    case 16: return f(std::integral_constant<int, 1>());
    case 32: return f(std::integral_constant<int, 2>());
    case 48: return f(std::integral_constant<int, 3>());
    case 64: return f(std::integral_constant<int, 4>());
    case 96: return f(std::integral_constant<int, 6>());
    case 128: return f(std::integral_constant<int, 8>());
    case 160: return f(std::integral_constant<int, 10>());
    case 192: return f(std::integral_constant<int, 12>());
    case 256: return f(std::integral_constant<int, 16>());
    default: return f(std::integral_constant<int, 0>());
  }
}

// v[d] += |la - ra[d]| - |ls - rs[d]| for d < nd (16 * kVectors when kVectors > 0, else nd_any;
// a multiple of 16): one window column moved down a row.
template <int kVectors>
inline __attribute__((always_inline)) void MoveColumn(std::uint16_t* v, std::uint8_t la,
                                                      const std::uint8_t* ra, std::uint8_t ls,
                                                      const std::uint8_t* rs, int nd_any) {
  const int nd = kVectors > 0 ? 16 * kVectors : nd_any;
  const __m256i vla = _mm256_set1_epi8(static_cast<char>(la));
  const __m256i vls = _mm256_set1_epi8(static_cast<char>(ls));
  int d = 0;
  for (; d + 32 <= nd; d += 32) {
    const __m256i a = AbsDiff8(vla, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(ra + d)));
    const __m256i s = AbsDiff8(vls, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(rs + d)));
    // Widened in order: the low 16 bytes, then the high 16.
    const __m256i a0 = _mm256_cvtepu8_epi16(_mm256_castsi256_si128(a));
    const __m256i a1 = _mm256_cvtepu8_epi16(_mm256_extracti128_si256(a, 1));
    const __m256i s0 = _mm256_cvtepu8_epi16(_mm256_castsi256_si128(s));
    const __m256i s1 = _mm256_cvtepu8_epi16(_mm256_extracti128_si256(s, 1));
    __m256i* p0 = reinterpret_cast<__m256i*>(v + d);
    __m256i* p1 = reinterpret_cast<__m256i*>(v + d + 16);
    _mm256_storeu_si256(p0, _mm256_sub_epi16(_mm256_add_epi16(_mm256_loadu_si256(p0), a0), s0));
    _mm256_storeu_si256(p1, _mm256_sub_epi16(_mm256_add_epi16(_mm256_loadu_si256(p1), a1), s1));
  }
  if (d < nd) {  // The last 16 disparities.
    const __m128i la16 = _mm_set1_epi8(static_cast<char>(la));
    const __m128i ls16 = _mm_set1_epi8(static_cast<char>(ls));
    const __m128i r_a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(ra + d));
    const __m128i r_s = _mm_loadu_si128(reinterpret_cast<const __m128i*>(rs + d));
    const __m128i a = _mm_or_si128(_mm_subs_epu8(la16, r_a), _mm_subs_epu8(r_a, la16));
    const __m128i s = _mm_or_si128(_mm_subs_epu8(ls16, r_s), _mm_subs_epu8(r_s, ls16));
    __m256i* p = reinterpret_cast<__m256i*>(v + d);
    _mm256_storeu_si256(p, _mm256_sub_epi16(_mm256_add_epi16(_mm256_loadu_si256(p),
                                                             _mm256_cvtepu8_epi16(a)),
                                            _mm256_cvtepu8_epi16(s)));
  }
}

template <int kVectors>
void MoveRow(std::uint16_t* columns, int ncols, int nd, const int* lcol, const int* rcol,
             const std::uint8_t* la_row, const std::uint8_t* ra_row, const std::uint8_t* ls_row,
             const std::uint8_t* rs_row) {
  for (int i = 0; i < ncols; ++i) {
    MoveColumn<kVectors>(columns + static_cast<std::size_t>(i) * nd, la_row[lcol[i]],
                         ra_row + rcol[i], ls_row[lcol[i]], rs_row + rcol[i], nd);
  }
}

}  // namespace

void MoveRow16(std::uint16_t* columns, int ncols, int nd, const int* lcol, const int* rcol,
               const std::uint8_t* la_row, const std::uint8_t* ra_row,
               const std::uint8_t* ls_row, const std::uint8_t* rs_row) {
  WithVectorCount(nd, [&](auto vectors) {
    MoveRow<decltype(vectors)::value>(columns, ncols, nd, lcol, rcol, la_row, ra_row, ls_row,
                                      rs_row);
  });
}

void BestAndSecond16(std::uint16_t* sad, const std::uint16_t* add, const std::uint16_t* sub,
                     int nd, std::uint16_t* best, int* best_index, std::uint16_t* second) {
  Scan(sad, add, sub, nd, best, best_index, second);
}

namespace {

// One pixel's update of the right view's winners (ScanRow16's `right`).
inline __attribute__((always_inline)) void UpdateRightView(const std::uint16_t* sad, int nd,
                                                           int j, const RightView& right) {
  const __m256i lane = _mm256_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  // sad[k] is the cost of right column x - maxD + k at disparity maxD - k (x = x0 + j): the
  // slice of the right row's winners takes the smaller cost, the larger disparity on ties.
  const int base = right.x0 + j - right.max_disparity;
  const int k0 = std::max(0, -base);
  const int k1 = std::min(nd, right.width - base);
  std::uint16_t* rb = right.best + base;
  short* rd = right.disparity + base;
  const short top = static_cast<short>(right.max_disparity);
  int k = k0;
  for (; k + 16 <= k1; k += 16) {
    const __m256i cost = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(sad + k));
    const __m256i held = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(rb + k));
    // take: cost <= held, unsigned, from min(cost, held) == cost (as Scan: no sign flips).
    const __m256i lower = _mm256_min_epu16(cost, held);
    const __m256i take = _mm256_cmpeq_epi16(lower, cost);
    const __m256i disparity =
        _mm256_sub_epi16(_mm256_set1_epi16(static_cast<short>(top - k)), lane);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(rb + k), lower);
    _mm256_storeu_si256(
        reinterpret_cast<__m256i*>(rd + k),
        _mm256_blendv_epi8(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(rd + k)),
                           disparity, take));
  }
  for (; k < k1; ++k) {
    const bool take = sad[k] <= rb[k];
    rb[k] = take ? sad[k] : rb[k];
    rd[k] = take ? static_cast<short>(top - k) : rd[k];
  }
}

// ScanRow16 for nd = 16 * kVectors when kVectors > 0 (the loops over the disparities fully
// unrolled: a constant trip count), any nd when kVectors is 0.
template <int kVectors>
void ScanRow(std::uint16_t* sad, const std::uint16_t* columns, int nd_any, int half, int first,
             int count, int* best, int* second, int* prev, int* next, int* index,
             const RightView* right) {
  const int nd = kVectors > 0 ? 16 * kVectors : nd_any;
  for (int j = 0; j < count; ++j) {
    const std::uint16_t* add = nullptr;
    const std::uint16_t* sub = nullptr;
    if (j > 0) {
      add = columns + static_cast<std::size_t>(first + j + half) * nd;
      sub = columns + static_cast<std::size_t>(first + j - half - 1) * nd;
    }
    std::uint16_t m, s2;
    int mind;
    Scan(sad, add, sub, nd, &m, &mind, &s2);
    best[j] = m;
    second[j] = s2;
    next[j] = sad[mind + 1 < nd ? mind + 1 : nd - 2];
    prev[j] = sad[mind > 0 ? mind - 1 : 1];
    index[j] = mind;
    if (right != nullptr) UpdateRightView(sad, nd, j, *right);
  }
}

}  // namespace

void ScanRow16(std::uint16_t* sad, const std::uint16_t* columns, int nd, int half, int first,
               int count, int* best, int* second, int* prev, int* next, int* index,
               const RightView* right) {
  WithVectorCount(nd, [&](auto vectors) {
    ScanRow<decltype(vectors)::value>(sad, columns, nd, half, first, count, best, second, prev,
                                      next, index, right);
  });
}

namespace finish {
#include "matchers/fast_bm_finish_row.h"  // FinishRow, compiled here for AVX2.
}  // namespace finish

// Four pixels a step: the integer parts in 32-bit lanes, the two divisions in four doubles, the
// margin in four floats; the same operations as finish::FinishRow, whose scalar loop takes the
// tail. The packs to 16 and 8 bits saturate, which changes nothing: BM's disparities times 16
// fit a short, and the ratio is clamped to 1..255 first.
void FinishRow(const int* best, const int* second, const int* prev, const int* next,
               const int* index, int count, int num_disparities, int min_disparity,
               short* disparity16, float* value, int* curvature, unsigned char* ratio,
               float* margin) {
  const __m128i zero = _mm_setzero_si128(), one = _mm_set1_epi32(1);
  const __m128i top = _mm_set1_epi32(num_disparities - 1 + min_disparity);
  const __m256d hundred = _mm256_set1_pd(100.0);
  const __m256d ratio_lo = _mm256_set1_pd(1.0), ratio_hi = _mm256_set1_pd(255.0);
  const __m128 infinity = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const __m128 unit = _mm_set1_ps(1.0f), sixteenth = _mm_set1_ps(0.0625f);
  int x = 0;
  for (; x + 4 <= count; x += 4) {
    const auto load = [x](const int* p) {
      return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + x));
    };
    const __m128i b = load(best), s = load(second), nn = load(prev), pn = load(next);
    const __m128i diff = _mm_sub_epi32(pn, nn);
    const __m128i curv = _mm_sub_epi32(_mm_add_epi32(pn, nn), _mm_add_epi32(b, b));
    const __m128i k = _mm_add_epi32(curv, _mm_abs_epi32(diff));
    const __m128i k_positive = _mm_cmpgt_epi32(k, zero);
    // step = trunc((pn - nn) * 256 / k), 0 where k = 0.
    const __m256d q = _mm256_div_pd(_mm256_cvtepi32_pd(_mm_slli_epi32(diff, 8)),
                                    _mm256_cvtepi32_pd(_mm_blendv_epi8(one, k, k_positive)));
    const __m128i step = _mm_and_si128(_mm256_cvttpd_epi32(q), k_positive);
    const __m128i whole = _mm_sub_epi32(top, load(index));
    const __m128i d16 = _mm_srai_epi32(
        _mm_add_epi32(_mm_add_epi32(_mm_slli_epi32(whole, 8), step), _mm_set1_epi32(15)), 4);
    _mm_storel_epi64(reinterpret_cast<__m128i*>(disparity16 + x), _mm_packs_epi32(d16, d16));
    _mm_storeu_ps(value + x, _mm_mul_ps(_mm_cvtepi32_ps(d16), sixteenth));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(curvature + x), curv);
    // ratio = clamp(ceil(100 (s - b) / b), 1, 255); 1 where s <= b; 255 where b = 0 < s.
    const __m128i excess = _mm_sub_epi32(s, b);
    const __m128i b_positive = _mm_cmpgt_epi32(b, zero);
    const __m128i b_or_one = _mm_blendv_epi8(one, b, b_positive);
    const __m256d u = _mm256_round_pd(
        _mm256_div_pd(_mm256_mul_pd(hundred, _mm256_cvtepi32_pd(excess)),
                      _mm256_cvtepi32_pd(b_or_one)),
        _MM_FROUND_TO_POS_INF | _MM_FROUND_NO_EXC);
    __m128i r = _mm256_cvtpd_epi32(_mm256_min_pd(_mm256_max_pd(u, ratio_lo), ratio_hi));
    r = _mm_blendv_epi8(_mm_set1_epi32(255), r, b_positive);
    r = _mm_blendv_epi8(r, one, _mm_cmpgt_epi32(one, excess));  // excess <= 0.
    const __m128i r16 = _mm_packs_epi32(r, r);
    const int r8 = _mm_cvtsi128_si32(_mm_packus_epi16(r16, r16));
    std::memcpy(ratio + x, &r8, 4);
    // margin = s / b; where b = 0: +inf when s > 0, else 1.
    const __m128 fs = _mm_cvtepi32_ps(s);
    const __m128 divided = _mm_div_ps(fs, _mm_cvtepi32_ps(b_or_one));
    const __m128 at_zero =
        _mm_blendv_ps(unit, infinity, _mm_castsi128_ps(_mm_cmpgt_epi32(s, zero)));
    _mm_storeu_ps(margin + x, _mm_blendv_ps(at_zero, divided, _mm_castsi128_ps(b_positive)));
  }
  finish::FinishRow(best + x, second + x, prev + x, next + x, index + x, count - x,
                    num_disparities, min_disparity, disparity16 + x, value + x, curvature + x,
                    ratio + x, margin + x);
}

}  // namespace stereoloop::matchers::fast_bm::avx2

#if defined(__clang__)
#pragma clang attribute pop
#elif defined(__GNUC__)
#pragma GCC pop_options
#endif
