#include "matchers/fast_bm_decide.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <opencv2/calib3d.hpp>

namespace stereoloop::matchers::fast_bm {
namespace {

// Texture, then uniqueness (BM's order; both only reject). Vectorisable: no branches that
// depend on other pixels.
inline bool Accepted(int texture, int rejecting_ratio, int texture_threshold, int u) {
  return texture >= texture_threshold && u < rejecting_ratio;
}

// Without left-right check and speckle filter: value, valid and margin in one pass.
Disparity DecideDirect(const SearchResult& search, const BmParams& p, const BmGeometry& g) {
  const cv::Size size = search.disparity16.size();
  Disparity out;
  // Every pixel is written once below (no zero-fill pass first).
  out.value.create(size, CV_32FC1);
  out.valid.create(size, CV_8UC1);
  out.uniqueness_margin.create(size, CV_32FC1);
  out.roi = cv::Rect(0, 0, size.width, size.height);
  const int u = p.uniqueness_ratio, t = p.texture_threshold;
  // Valid ROI columns that the search reached (with minDisparity < 0 it stops at
  // width + minDisparity, inside the ROI).
  const int x0 = std::max(g.roi.x, g.search_x0);
  const int x1 = std::max(x0, std::min(g.roi.x + g.roi.width, g.search_x1));
  tbb::parallel_for(
      tbb::blocked_range<int>(0, size.height, 32), [&](const tbb::blocked_range<int>& r) {
        for (int y = r.begin(); y < r.end(); ++y) {
          float* value = out.value.ptr<float>(y);
          uchar* valid = out.valid.ptr<uchar>(y);
          float* margin = out.uniqueness_margin.ptr<float>(y);
          const bool searched = y >= g.rows_y0 && y < g.rows_y1;
          const int a = searched ? x0 : size.width, b = searched ? x1 : size.width;
          std::fill(value, value + a, 0.0f);
          std::fill(valid, valid + a, uchar{0});
          std::fill(margin, margin + a, 0.0f);
          if (searched) {
            const short* disp = search.disparity16.ptr<short>(y);
            const uchar* ratio = search.rejecting_ratio.ptr<uchar>(y);
            const ushort* texture = search.texture.ptr<ushort>(y);
            const float* margin_in = search.margin.ptr<float>(y);
            // Branch-free so that GCC vectorises it; x / 16 is exact, as in FromFixedPoint.
            const ushort t16 = static_cast<ushort>(t);
            const uchar u8 = static_cast<uchar>(u);
            for (int x = a; x < b; ++x) {
              valid[x] =
                  static_cast<uchar>(-static_cast<int>((texture[x] >= t16) & (ratio[x] > u8)));
            }
            for (int x = a; x < b; ++x) {
              value[x] = valid[x] != 0 ? static_cast<float>(disp[x]) * 0.0625f : 0.0f;
              margin[x] = valid[x] != 0 ? margin_in[x] : 0.0f;
            }
          }
          std::fill(value + b, value + size.width, 0.0f);
          std::fill(valid + b, valid + size.width, uchar{0});
          std::fill(margin + b, margin + size.width, 0.0f);
        }
      });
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
  out.uniqueness_margin = cv::Mat::zeros(size, CV_32FC1);
  search.margin.copyTo(out.uniqueness_margin, out.valid);
  return out;
}

}  // namespace stereoloop::matchers::fast_bm
