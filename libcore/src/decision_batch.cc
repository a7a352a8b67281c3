#include "stereoloop/decision_batch.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "stereoloop/error.h"

namespace stereoloop {

void DecisionBatch::CheckTerms(cv::Size size, const std::vector<cv::Mat>& terms) {
  for (const cv::Mat& t : terms) {
    if ((t.type() != CV_64FC1 && t.type() != CV_8UC1) || t.size() != size) {
      throw InvalidArgument(
          "decision batch: a term map is neither CV_64FC1 nor CV_8UC1 of the image's size");
    }
  }
}

ValidSums DecisionBatch::SumValid(const cv::Rect& region, const std::vector<cv::Mat>& terms) const {
  if (!SharesValues()) {
    throw InvalidArgument(
        "decision batch: SumValid needs points whose maps share their values, and this batch's "
        "points differ in values");
  }
  ValidSums out;
  out.count.resize(static_cast<std::size_t>(size()));
  out.sums.resize(out.count.size());
  // Isolated: the caller may itself run in a parallel loop over groups of points.
  tbb::this_task_arena::isolate([&] {
    tbb::parallel_for(0, size(), [&](int k) {
      const Disparity d = Map(k);
      CheckTerms(d.valid.size(), terms);  // Before any read: each task may come first.
      const cv::Rect area = region & cv::Rect(0, 0, d.valid.cols, d.valid.rows);
      double count = 0.0;
      std::vector<double> sums(terms.size(), 0.0);
      for (int y = area.y; y < area.y + area.height; ++y) {
        const uchar* valid = d.valid.ptr<uchar>(y);
        for (int x = area.x; x < area.x + area.width; ++x) {
          if (!valid[x]) continue;
          count += 1.0;
          for (std::size_t j = 0; j < terms.size(); ++j) {
            sums[j] += terms[j].type() == CV_8UC1 ? (terms[j].ptr<uchar>(y)[x] != 0 ? 1.0 : 0.0)
                                                  : terms[j].ptr<double>(y)[x];
          }
        }
      }
      out.count[static_cast<std::size_t>(k)] = count;
      out.sums[static_cast<std::size_t>(k)] = std::move(sums);
    });
  });
  return out;
}

}  // namespace stereoloop
