#include "matchers/fast_bm_batch.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <string>

#include "matchers/fast_bm_decide.h"
#include "matchers/fast_bm_speckle_sums.h"
#include "stereoloop/error.h"

namespace stereoloop::matchers::fast_bm {
namespace {

// Rows per block of the pass. Each block fills a histogram of its own, and the blocks are added
// in order, so the sums do not depend on how the blocks are spread over threads.
constexpr int kBlockRows = 16;

}  // namespace

SearchDecisionBatch::SearchDecisionBatch(std::shared_ptr<const SearchResult> search,
                                         std::vector<BmParams> points)
    : search_(std::move(search)), points_(std::move(points)) {
  for (const BmParams& p : points_) {
    const bool lr_check = p.disp12_max_diff >= 0;
    const bool speckle = p.speckle_window_size > 0 && p.speckle_range >= 0;
    // Both run on BM's 16-bit map (OpenCV's validateDisparity / filterSpeckles): such a point's
    // mask is not a threshold on stored per-pixel numbers, and its map holds values only where
    // valid. The valid values stay the search's (SharesValues).
    if (lr_check || speckle) masks_only_ = false;
  }
  speckle_sums_ = !masks_only_ && SpeckleSummable(points_);
}

Disparity SearchDecisionBatch::Map(int k) const {
  if (k < 0 || k >= size()) {
    throw InvalidArgument("decision batch: point " + std::to_string(k) + " of " +
                          std::to_string(size()) + " asked for");
  }
  return Decide(*search_, points_[static_cast<std::size_t>(k)]);
}

Disparity SearchDecisionBatch::Values() const {
  BmParams undecided = points_.front();
  undecided.texture_threshold = 0;
  undecided.uniqueness_ratio = 0;
  undecided.disp12_max_diff = -1;
  undecided.speckle_window_size = 0;
  return Decide(*search_, undecided);
}

ValidSums SearchDecisionBatch::SumValid(const cv::Rect& region,
                                        const std::vector<cv::Mat>& terms) const {
  const cv::Size size = search_->disparity16.size();
  CheckTerms(size, terms);
  // Every point's valid pixels lie in the rows and columns the decisions write (as Decide).
  const BmGeometry g(size, points_.front());
  const int x0 = std::max(g.roi.x, g.search_x0);
  const int x1 = std::max(x0, std::min(g.roi.x + g.roi.width, g.search_x1));
  const cv::Rect writable(x0, g.rows_y0, x1 - x0, g.rows_y1 - g.rows_y0);
  if (!masks_only_ && !speckle_sums_) {
    return DecisionBatch::SumValid(region, terms);  // The left-right check: map by map.
  }
  ValidSums out = ThresholdSums(region & writable, terms);
  if (speckle_sums_) {
    // Less what each point's filter removes from what its thresholds keep.
    const ValidSums removed = SpeckleRemovedSums(*search_, points_, writable, region, terms);
    for (std::size_t k = 0; k < points_.size(); ++k) {
      out.count[k] -= removed.count[k];
      for (std::size_t j = 0; j < terms.size(); ++j) out.sums[k][j] -= removed.sums[k][j];
    }
  }
  return out;
}

ValidSums SearchDecisionBatch::ThresholdSums(const cv::Rect& area,
                                             const std::vector<cv::Mat>& terms) const {
  // The textureThreshold values, increasing; a pixel's rank is how many of them its texture sum
  // reaches, and point k accepts ranks above its threshold's index.
  std::vector<int> thresholds;
  for (const BmParams& p : points_) thresholds.push_back(p.texture_threshold);
  std::sort(thresholds.begin(), thresholds.end());
  thresholds.erase(std::unique(thresholds.begin(), thresholds.end()), thresholds.end());
  const int ranks = static_cast<int>(thresholds.size()) + 1;
  std::vector<uint16_t> rank_of(65536);  // Texture sums are 16-bit (SearchResult::texture).
  for (int tex = 0, r = 0; tex < 65536; ++tex) {
    while (r < ranks - 1 && thresholds[static_cast<std::size_t>(r)] <= tex) ++r;
    rank_of[static_cast<std::size_t>(tex)] = static_cast<uint16_t>(r);
  }

  const std::size_t stride = terms.size() + 1;  // A cell: its count, then its sums.
  const std::size_t cells = static_cast<std::size_t>(ranks) * kRatioCells;
  const int blocks = area.area() > 0 ? (area.height + kBlockRows - 1) / kBlockRows : 0;
  std::vector<std::vector<double>> partial(static_cast<std::size_t>(blocks));
  tbb::parallel_for(tbb::blocked_range<int>(0, blocks, 1), [&](const tbb::blocked_range<int>& r) {
    std::vector<const double*> term_rows(terms.size());
    std::vector<const uchar*> flag_rows(terms.size());
    for (int b = r.begin(); b < r.end(); ++b) {
      std::vector<double>& h = partial[static_cast<std::size_t>(b)];
      h.assign(cells * stride, 0.0);
      const int y_end = std::min(area.y + area.height, area.y + (b + 1) * kBlockRows);
      for (int y = area.y + b * kBlockRows; y < y_end; ++y) {
        const ushort* texture = search_->texture.ptr<ushort>(y);
        const uchar* ratio = search_->rejecting_ratio.ptr<uchar>(y);
        for (std::size_t j = 0; j < terms.size(); ++j) {
          const bool flag = terms[j].type() == CV_8UC1;
          term_rows[j] = flag ? nullptr : terms[j].ptr<double>(y);
          flag_rows[j] = flag ? terms[j].ptr<uchar>(y) : nullptr;
        }
        for (int x = area.x; x < area.x + area.width; ++x) {
          const std::size_t cell =
              static_cast<std::size_t>(rank_of[texture[x]]) * kRatioCells +
              std::min<int>(ratio[x], kRatioCells - 1);
          double* c = h.data() + cell * stride;
          c[0] += 1.0;
          for (std::size_t j = 0; j < terms.size(); ++j) {
            c[j + 1] += term_rows[j] != nullptr ? term_rows[j][x] : (flag_rows[j][x] != 0 ? 1.0 : 0.0);
          }
        }
      }
    }
  });
  // The blocks in order, then suffix sums along the ratio and then along the rank (no
  // subtraction, so no cancellation): cell (r, q) then holds every pixel of rank >= r and
  // rejecting ratio >= q.
  std::vector<double> s(cells * stride, 0.0);
  for (const auto& h : partial) {
    for (std::size_t i = 0; i < s.size(); ++i) s[i] += h[i];
  }
  auto at = [&](int r, int q) {
    return s.data() +
           (static_cast<std::size_t>(r) * kRatioCells + static_cast<std::size_t>(q)) * stride;
  };
  for (int r = 0; r < ranks; ++r) {
    for (int q = kRatioCells - 2; q >= 0; --q) {
      for (std::size_t j = 0; j < stride; ++j) at(r, q)[j] += at(r, q + 1)[j];
    }
  }
  for (int r = ranks - 2; r >= 0; --r) {
    for (int q = 0; q < kRatioCells; ++q) {
      for (std::size_t j = 0; j < stride; ++j) at(r, q)[j] += at(r + 1, q)[j];
    }
  }
  ValidSums out;
  out.count.resize(points_.size());
  out.sums.resize(points_.size());
  for (std::size_t k = 0; k < points_.size(); ++k) {
    const BmParams& p = points_[k];
    // Kept iff texture >= textureThreshold (rank above its index) and the rejecting ratio
    // exceeds uniquenessRatio (ratio >= u + 1; u = 0 keeps all, as every ratio is >= 1).
    const int r = static_cast<int>(std::lower_bound(thresholds.begin(), thresholds.end(),
                                                    p.texture_threshold) -
                                   thresholds.begin()) +
                  1;
    const double* c = at(r, std::min(p.uniqueness_ratio + 1, kRatioCells - 1));
    out.count[k] = c[0];
    out.sums[k].assign(c + 1, c + stride);
  }
  return out;
}

}  // namespace stereoloop::matchers::fast_bm
