#include "matchers/fast_bm_decide.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/hal/intrin.hpp>

namespace stereoloop::matchers::fast_bm {
namespace {

// Texture, then uniqueness (BM's order; both only reject). Vectorisable: no branches that
// depend on other pixels.
inline bool Accepted(int texture, int rejecting_ratio, int texture_threshold, int u) {
  return texture >= texture_threshold && u < rejecting_ratio;
}

// valid[x] = 255 where texture[x] >= t and ratio[x] > u, else 0, for x in [a, b): 16 pixels per
// step with OpenCV's universal intrinsics (explicit 128-bit types, as the search), the tail
// scalar. GCC does not vectorise the scalar form: the byte stores may alias the inputs.
void MaskRow(const ushort* texture, const uchar* ratio, ushort t, uchar u, int a, int b,
             uchar* valid) {
  int x = a;
#if CV_SIMD128
  const cv::v_uint16x8 vt = cv::v_setall_u16(t);
  const cv::v_uint8x16 vu = cv::v_setall_u8(u);
  for (; x + 16 <= b; x += 16) {
    // Saturating pack: a 0xffff lane becomes 255, a 0 lane 0.
    const cv::v_uint8x16 textured =
        cv::v_pack(cv::v_load(texture + x) >= vt, cv::v_load(texture + x + 8) >= vt);
    cv::v_store(valid + x, textured & (cv::v_load(ratio + x) > vu));
  }
#endif
  for (; x < b; ++x) valid[x] = texture[x] >= t && ratio[x] > u ? uchar{255} : uchar{0};
}

// Without left-right check and speckle filter: only the valid mask is new. The value and margin
// maps are stage 2's own buffers, shared read-only (Disparity's contract): a uniqueness or texture
// change reads 3 bytes and writes 1 byte per pixel.
Disparity DecideDirect(const SearchResult& search, const BmParams& p, const BmGeometry& g) {
  const cv::Size size = search.disparity16.size();
  Disparity out;
  out.value = search.value;
  out.uniqueness_margin = search.margin;
  out.best_cost = search.best;
  out.cost_curvature = search.curvature;
  out.cost_right_disparity = search.right_value;
  out.valid.create(size, CV_8UC1);  // Every pixel is written once below (no zero-fill first).
  out.roi = cv::Rect(0, 0, size.width, size.height);
  // Valid ROI columns that the search reached (with minDisparity < 0 it stops at
  // width + minDisparity, inside the ROI).
  const int x0 = std::max(g.roi.x, g.search_x0);
  const int x1 = std::max(x0, std::min(g.roi.x + g.roi.width, g.search_x1));
  const ushort t16 = static_cast<ushort>(p.texture_threshold);
  const uchar u8 = static_cast<uchar>(p.uniqueness_ratio);
  auto rows = [&](int y_begin, int y_end) {
    for (int y = y_begin; y < y_end; ++y) {
      uchar* valid = out.valid.ptr<uchar>(y);
      const bool searched = y >= g.rows_y0 && y < g.rows_y1;
      const int a = searched ? x0 : size.width, b = searched ? x1 : size.width;
      std::fill(valid, valid + a, uchar{0});
      if (searched) {
        MaskRow(search.texture.ptr<ushort>(y), search.rejecting_ratio.ptr<uchar>(y), t16, u8, a, b,
                valid);
      }
      std::fill(valid + b, valid + size.width, uchar{0});
    }
  };
  // One pass of a few bytes per pixel: below about 256 K pixels a parallel loop costs more in
  // scheduling than it saves (and a sweep already runs its evaluations in parallel).
  if (size.area() < (1 << 18)) {
    rows(0, size.height);
  } else {
    tbb::parallel_for(tbb::blocked_range<int>(0, size.height, 64),
                      [&](const tbb::blocked_range<int>& r) { rows(r.begin(), r.end()); });
  }
  return out;
}

}  // namespace

Disparity Decide(const SearchResult& search, const BmParams& p) {
  const cv::Size size = search.disparity16.size();
  const BmGeometry g(size, p);
  const bool lr_check = p.disp12_max_diff >= 0;
  const bool speckle = p.speckle_window_size > 0 && p.speckle_range >= 0;
  if (!lr_check && !speckle) return DecideDirect(search, p, g);

  const short filtered = g.Filtered(p);
  cv::Mat disp16(size, CV_16SC1, cv::Scalar::all(filtered));
  // The left-right check picks, among left pixels that land on one right pixel, the one of least
  // cost: the best SAD, as OpenCV's 16-bit kernel hands it over (see the parity test for its
  // 32-bit kernel).
  cv::Mat cost;
  if (lr_check) cost.create(size, p.UseShorts() ? CV_16SC1 : CV_32SC1);
  const int u = p.uniqueness_ratio, t = p.texture_threshold;

  // The searched columns include the margins outside the valid ROI: the check sees them.
  tbb::parallel_for(tbb::blocked_range<int>(g.rows_y0, g.rows_y1, 32),
                    [&](const tbb::blocked_range<int>& r) {
                      for (int y = r.begin(); y < r.end(); ++y) {
                        const short* disp_in = search.disparity16.ptr<short>(y);
                        const uchar* ratio = search.rejecting_ratio.ptr<uchar>(y);
                        const ushort* texture = search.texture.ptr<ushort>(y);
                        short* disp = disp16.ptr<short>(y);
                        for (int x = g.search_x0; x < g.search_x1; ++x) {
                          if (Accepted(texture[x], ratio[x], t, u)) disp[x] = disp_in[x];
                        }
                        if (lr_check) {
                          const int* best = search.best.ptr<int>(y);
                          if (cost.type() == CV_16SC1) {
                            short* c = cost.ptr<short>(y);
                            for (int x = g.search_x0; x < g.search_x1; ++x)
                              c[x] = static_cast<short>(best[x]);
                          } else {
                            int* c = cost.ptr<int>(y);
                            for (int x = g.search_x0; x < g.search_x1; ++x) c[x] = best[x];
                          }
                        }
                      }
                    });

  if (lr_check) {
    cv::validateDisparity(disp16, cost, p.min_disparity, p.num_disparities, p.disp12_max_diff);
  }
  // The left and right margins of the valid ROI go invalid after the check (which saw them).
  for (int y = g.rows_y0; y < g.rows_y1; ++y) {
    short* disp = disp16.ptr<short>(y);
    for (int x = 0; x < g.roi.x; ++x) disp[x] = filtered;
    for (int x = g.roi.x + g.roi.width; x < size.width; ++x) disp[x] = filtered;
  }
  if (speckle) cv::filterSpeckles(disp16, filtered, p.speckle_window_size, p.speckle_range);

  Disparity out = Disparity::FromFixedPoint(disp16, p.min_disparity);
  out.uniqueness_margin = search.margin;  // Shared read-only, as in DecideDirect.
  out.best_cost = search.best;
  out.cost_curvature = search.curvature;
  out.cost_right_disparity = search.right_value;
  return out;
}

}  // namespace stereoloop::matchers::fast_bm
