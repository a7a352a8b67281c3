// The streaming feature pass against the features' definitions (docs/metrics.md), computed here
// the slow way, pixel by pixel, on real matcher output.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <random>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/core/utility.hpp>

#include "stereoloop/confidence_features.h"
#include "stereoloop/matcher.h"
#include "stereoloop/observation.h"
#include "stereoloop/registry.h"
#include "stereoloop/scene.h"
#include "stereoloop/simd.h"

namespace stereoloop::metrics::feature_definitions {
namespace {

const StereoPair& Synthetic() {
  static const StereoPair pair = LoadScene("synthetic");
  return pair;
}

// The definitions, one pixel at a time, in double precision.
class Reference {
 public:
  Reference(const Observation& o, const ParameterSet& p, bool costs)
      : o_(o), d_(o.disparity().value), ok_(o.ValidMask()), costs_(costs) {
    min_d_ = p.count("minDisparity") ? p.at("minDisparity") : 0.0;
    num_d_ = p.count("numDisparities") ? p.at("numDisparities") : 64.0;
    block_ = p.count("blockSize") ? p.at("blockSize") : 21.0;  // BM's default
  }

  std::vector<double> At(int x, int y) const {
    const int w = d_.cols, h = d_.rows;
    const cv::Mat& l = o_.pair().left;
    const cv::Mat& r = o_.pair().right;
    const double d = d_.at<float>(y, x);
    std::vector<double> f;
    // lr-diff: against the right view's run, or with costs the right view from the same costs.
    const int xr = x - static_cast<int>(std::floor(d + 0.5));
    double lr = 8.0;
    if (costs_) {
      const cv::Mat& right = o_.disparity().cost_right_disparity;
      if (xr >= 0 && xr < w && std::isfinite(right.at<float>(y, xr))) {
        lr = std::min(8.0, std::abs(d - right.at<float>(y, xr)));
      }
    } else {
      const Disparity& right = o_.RightDisparity();
      if (xr >= 0 && xr < w && right.valid.at<uchar>(y, xr)) {
        lr = std::min(8.0, std::abs(d - right.value.at<float>(y, xr)));
      }
    }
    f.push_back(lr);
    // mean-deviation-5, median-deviation-3
    const auto window = [&](int radius, auto&& fn) {
      for (int v = std::max(0, y - radius); v <= std::min(h - 1, y + radius); ++v) {
        for (int u = std::max(0, x - radius); u <= std::min(w - 1, x + radius); ++u) fn(u, v);
      }
    };
    const auto stats = [&](int radius, double* mean, double* sd) {
      double n = 0, s = 0, s2 = 0;
      window(radius, [&](int u, int v) {
        if (!ok_.at<uchar>(v, u)) return;
        const double e = d_.at<float>(v, u);
        n += 1;
        s += e;
        s2 += e * e;
      });
      *mean = s / n;
      *sd = std::sqrt(std::max(0.0, s2 / n - *mean * *mean));
    };
    double mean5, sd5, mean15, sd15;
    stats(2, &mean5, &sd5);
    stats(7, &mean15, &sd15);
    f.push_back(std::abs(d - mean5));
    std::vector<double> nine;
    for (int v = y - 1; v <= y + 1; ++v) {
      for (int u = x - 1; u <= x + 1; ++u) {
        const bool inside = u >= 0 && u < w && v >= 0 && v < h;
        nine.push_back(inside && ok_.at<uchar>(v, u) ? d_.at<float>(v, u) : d);
      }
    }
    std::nth_element(nine.begin(), nine.begin() + 4, nine.end());
    f.push_back(std::abs(d - nine[4]));
    f.push_back(sd5);
    f.push_back(sd15);
    // border-distance, disparity-position
    f.push_back(std::min({x - d, w - 1.0 - x, static_cast<double>(std::min(y, h - 1 - y))}));
    f.push_back((d - min_d_) / num_d_);
    // texture: |Sobel x| / 8 with replicated edges, mean over 9x9 inside the image.
    const auto L = [&](int u, int v) {
      return static_cast<double>(l.at<uchar>(std::clamp(v, 0, h - 1), std::clamp(u, 0, w - 1)));
    };
    double tex = 0, n9 = 0;
    window(4, [&](int u, int v) {
      const double g = (L(u + 1, v - 1) - L(u - 1, v - 1)) + 2 * (L(u + 1, v) - L(u - 1, v)) +
                       (L(u + 1, v + 1) - L(u - 1, v + 1));
      tex += std::abs(g) / 8.0;
      n9 += 1;
    });
    f.push_back(tex / n9);
    // distinctiveness
    double distinct = 1e30;
    for (int s : {2, 4, 8}) {
      const auto mean_at = [&](int cx) {
        double sum = 0, n = 0;
        for (int v = std::max(0, y - 3); v <= std::min(h - 1, y + 3); ++v) {
          for (int u = std::max(0, cx - 3); u <= std::min(w - 1, cx + 3); ++u) {
            sum += std::abs(L(u, v) - L(std::min(u + s, w - 1), v));
            n += 1;
          }
        }
        return sum / n;
      };
      distinct = std::min({distinct, mean_at(x), mean_at(std::max(0, x - s))});
    }
    f.push_back(distinct);
    // match-error, zero-shift-gain
    double match = 0, n_valid = 0, zero = 0, n5 = 0;
    window(2, [&](int u, int v) {
      zero += std::abs(L(u, v) - r.at<uchar>(v, u));
      n5 += 1;
      if (!ok_.at<uchar>(v, u)) return;
      const int ur = u - static_cast<int>(std::floor(d_.at<float>(v, u) + 0.5));
      match += (ur >= 0 && ur < w) ? std::abs(L(u, v) - r.at<uchar>(v, ur)) : 255.0;
      n_valid += 1;
    });
    f.push_back(match / n_valid);
    f.push_back(zero / n5 - match / n_valid);
    if (costs_) {
      const Disparity& disparity = o_.disparity();
      const float m = disparity.uniqueness_margin.at<float>(y, x);
      f.push_back(std::isfinite(m) ? m : 3.0);
      f.push_back(disparity.best_cost.at<int>(y, x) / (block_ * block_));
      f.push_back(disparity.cost_curvature.at<int>(y, x) / (block_ * block_));
      f.push_back(block_);  // block-size
    }
    return f;
  }

