// fast-bm's per-row finish of the SAD search, after the scan of a row has found each pixel's
// best SAD, its first index, the runner-up outside index+-1 and the two neighbours of the best:
// BM's sub-pixel disparity, its value in px, the curvature, the smallest rejecting
// uniquenessRatio and the margin. Written as one loop over the row without branches between
// pixels, so that it vectorises (the divisions included), where the scan itself is sequential.
//
// The two integer divisions are made in double precision and rounded, which is exact: with
// |numerator| and denominator below 2^31, a quotient that is not an integer lies at least
// 1/denominator from one, far beyond the 2^-53 relative rounding of a double division.
//
// Included inside a namespace by each of fast-bm's kernel files (fast_bm_search.cc and
// fast_bm_search_avx2.cc), so that each compiles it for its own instruction set; hence no
// include guard and no includes of its own (it needs <algorithm>, <cmath>, <cstdint>, <limits>).

// For x in [0, count): best[x], second[x] (the smallest SAD outside index+-1), prev[x] and
// next[x] (the SADs at the best index -1 and +1, mirrored at the ends of the range), index[x]
// (the first index of the best SAD); writes the pixel's outputs at the same x.
inline void FinishRow(const int* best, const int* second, const int* prev, const int* next,
                      const int* index, int count, int num_disparities, int min_disparity,
                      short* disparity16, float* value, int* curvature, unsigned char* ratio,
                      float* margin) {
  for (int x = 0; x < count; ++x) {
    const int b = best[x], s = second[x], nn = prev[x], pn = next[x];
    // Sub-pixel parabola (BM): d16 = (whole * 256 + step + 15) >> 4, step = (pn - nn) * 256 / k
    // truncated toward zero, k = pn + nn - 2 b + |pn - nn| >= 0 (0: no step).
    const int k = pn + nn - 2 * b + std::abs(pn - nn);
    const double q = static_cast<double>((pn - nn) * 256) / static_cast<double>(k > 0 ? k : 1);
    const int step = k > 0 ? static_cast<int>(std::trunc(q)) : 0;
    const int whole = num_disparities - index[x] - 1 + min_disparity;
    const short d16 = static_cast<short>((whole * 256 + step + 15) >> 4);
    disparity16[x] = d16;
    value[x] = static_cast<float>(d16) * 0.0625f;  // Exact: d16 / 16 in float.
    curvature[x] = pn + nn - 2 * b;
    // The smallest u >= 1 with s <= b + floor(b u / 100): ceil(100 (s - b) / b), 1 when s <= b,
    // 255 (never rejected by the spec's u <= 100) when b = 0 < s.
    const int excess = s - b;
    const double u = std::ceil(100.0 * static_cast<double>(excess) /
                               static_cast<double>(b > 0 ? b : 1));
    const double r = excess <= 0 ? 1.0 : b > 0 ? std::min(std::max(u, 1.0), 255.0) : 255.0;
    ratio[x] = static_cast<unsigned char>(r);
    margin[x] = b > 0 ? static_cast<float>(s) / static_cast<float>(b > 0 ? b : 1)
                      : (s > 0 ? std::numeric_limits<float>::infinity() : 1.0f);
  }
}
