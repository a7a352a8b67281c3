// fast-bm stage 1: BM's pre-filters, value for value as OpenCV 4.6's StereoBM computes them.
#pragma once

#include <opencv2/core.hpp>

namespace stereoloop::matchers::fast_bm {

// Horizontal Sobel (PREFILTER_XSOBEL), clipped: out = clamp(sobel_x, -cap, cap) + cap, CV_8UC1.
// As OpenCV: rows reflect at the top and bottom (reflect-101), the first and last columns are
// `cap`, and with an odd height the last row is `cap` too (OpenCV filters rows in pairs).
// `cap` is preFilterCap, 1..63.
void PrefilterXSobel(const cv::Mat& src, int cap, cv::Mat* dst);

// Normalised response (PREFILTER_NORMALIZED_RESPONSE): the pixel's 5-point Laplacian-weighted
// value minus the local mean over a `size` x `size` window (edges replicated), in OpenCV's fixed
// point, then clipped as above. `size` is preFilterSize, odd 5..255, at most the image height.
void PrefilterNormalized(const cv::Mat& src, int size, int cap, cv::Mat* dst);

}  // namespace stereoloop::matchers::fast_bm