 private:
  const Observation& o_;
  const cv::Mat& d_;
  const cv::Mat& ok_;
  bool costs_;
  double min_d_, num_d_, block_;
};

// Every pixel's features through the parallel pass: row y, feature j at columns
// [j * width, (j + 1) * width). Invalid pixels' values are unspecified but deterministic.
cv::Mat AllFeatures(const ConfidenceFeatures& features) {
  cv::Mat m(features.valid().rows, features.valid().cols * features.count(), CV_32F);
  features.ForEachRow([&](const FeatureRow& row) {
    for (int j = 0; j < features.count(); ++j) {
      const float* v = row.values[static_cast<std::size_t>(j)];
      std::copy(v, v + row.width, m.ptr<float>(row.y) + j * row.width);
    }
  });
  return m;
}

struct Case {
  const char* matcher;
  FeatureInputs inputs;
};

class ConfidenceFeaturesDefinition : public ::testing::TestWithParam<Case> {};

TEST_P(ConfidenceFeaturesDefinition, StreamingPassEqualsTheDefinitions) {
  const Case c = GetParam();
  const ParameterSet params = {{"numDisparities", 64}, {"blockSize", 11}};
  const auto matcher = MatcherRegistry::Instance().Create(c.matcher);
  matcher->SetCostRightView(true);
  const Observation o(Synthetic(), matcher->Compute(Synthetic(), params), std::nullopt,
                      MatchSource{matcher.get(), params});
  const ConfidenceFeatures features(o, c.inputs);
  const Reference reference(o, params, c.inputs == FeatureInputs::kDisparityAndCosts);
  ASSERT_EQ(features.count(), static_cast<int>(ConfidenceFeatureNames(c.inputs).size()));

  // The whole map through the parallel pass, and the pixels to check: random valid ones plus
  // the valid pixels nearest the four corners (where every window is clipped).
  const cv::Mat& valid = features.valid();
  std::vector<cv::Point> pixels;
  std::mt19937 rng(7);
  std::vector<cv::Point> all;
  cv::findNonZero(valid, all);
  ASSERT_GT(all.size(), 1000u);
  for (int i = 0; i < 400; ++i) pixels.push_back(all[rng() % all.size()]);
  for (const cv::Point corner : {cv::Point(0, 0), cv::Point(valid.cols - 1, 0),
                                 cv::Point(0, valid.rows - 1),
                                 cv::Point(valid.cols - 1, valid.rows - 1)}) {
    pixels.push_back(*std::min_element(all.begin(), all.end(), [&](cv::Point a, cv::Point b) {
      return cv::norm(a - corner) < cv::norm(b - corner);
    }));
  }
  cv::Mat streamed(static_cast<int>(valid.total()), features.count(), CV_32F);
  std::mutex mutex;
  std::vector<int> rows_seen(static_cast<std::size_t>(valid.rows), 0);
  features.ForEachRow([&](const FeatureRow& row) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      ++rows_seen[static_cast<std::size_t>(row.y)];
    }
    ASSERT_EQ(row.width, valid.cols);
    for (int x = 0; x < row.width; ++x) {
      float* out = streamed.ptr<float>(row.y * valid.cols + x);
      for (int j = 0; j < features.count(); ++j) out[j] = row.values[static_cast<std::size_t>(j)][x];
    }
  });
  EXPECT_EQ(std::count(rows_seen.begin(), rows_seen.end(), 1), valid.rows) << "each row once";

