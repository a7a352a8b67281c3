// fast-bm's two innermost loops for AVX2 (fast_bm_search_avx2.cc), chosen at run time by
// stereoloop/simd.h's level: the column-sum update of the SAD search's row move and the
// per-pixel best / second-best scan. The same integer arithmetic as the 128-bit loops in
// fast_bm_search.cc, in 32- and 16-lane vectors: bit-identical results.
#pragma once

#include <cstdint>

namespace stereoloop::matchers::fast_bm::avx2 {

// v[d] += |la - ra[d]| - |ls - rs[d]| for d < nd, in 16-bit wrapping arithmetic (nd a multiple of
// 16): one window column's SADs moved down a row.
void MoveColumn16(std::uint16_t* v, std::uint8_t la, const std::uint8_t* ra, std::uint8_t ls,
                  const std::uint8_t* rs, int nd);

// The window SAD moved one column right (sad += add - sub, when add is not null), then its
// smallest value, the first index of it and the smallest value outside that index +-1 (nd a
// multiple of 16), as fast_bm_search.cc's BestAndSecond16.
void BestAndSecond16(std::uint16_t* sad, const std::uint16_t* add, const std::uint16_t* sub,
                     int nd, std::uint16_t* best, int* best_index, std::uint16_t* second);

}  // namespace stereoloop::matchers::fast_bm::avx2
