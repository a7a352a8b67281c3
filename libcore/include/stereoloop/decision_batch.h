// Batch decisions: parameter sets that differ only in a matcher's decision parameters (those of
// its last, per-pixel stage), decided on one pair together, with one look-up of the matcher's
// stored search for all of them (Matcher::DecideBatch). A sweep over uniquenessRatio x
// textureThreshold, or an online loop that re-optimises those every frame, evaluates hundreds of
// such points for about the price of one search.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "stereoloop/disparity.h"

namespace stereoloop {

// Per point of a batch, over one region: how many of its pixels are valid, and the sums of some
// per-pixel terms over them (DecisionBatch::SumValid).
struct ValidSums {
  std::vector<double> count;              // [point]: valid pixels in the region.
  std::vector<std::vector<double>> sums;  // [point][term]: the term summed over those pixels.
};

class DecisionBatch {
 public:
  virtual ~DecisionBatch() = default;

  // Points in the batch, in the order DecideBatch was given them.
  virtual int size() const = 0;

  // Point k's map, made when asked: exactly what Matcher::Compute returns for that point (its
  // maps read-only and possibly shared with the matcher's caches, as Compute's). 0 <= k < size().
  virtual Disparity Map(int k) const = 0;

  // True when every point's map has the same values (and cost maps) and the points differ only
  // in their valid masks, and every value that any point may flag valid is finite: then Map(k)
  // for any k describes all of them but the mask.
  virtual bool MasksOnly() const = 0;

  // True when every point's map has the same value wherever it is valid (the decisions only
  // reject pixels; the left-right check and the speckle filter included): then a point's metrics
  // that are sums over its valid pixels of fixed per-pixel terms (Metric::Decompose) come from
  // Values() and the point's mask (SumValid).
  virtual bool SharesValues() const = 0;
  // Only when SharesValues(): a map holding every point's values at every pixel any point may
  // flag valid (its own mask is the widest one, every such pixel), for Decompose.
  virtual Disparity Values() const = 0;

  // Only when SharesValues(): for every point, its valid pixels inside `region` (clipped to the
  // image) and the sums of each of `terms` over those pixels. A term is a map of the image's
  // size, CV_64FC1 (values) or CV_8UC1 (an indicator: a non-zero pixel counts 1, so a mask needs
  // no conversion). This default makes each point's map and sums over its mask (in parallel over
  // the points); a matcher that can tell every point's mask from stored per-pixel numbers
  // overrides it with passes over the pixels for all the points together (fast-bm: one pass
  // when the points differ only in thresholds, MasksOnly(); one per textureThreshold with the
  // speckle filter). Exact for integer terms; others may be summed in another order than a loop
  // over one map would (equal to rounding), but the same whatever the number of threads. Throws
  // InvalidArgument when !SharesValues() or a term has another type or size.
  virtual ValidSums SumValid(const cv::Rect& region, const std::vector<cv::Mat>& terms) const;

 protected:
  // The default SumValid's checks, for overrides: throws InvalidArgument when a term is not
  // CV_64FC1 or CV_8UC1 of `size`.
  static void CheckTerms(cv::Size size, const std::vector<cv::Mat>& terms);
};

}  // namespace stereoloop