  const std::vector<std::string> names = ConfidenceFeatureNames(c.inputs);
  for (const cv::Point p : pixels) {
    const std::vector<double> want = reference.At(p.x, p.y);
    ASSERT_EQ(want.size(), names.size());
    const float* got = streamed.ptr<float>(p.y * valid.cols + p.x);
    std::vector<float> single(names.size());
    features.Values(p.x, p.y, single.data());
    for (std::size_t j = 0; j < names.size(); ++j) {
      EXPECT_NEAR(got[j], want[j], 2e-3 * std::max(1.0, std::abs(want[j])))
          << names[j] << " at (" << p.x << ", " << p.y << ")";
      EXPECT_EQ(got[j], single[j]) << names[j] << ": one row alone gives the same";
    }
  }
}

TEST_P(ConfidenceFeaturesDefinition, AnyNumberOfThreadsGivesTheSameFeatures) {
  const Case c = GetParam();
  const ParameterSet params = {{"numDisparities", 64}};
  const auto matcher = MatcherRegistry::Instance().Create(c.matcher);
  matcher->SetCostRightView(true);
  const Observation o(Synthetic(), matcher->Compute(Synthetic(), params), std::nullopt,
                      MatchSource{matcher.get(), params});
  const ConfidenceFeatures features(o, c.inputs);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const cv::Mat one = AllFeatures(features);
  cv::setNumThreads(4);
  const cv::Mat four = AllFeatures(features);
  cv::setNumThreads(threads);
  // Invalid pixels' values are unspecified but deterministic: compare everything.
  EXPECT_EQ(cv::norm(one, four, cv::NORM_INF), 0.0);
}

TEST_P(ConfidenceFeaturesDefinition, EverySimdLevelGivesTheSameFeaturesBitForBit) {
  if (SupportedSimdLevel() == SimdLevel::kBaseline) {
    GTEST_SKIP() << "this CPU (or build) has only the baseline kernels: nothing to compare";
  }
  const Case c = GetParam();
  const ParameterSet params = {{"numDisparities", 64}, {"blockSize", 9}};
  const auto matcher = MatcherRegistry::Instance().Create(c.matcher);
  matcher->SetCostRightView(true);
  // An odd width, so that the last vector of every row runs past the image on both levels.
  const StereoPair& full = Synthetic();
  StereoPair pair = full;
  const cv::Rect crop(0, 0, full.left.cols - 13, full.left.rows - 7);
  pair.left = full.left(crop).clone();
  pair.right = full.right(crop).clone();
  pair.ground_truth.reset();
  const Observation o(pair, matcher->Compute(pair, params), std::nullopt,
                      MatchSource{matcher.get(), params});
  const ConfidenceFeatures features(o, c.inputs);
  const SimdLevel before = ActiveSimdLevel();
  ASSERT_EQ(SetSimdLevel(SimdLevel::kBaseline), SimdLevel::kBaseline);
  const cv::Mat baseline = AllFeatures(features);
  const SimdLevel best = SetSimdLevel(SupportedSimdLevel());
  const cv::Mat wide = AllFeatures(features);
  SetSimdLevel(before);
  ASSERT_NE(best, SimdLevel::kBaseline);
  EXPECT_EQ(cv::norm(baseline, wide, cv::NORM_INF), 0.0)
      << SimdLevelName(best) << " differs from the baseline kernels";
}

INSTANTIATE_TEST_SUITE_P(Matchers, ConfidenceFeaturesDefinition,
                         ::testing::Values(Case{"opencv-bm", FeatureInputs::kDisparity},
                                           Case{"fast-bm", FeatureInputs::kDisparityAndCosts},
                                           Case{"opencv-sgbm", FeatureInputs::kDisparity}),
                         [](const auto& info) {
                           std::string name = info.param.matcher;
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

}  // namespace
}  // namespace stereoloop::metrics::feature_definitions
