#include "matchers/fast_bm_cache.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <atomic>
#include <stdexcept>

namespace stereoloop::matchers::fast_bm {
namespace {

using Cache = OnceCache<PrefilteredPair>;

PrefilteredPair Value(int v) {
  PrefilteredPair p;
  p.left = cv::Mat(2, 2, CV_8UC1, cv::Scalar::all(v));
  return p;
}

TEST(OnceCacheTest, ComputesOnceAndEvictsTheLeastRecentlyUsed) {
  Cache cache(2);
  int runs = 0;
  const auto make = [&runs](int v) {
    return [&runs, v](const PrefilteredPair*) {
      ++runs;
      return Value(v);
    };
  };
  bool computed = false;
  EXPECT_EQ(cache.Get({1}, make(1), &computed)->left.at<uchar>(0, 0), 1);
  EXPECT_TRUE(computed);
  EXPECT_EQ(cache.Get({1}, make(9), &computed)->left.at<uchar>(0, 0), 1);  // Cached.
  EXPECT_FALSE(computed);
  cache.Get({2}, make(2), nullptr);
  cache.Get({1}, make(9), nullptr);  // 1 is now more recent than 2.
  cache.Get({3}, make(3), nullptr);  // Evicts 2.
  EXPECT_EQ(cache.size(), 2u);
  EXPECT_EQ(runs, 3);
  EXPECT_EQ(cache.Get({1}, make(9), nullptr)->left.at<uchar>(0, 0), 1);
  EXPECT_EQ(cache.Get({2}, make(2), &computed)->left.at<uchar>(0, 0), 2);
  EXPECT_TRUE(computed);
}

TEST(OnceCacheTest, HandsAnUnheldEvictedValueToTheNextComputationAsSpare) {
  Cache cache(1);
  cache.Get(
      {1}, [](const PrefilteredPair*) { return Value(1); }, nullptr);
  int seen = -1;  // The spare's value, read inside the computation (-1: no spare).
  const auto spy = [&seen](int v) {
    return [&seen, v](const PrefilteredPair* spare) {
      seen = spare != nullptr ? spare->left.at<uchar>(0, 0) : -1;
      return Value(v);
    };
  };
  // Inserting 2 evicts 1, which nobody holds: 2's computation gets it.
  const auto keep = cache.Get({2}, spy(2), nullptr);
  EXPECT_EQ(seen, 1);
  // Inserting 3 evicts 2, still held by `keep`: no spare.
  cache.Get({3}, spy(3), nullptr);
  EXPECT_EQ(seen, -1);
  EXPECT_EQ(keep->left.at<uchar>(0, 0), 2);
}

TEST(OnceCacheTest, AnEvictedValueWhoseMapsAreStillHeldIsNoSpare) {
  // A result may hold a view of a cached map (fast-bm's Disparity::value is stage 2's buffer):
  // reusing that buffer would overwrite a result someone still reads.
  Cache cache(1);
  const cv::Mat held = cache
                           .Get(
                               {1}, [](const PrefilteredPair*) { return Value(1); }, nullptr)
                           ->left;
  bool spare_given = false;
  cache.Get(
      {2},
      [&spare_given](const PrefilteredPair* spare) {
        spare_given = spare != nullptr;
        return Value(2);
      },
      nullptr);
  EXPECT_FALSE(spare_given);
  EXPECT_EQ(held.at<uchar>(0, 0), 1);
}

TEST(OnceCacheTest, AFailedComputationLeavesNoEntryAndRethrows) {
  Cache cache(2);
  EXPECT_THROW(
      cache.Get(
          {1}, [](const PrefilteredPair*) -> PrefilteredPair { throw std::runtime_error("no"); },
          nullptr),
      std::runtime_error);
  EXPECT_EQ(cache.size(), 0u);
  bool computed = false;
  EXPECT_EQ(cache
                .Get(
                    {1}, [](const PrefilteredPair*) { return Value(4); }, &computed)
                ->left.at<uchar>(0, 0),
            4);
  EXPECT_TRUE(computed);
}

TEST(OnceCacheTest, ConcurrentCallersShareOneComputation) {
  Cache cache(2);
  std::atomic<int> runs{0};
  std::atomic<int> sum{0};
  tbb::parallel_for(0, 64, [&](int) {
    const auto v = cache.Get(
        {7},
        [&runs](const PrefilteredPair*) {
          ++runs;
          // Parallel work inside the computation, which the joined callers help with.
          std::atomic<int> inner{0};
          tbb::parallel_for(0, 1000, [&inner](int) { ++inner; });
          return Value(inner.load() == 1000 ? 5 : 0);
        },
        nullptr);
    sum += v->left.at<uchar>(0, 0);
  });
  EXPECT_EQ(runs.load(), 1);
  EXPECT_EQ(sum.load(), 64 * 5);
}

}  // namespace
}  // namespace stereoloop::matchers::fast_bm
