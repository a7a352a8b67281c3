// fast-bm's innermost loops for AVX2 (fast_bm_search_avx2.cc), chosen at run time by
// stereoloop/simd.h's level: the SAD search's row move (every column sum), the per-pixel
// best / second-best scan, and the row's finish (sub-pixel fit, ratio, margin). The same integer arithmetic as the 128-bit loops in
// fast_bm_search.cc, in 32- and 16-lane vectors: bit-identical results.
#pragma once

#include <cstdint>

namespace stereoloop::matchers::fast_bm::avx2 {

// One row move of every window column, in 16-bit wrapping arithmetic (nd a multiple of 16):
// columns[i * nd + d] += |la_row[lcol[i]] - ra_row[rcol[i] + d]|
//                        - |ls_row[lcol[i]] - rs_row[rcol[i] + d]|   for i < ncols, d < nd,
// where la/ra are the rows entering the window and ls/rs the rows leaving it.
void MoveRow16(std::uint16_t* columns, int ncols, int nd, const int* lcol, const int* rcol,
               const std::uint8_t* la_row, const std::uint8_t* ra_row,
               const std::uint8_t* ls_row, const std::uint8_t* rs_row);

// The window SAD moved one column right (sad += add - sub, when add is not null), then its
// smallest value, the first index of it and the smallest value outside that index +-1 (nd a
// multiple of 16), as fast_bm_search.cc's BestAndSecond16.
void BestAndSecond16(std::uint16_t* sad, const std::uint16_t* add, const std::uint16_t* sub,
                     int nd, std::uint16_t* best, int* best_index, std::uint16_t* second);

// The right view's winners of one row, updated by ScanRow16: per right column the least cost
// any pixel of the row gave it (`best`, width entries) and that disparity (`disparity`); x0 is
// the image column of the scan's pixel 0, max_disparity BM's largest disparity.
struct RightView {
  std::uint16_t* best;
  short* disparity;
  int width;
  int max_disparity;
  int x0;
};

// A whole row of the scan: pixel j (0 <= j < count) of the row is the window whose first column
// is column first + j of `columns` (column sums, nd each; `sad` holds pixel 0's window SAD on
// entry): the window moved right from pixel 1 on, then its best SAD, runner-up outside
// index +-1, the SADs at index -1 and +1 (mirrored at the ends) and the index, stored at j, and
// when `right` is given the right view's winners updated from the window's costs. The same as
// BestAndSecond16 and fast_bm_search.cc's right-view update pixel by pixel, without a call each.
void ScanRow16(std::uint16_t* sad, const std::uint16_t* columns, int nd, int half, int first,
               int count, int* best, int* second, int* prev, int* next, int* index,
               const RightView* right);

// fast_bm_finish_row.h's FinishRow, compiled for AVX2 (4 doubles a division).
void FinishRow(const int* best, const int* second, const int* prev, const int* next,
               const int* index, int count, int num_disparities, int min_disparity,
               short* disparity16, float* value, int* curvature, unsigned char* ratio,
               float* margin);

}  // namespace stereoloop::matchers::fast_bm::avx2
