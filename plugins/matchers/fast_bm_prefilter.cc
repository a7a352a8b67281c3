#include "matchers/fast_bm_prefilter.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <vector>

namespace stereoloop::matchers::fast_bm {
namespace {

inline uchar Clip(int v, int cap) { return static_cast<uchar>(std::clamp(v, -cap, cap) + cap); }

}  // namespace

void PrefilterXSobel(const cv::Mat& src, int cap, cv::Mat* dst) {
  CV_Assert(src.type() == CV_8UC1);
  const int w = src.cols, h = src.rows;
  dst->create(src.size(), CV_8UC1);
  // OpenCV handles rows two at a time and leaves a lone last row at the neutral value.
  const int filtered_rows = h - (h % 2);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 32), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      uchar* out = dst->ptr<uchar>(y);
      if (y >= filtered_rows || w < 2) {
        std::fill(out, out + w, static_cast<uchar>(cap));
        continue;
      }
      const int y_up = y > 0 ? y - 1 : (h > 1 ? 1 : 0);
      const int y_down = y + 1 < h ? y + 1 : y - 1;
      const uchar* __restrict a = src.ptr<uchar>(y_up);
      const uchar* __restrict b = src.ptr<uchar>(y);
      const uchar* __restrict c = src.ptr<uchar>(y_down);
      uchar* __restrict o = out;
      out[0] = out[w - 1] = static_cast<uchar>(cap);
      // Auto-vectorised: 16-bit arithmetic, no dependence between columns.
      const int last = w - 1;  // A local bound, so that GCC can count the iterations.
      const int clip = cap;
      for (int x = 1; x < last; ++x) {
        const int v = (a[x + 1] - a[x - 1]) + 2 * (b[x + 1] - b[x - 1]) + (c[x + 1] - c[x - 1]);
        o[x] = static_cast<uchar>(std::min(std::max(v, -clip), clip) + clip);
      }
    }
  });
}

void PrefilterNormalized(const cv::Mat& src, int size, int cap, cv::Mat* dst) {
  CV_Assert(src.type() == CV_8UC1);
  const int w = src.cols, h = src.rows, half = size / 2;
  dst->create(src.size(), CV_8UC1);
  // OpenCV's fixed point: the weight of the centre term and of the window sum, then >> 10.
  int scale_g = size * size / 8;
  const int scale_s = (1024 + scale_g) / (scale_g * 2);
  scale_g *= scale_s;

  tbb::parallel_for(tbb::blocked_range<int>(0, h, 32), [&](const tbb::blocked_range<int>& r) {
    // Column sums over the window rows [y - half, y + half], rows clamped to the image.
    std::vector<int> col(static_cast<std::size_t>(w + 2 * half + 2));
    int* vsum = col.data() + half + 1;
    const int y_begin = r.begin();
    for (int x = 0; x < w; ++x) {
      int s = 0;
      for (int k = -half; k <= half; ++k) s += src.ptr<uchar>(std::clamp(y_begin + k, 0, h - 1))[x];
      vsum[x] = s;
    }
    for (int y = y_begin; y < r.end(); ++y) {
      if (y > y_begin) {
        const uchar* add = src.ptr<uchar>(std::min(y + half, h - 1));
        const uchar* sub = src.ptr<uchar>(std::max(y - half - 1, 0));
        for (int x = 0; x < w; ++x) vsum[x] += add[x] - sub[x];
      }
      for (int k = 1; k <= half + 1; ++k) {
        vsum[-k] = vsum[0];
        vsum[w - 1 + k] = vsum[w - 1];
      }
      const uchar* prev = src.ptr<uchar>(std::max(y - 1, 0));
      const uchar* curr = src.ptr<uchar>(y);
      const uchar* next = src.ptr<uchar>(std::min(y + 1, h - 1));
      uchar* out = dst->ptr<uchar>(y);
      int sum = 0;
      for (int k = -half; k <= half; ++k) sum += vsum[k];
      for (int x = 0; x < w; ++x) {
        if (x > 0) sum += vsum[x + half] - vsum[x - half - 1];
        const int left = curr[std::max(x - 1, 0)];
        const int right = curr[std::min(x + 1, w - 1)];
        const int centre = curr[x] * 4 + left + right + prev[x] + next[x];
        const int v = (centre * scale_g - sum * scale_s) >> 10;
        out[x] = Clip(v, cap);
      }
    }
  });
}

}  // namespace stereoloop::matchers::fast_bm
