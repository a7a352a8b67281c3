// The Gaussian process of the bayes controller: interpolation, the likelihood's gradient against
// finite differences, the fit's length scales, expected improvement.
#include "controllers/gaussian_process.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace stereoloop::controllers::gp {
namespace {

// f(a, b) = sin(6a) + 0.1 b on a 6 x 6 grid of [0, 1]^2: b matters little.
void GridData(std::vector<std::vector<double>>* x, std::vector<double>* y) {
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      const double a = i / 5.0, b = j / 5.0;
      x->push_back({a, b});
      y->push_back(std::sin(6.0 * a) + 0.1 * b);
    }
  }
}

TEST(GaussianProcessTest, InterpolatesItsDataWithLittleVariance) {
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  GridData(&x, &y);
  GaussianProcess gp;
  gp.SetData(x, y);
  for (std::size_t k = 0; k < x.size(); ++k) {
    double mean = 0.0, var = 0.0;
    gp.Predict(x[k], &mean, &var);
    EXPECT_NEAR(mean, y[k], 0.02) << k;
    EXPECT_LT(var, 1e-2) << k;
  }
  // Far from the data the variance returns towards the prior's.
  double mean = 0.0, near = 0.0, far = 0.0;
  gp.Predict({0.5, 0.5}, &mean, &near);
  gp.Predict({3.0, 3.0}, &mean, &far);
  EXPECT_GT(far, 10 * near);
}

TEST(GaussianProcessTest, LikelihoodGradientMatchesFiniteDifferences) {
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  GridData(&x, &y);
  GaussianProcess gp;
  gp.SetData(x, y);
  Hyperparameters h;
  h.log_length = {std::log(0.2), std::log(0.7)};
  h.log_signal = std::log(1.3);
  h.log_noise = std::log(1e-3);
  std::vector<double> g;
  const double value = gp.LogMarginalLikelihood(h, &g);
  ASSERT_TRUE(std::isfinite(value));
  ASSERT_EQ(g.size(), 4u);
  for (int p = 0; p < 4; ++p) {
    const double eps = 1e-5;
    Hyperparameters hp = h, hm = h;
    double* up = p < 2 ? &hp.log_length[p] : p == 2 ? &hp.log_signal : &hp.log_noise;
    double* um = p < 2 ? &hm.log_length[p] : p == 2 ? &hm.log_signal : &hm.log_noise;
    *up += eps;
    *um -= eps;
    const double fd = (gp.LogMarginalLikelihood(hp, nullptr) - gp.LogMarginalLikelihood(hm, nullptr)) /
                      (2 * eps);
    EXPECT_NEAR(g[p], fd, 1e-4 * (1.0 + std::abs(fd))) << "parameter " << p;
  }
}

TEST(GaussianProcessTest, FitRaisesTheLikelihoodAndFindsTheIrrelevantAxis) {
  std::vector<std::vector<double>> x;
  std::vector<double> y;
  GridData(&x, &y);
  GaussianProcess gp;
  gp.SetData(x, y);
  const double before = gp.LogMarginalLikelihood(gp.hyperparameters(), nullptr);
  ASSERT_TRUE(gp.Fit(FitBounds{}, 2, 7));
  const Hyperparameters& h = gp.hyperparameters();
  EXPECT_GT(gp.LogMarginalLikelihood(h, nullptr), before);
  // b moves the target ten times less than a over the box: a longer length scale.
  EXPECT_GT(h.log_length[1], h.log_length[0] + 0.5);
  // Deterministic for a seed.
  GaussianProcess again;
  again.SetData(x, y);
  ASSERT_TRUE(again.Fit(FitBounds{}, 2, 7));
  EXPECT_EQ(again.hyperparameters().log_length, h.log_length);
}

TEST(GaussianProcessTest, LengthPriorPullsSparseFitsTowardsItsMedian) {
  // Four points: the likelihood alone can put a length scale anywhere.
  const std::vector<std::vector<double>> x = {{0.1, 0.2}, {0.8, 0.3}, {0.4, 0.9}, {0.6, 0.6}};
  const std::vector<double> y = {1.0, -0.5, 0.3, 2.0};
  GaussianProcess free_fit, map_fit;
  free_fit.SetData(x, y);
  map_fit.SetData(x, y);
  ASSERT_TRUE(free_fit.Fit(FitBounds{}, 2, 3));
  FitBounds with_prior;
  with_prior.length_prior_sd = 1.0;
  ASSERT_TRUE(map_fit.Fit(with_prior, 2, 3));
  double free_distance = 0.0, map_distance = 0.0;
  for (int i = 0; i < 2; ++i) {
    free_distance += std::abs(free_fit.hyperparameters().log_length[i] - std::log(0.5));
    map_distance += std::abs(map_fit.hyperparameters().log_length[i] - std::log(0.5));
  }
  EXPECT_LT(map_distance, free_distance);
}

TEST(GaussianProcessTest, ExpectedImprovement) {
  EXPECT_NEAR(ExpectedImprovement(0.0, 1.0, 0.0), 1.0 / std::sqrt(2.0 * M_PI), 1e-12);
  EXPECT_DOUBLE_EQ(ExpectedImprovement(1.0, 0.0, 3.0), 2.0);
  EXPECT_DOUBLE_EQ(ExpectedImprovement(3.0, 0.0, 1.0), 0.0);
  // Falls with the mean, rises with the spread.
  EXPECT_GT(ExpectedImprovement(0.0, 1.0, 0.5), ExpectedImprovement(0.2, 1.0, 0.5));
  EXPECT_GT(ExpectedImprovement(1.0, 2.0, 0.5), ExpectedImprovement(1.0, 1.0, 0.5));
  EXPECT_NEAR(NormalCdf(0.0), 0.5, 1e-15);
  EXPECT_NEAR(NormalCdf(1.959963985), 0.975, 1e-9);
}

}  // namespace
}  // namespace stereoloop::controllers::gp
