// fast-bm's search loops for AVX2 (fast_bm_search_avx2.h). Only the code between the target
// pragmas is compiled for AVX2: every header is included before them, so no inline function
// another translation unit shares is emitted here with AVX2 instructions. Called only where the
// CPU has AVX2 (stereoloop/simd.h).
#include "matchers/fast_bm_search_avx2.h"

#include <immintrin.h>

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

// a < b for unsigned 16-bit lanes (AVX2 compares signed: flip the sign bits).
inline __m256i LessU16(__m256i a, __m256i b) {
  const __m256i sign = _mm256_set1_epi16(static_cast<short>(0x8000));
  return _mm256_cmpgt_epi16(_mm256_xor_si256(b, sign), _mm256_xor_si256(a, sign));
}

// The smallest of 16 unsigned 16-bit lanes.
inline std::uint16_t MinU16(__m256i v) {
  const __m128i m = _mm_min_epu16(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
  return static_cast<std::uint16_t>(_mm_cvtsi128_si32(_mm_minpos_epu16(m)) & 0xffff);
}

}  // namespace

void MoveColumn16(std::uint16_t* v, std::uint8_t la, const std::uint8_t* ra, std::uint8_t ls,
                  const std::uint8_t* rs, int nd) {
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
  if (d < nd) {  // The last 16 disparities (nd is a multiple of 16).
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

void BestAndSecond16(std::uint16_t* sad, const std::uint16_t* add, const std::uint16_t* sub,
                     int nd, std::uint16_t* best, int* best_index, std::uint16_t* second) {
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
    const __m256i smaller = LessU16(v, v1);
    v2 = _mm256_blendv_epi8(_mm256_min_epu16(v2, v), v1, smaller);
    i1 = _mm256_blendv_epi8(i1, idx, smaller);
    v1 = _mm256_min_epu16(v1, v);
    idx = _mm256_add_epi16(idx, sixteen);
  }
  const std::uint16_t m = MinU16(v1);
  const __m256i at_min = _mm256_cmpeq_epi16(v1, _mm256_set1_epi16(static_cast<short>(m)));
  const int mind = MinU16(_mm256_blendv_epi8(all, i1, at_min));
  // i1 within mind +- 1: (i1 - (mind - 1)) mod 2^16 < 3.
  const __m256i offset = _mm256_sub_epi16(i1, _mm256_set1_epi16(static_cast<short>(mind - 1)));
  const __m256i excluded = LessU16(offset, _mm256_set1_epi16(3));
  *best = m;
  *best_index = mind;
  *second = MinU16(_mm256_blendv_epi8(v1, v2, excluded));
}

}  // namespace stereoloop::matchers::fast_bm::avx2

#if defined(__clang__)
#pragma clang attribute pop
#elif defined(__GNUC__)
#pragma GCC pop_options
#endif
