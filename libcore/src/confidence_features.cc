#include "stereoloop/confidence_features.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/core/utility.hpp>

#include "stereoloop/error.h"
#include "stereoloop/observation.h"

namespace stereoloop {

namespace {

// Version 3 (version 2 had no median deviation and no cost curvature, and computed the windows
// with OpenCV box filters on full-size maps, with reflected image borders; version 1 also had
// valid shares and the invalid distance, which describe the map's density, not the pixel's
// match: a controller raised the predicted quality by making the map denser). Ranges in each
// feature's unit (docs/metrics.md, "Per-pixel confidence").
enum Feature {
  kLrDiff,
  kMeanDeviation5,
  kMedianDeviation3,
  kStd5,
  kStd15,
  kBorderDistance,
  kDisparityPosition,
  kTexture,
  kDistinctiveness,
  kMatchError,
  kZeroShiftGain,
  kCostMargin,  // The cost features come last: a disparity-only model is a prefix.
  kCostBest,
  kCostCurvature,
  kFeatureCount
};

constexpr FeatureDefinition kDefinitions[kFeatureCount] = {
    {"lr-diff", 0.0f, 8.0f, false},             // px; 8 = no valid match in the right view
    {"mean-deviation-5", 0.0f, 8.0f, false},    // px
    {"median-deviation-3", 0.0f, 8.0f, false},  // px
    {"std-5", 0.0f, 8.0f, false},               // px
    {"std-15", 0.0f, 16.0f, false},             // px
    {"border-distance", 0.0f, 64.0f, false},    // px
    {"disparity-position", 0.0f, 1.0f, false},  // fraction of the search range
    {"texture", 0.0f, 24.0f, false},            // grey levels / px
    {"distinctiveness", 0.0f, 24.0f, false},    // grey levels
    {"match-error", 0.0f, 32.0f, false},        // grey levels
    {"zero-shift-gain", -8.0f, 24.0f, false},   // grey levels
    {"cost-margin", 1.0f, 3.0f, true},          // ratio
    {"cost-best", 0.0f, 24.0f, true},           // SAD per block pixel [grey levels]
    {"cost-curvature", 0.0f, 32.0f, true},      // SAD per block pixel [grey levels]
};
static_assert(kFeatureCount <= kMaxConfidenceFeatures);

float ParameterOr(const Observation& observation, const char* name, float fallback) {
  const MatchSource& source = *observation.source();
  const auto it = source.parameters.find(name);
  if (it != source.parameters.end()) return static_cast<float>(it->second);
  const Parameter* p = source.matcher->Spec().Find(name);
  return p != nullptr ? static_cast<float>(p->default_value) : fallback;
}

// ---------------------------------------------------------------------------------------------
// The streaming pass. Per image row r, nine integer "row quantities" are made once; the window
// statistics are column sums over the rows of the window, slid down one row at a time (add the
// row entering, subtract the row leaving), then summed along the row. Everything is exact
// integer arithmetic, so the sliding never drifts, and every inner loop is a plain loop over x
// the compiler vectorises.

enum RowQuantity {
  kQValid,     // 1 where valid, else 0.
  // round(u d) - centre where valid, else 0, in units of 1/u px (u = 16, BM's resolution; 8
  // beyond 256 disparities), centred on the search range: |kQDisp| <= 2048, so that the sums of
  // its squares over 15 x 15 pixels are exact in 32 bits.
  kQDisp,
  kQDispSq,    // kQDisp^2.

  kQGradient,  // |Sobel x| of the left view, 3x3, borders replicated [8 grey / px].
  kQSelf2,     // |L(x) - L(min(x + s, W - 1))| for s = 2, 4, 8 [grey].
  kQSelf4,
  kQSelf8,
  kQMatch,     // |L(x) - R(x - round(d))| where valid (255 when x - d is off the image), else 0.
  kQZero,      // |L(x) - R(x)| [grey].
  kRowQuantities
};

struct Window {
  RowQuantity quantity;
  int radius;
};

enum WindowIndex { kWV5, kWV15, kWD5, kWD15, kWS5, kWS15, kWG9, kWA2, kWA4, kWA8, kWM5, kWZ5,
                   kWindows };
constexpr Window kWindowsOf[kWindows] = {
    {kQValid, 2},  {kQValid, 7},  {kQDisp, 2},  {kQDisp, 7},  {kQDispSq, 2}, {kQDispSq, 7},
    {kQGradient, 4}, {kQSelf2, 3}, {kQSelf4, 3}, {kQSelf8, 3}, {kQMatch, 2}, {kQZero, 2},
};
constexpr int kMaxRadius = 7;
constexpr int kRing = 16;  // Rows y - 8 .. y + 7 are kept: a power of two > 2 * kMaxRadius + 1.
constexpr int kPad = 16;   // Columns on each side of every row buffer (see PaddedRow).
constexpr int kSelfShifts[3] = {2, 4, 8};

// Borrowed views of what the pass reads.
struct PassInputs {
  const cv::Mat* valid;
  const cv::Mat* disparity;
  const cv::Mat* right_value;
  const cv::Mat* right_valid;
  const cv::Mat* left;
  const cv::Mat* right;
  const cv::Mat* best_cost;  // Empty without costs.
  const cv::Mat* margin;
  const cv::Mat* curvature;
  bool costs;
  float min_disparity, num_disparities, block_area;
};

constexpr int kLanes = 4;  // cv::v_int32x4 / v_float32x4: OpenCV's 128-bit universal intrinsics.

// A row buffer of `width` values with kPad elements before x = 0 and kPad after the last: the
// vector loops run in steps of kLanes up to the width rounded up, reading and writing the
// padding, and the window sums read up to kMaxRadius + 1 beyond either end.
template <class T>
class PaddedRow {
 public:
  void Reset(int width, T fill = T(0)) {
    buffer_.assign(static_cast<std::size_t>(width + 2 * kPad), fill);
  }
  T* data() { return buffer_.data() + kPad; }
  const T* data() const { return buffer_.data() + kPad; }

 private:
  std::vector<T> buffer_;
};

// out[x] = sum of in[x - kRadius .. x + kRadius] for x in [from, to), by vectors.
template <int kRadius>
void RowSum(const int* in, int from, int to, int* out) {
  for (int x = from; x < to; x += kLanes) {
    cv::v_int32x4 s = cv::v_load(in + x - kRadius);
    for (int k = -kRadius + 1; k <= kRadius; ++k) s += cv::v_load(in + x + k);
    cv::v_store(out + x, s);
  }
}

inline cv::v_int32x4 LoadBytes(const uchar* p) {
  return cv::v_reinterpret_as_s32(cv::v_load_expand_q(p));
}

class BandPass {
 public:
  BandPass(const PassInputs& in, int num_features)
      : in_(in), width_(in.valid->cols), height_(in.valid->rows), num_features_(num_features) {
    for (auto& slot : ring_) {
      for (auto& q : slot) q.Reset(width_);
    }
    for (auto& c : columns_) c.Reset(width_);
    for (auto& h : sums_) h.Reset(width_);
    wide_.Reset(width_ + 2 * 5);  // h5 over x in [-5, W + 5) for the 15-wide windows.
    never_valid_.Reset(width_);
    for (auto& f : features_) f.Reset(width_);
    for (auto& m : self_mean_) m.Reset(width_);
    for (auto& row : left_rows_) row.Reset(width_);
    ok_row_.Reset(width_);
    right_row_.Reset(width_);
    disparity_row_.Reset(width_);
    shift_ = in.num_disparities > 256.0f ? 3 : 4;
    unit_ = static_cast<float>(1 << shift_);
    const float range_centre = in.min_disparity + 0.5f * in.num_disparities;
    centre_ = static_cast<int>(std::lround(unit_ * range_centre));
    for (int r : {2, 3, 4}) {
      PaddedRow<float>& cols = columns_in_[r];
      cols.Reset(width_, 1.0f);
      for (int x = 0; x < width_; ++x) {
        cols.data()[x] = static_cast<float>(std::min(width_ - 1, x + r) - std::max(0, x - r) + 1);
      }
    }
  }

  void Run(int y0, int y1, const ConfidenceFeatures::RowSink& sink) {
    // Column sums of row y0: the rows of every window around it.
    for (int r = std::max(0, y0 - kMaxRadius); r <= std::min(height_ - 1, y0 + kMaxRadius); ++r) {
      MakeRow(r);
    }
    for (int w = 0; w < kWindows; ++w) {
      int* c = columns_[w].data();
      std::fill(c, c + width_, 0);
      const Window& win = kWindowsOf[w];
      for (int r = std::max(0, y0 - win.radius); r <= std::min(height_ - 1, y0 + win.radius); ++r) {
        const int* q = Row(r, win.quantity);
        for (int x = 0; x < width_; ++x) c[x] += q[x];
      }
    }
    FeatureRow row;
    row.width = width_;
    for (int j = 0; j < num_features_; ++j) {
      row.values[static_cast<std::size_t>(j)] = features_[j].data();
    }
    for (int y = y0; y < y1; ++y) {
      if (y > y0) SlideTo(y);
      Features(y);
      row.y = y;
      row.valid = in_.valid->ptr<uchar>(y);
      sink(row);
    }
  }

 private:
  int* Row(int r, RowQuantity q) { return ring_[r & (kRing - 1)][q].data(); }

  // Row r of the left view into left_rows_[slot], replicated kPad columns beyond either end.
  void CopyLeft(int r, int slot) {
    const uchar* src = in_.left->ptr<uchar>(std::clamp(r, 0, height_ - 1));
    uchar* dst = left_rows_[slot].data();
    std::copy(src, src + width_, dst);
    std::fill(dst - kPad, dst, src[0]);
    std::fill(dst + width_, dst + width_ + kPad, src[width_ - 1]);
  }

  // The row quantities of image row r into its ring slot.
  void MakeRow(int r) {
    const int w = width_;
    CopyLeft(r - 1, 0);
    CopyLeft(r, 1);
    CopyLeft(r + 1, 2);
    {
      const uchar* ok = in_.valid->ptr<uchar>(r);
      std::copy(ok, ok + w, ok_row_.data());
      const uchar* rt = in_.right->ptr<uchar>(r);
      std::copy(rt, rt + w, right_row_.data());
      const float* d = in_.disparity->ptr<float>(r);
      std::copy(d, d + w, disparity_row_.data());
    }
    const uchar* ok = ok_row_.data();
    const uchar* lu = left_rows_[0].data();
    const uchar* l = left_rows_[1].data();
    const uchar* ld = left_rows_[2].data();
    const uchar* rt = right_row_.data();
    const float* d = disparity_row_.data();
    int* qv = Row(r, kQValid);
    int* qd = Row(r, kQDisp);
    int* qs = Row(r, kQDispSq);
    int* qg = Row(r, kQGradient);
    int* qm = Row(r, kQMatch);
    int* qz = Row(r, kQZero);
    const cv::v_int32x4 zero = cv::v_setzero_s32(), one = cv::v_setall_s32(1),
                        centre = cv::v_setall_s32(centre_), bound = cv::v_setall_s32(2048),
                        neg_bound = cv::v_setall_s32(-2048);
    const cv::v_float32x4 unit = cv::v_setall_f32(unit_);
    for (int x = 0; x < w; x += kLanes) {
      const cv::v_int32x4 valid = LoadBytes(ok + x) != zero;  // All ones where valid.
      const cv::v_int32x4 q = cv::v_min(
          bound, cv::v_max(neg_bound, cv::v_round(cv::v_load(d + x) * unit) - centre));
      cv::v_store(qv + x, one & valid);
      cv::v_store(qd + x, q & valid);
      cv::v_store(qs + x, (q * q) & valid);
      const cv::v_int32x4 left = LoadBytes(l + x);
      cv::v_store(qz + x, cv::v_reinterpret_as_s32(cv::v_absdiff(left, LoadBytes(rt + x))));
      const cv::v_int32x4 g = (LoadBytes(lu + x + 1) - LoadBytes(lu + x - 1)) +
                              ((LoadBytes(l + x + 1) - LoadBytes(l + x - 1)) << 1) +
                              (LoadBytes(ld + x + 1) - LoadBytes(ld + x - 1));
      cv::v_store(qg + x, cv::v_reinterpret_as_s32(cv::v_abs(g)));
      for (int s = 0; s < 3; ++s) {
        cv::v_store(Row(r, static_cast<RowQuantity>(kQSelf2 + s)) + x,
                    cv::v_reinterpret_as_s32(
                        cv::v_absdiff(left, LoadBytes(l + x + kSelfShifts[s]))));
      }
    }
    // The vector loop wrote up to kLanes - 1 columns beyond the width; the window sums read the
    // columns beyond the image as zeros.
    for (int q = 0; q < kRowQuantities; ++q) {
      int* row = Row(r, static_cast<RowQuantity>(q));
      std::fill(row + w, row + w + kLanes, 0);
    }
    for (int x = 0; x < w; ++x) {  // A gather: scalar.
      if (!ok[x]) {
        qm[x] = 0;
        continue;
      }
      const int xr = x - RoundedDisparity(qd[x]);
      qm[x] = (xr >= 0 && xr < w) ? std::abs(l[x] - rt[xr]) : 255;
    }
  }

  // Moves every column sum from row y - 1 to row y.
  void SlideTo(int y) {
    if (y + kMaxRadius < height_) MakeRow(y + kMaxRadius);
    for (int w = 0; w < kWindows; ++w) {
      const Window& win = kWindowsOf[w];
      int* c = columns_[w].data();
      const int enter = y + win.radius, leave = y - win.radius - 1;
      if (enter < height_ && leave >= 0) {
        const int* qa = Row(enter, win.quantity);
        const int* qs = Row(leave, win.quantity);
        for (int x = 0; x < width_; x += kLanes) {
          cv::v_store(c + x, cv::v_load(c + x) + cv::v_load(qa + x) - cv::v_load(qs + x));
        }
      } else if (enter < height_) {
        const int* qa = Row(enter, win.quantity);
        for (int x = 0; x < width_; x += kLanes) {
          cv::v_store(c + x, cv::v_load(c + x) + cv::v_load(qa + x));
        }
      } else if (leave >= 0) {
        const int* qs = Row(leave, win.quantity);
        for (int x = 0; x < width_; x += kLanes) {
          cv::v_store(c + x, cv::v_load(c + x) - cv::v_load(qs + x));
        }
      }
    }
  }

  // (sum q^2 - (sum q)^2 / n) / n over a window, in double: both sums are exact integers, and
  // in float their difference would lose the variance of a flat window at large disparities.
  static cv::v_float32x4 Variance(const int* square_sum, const int* sum, const int* count) {
    const cv::v_int32x4 q = cv::v_load(square_sum), s = cv::v_load(sum),
                        n = cv::v_max(cv::v_load(count), cv::v_setall_s32(1));
    const auto half = [](cv::v_float64x2 q2, cv::v_float64x2 s2, cv::v_float64x2 n2) {
      return (q2 - s2 * s2 / n2) / n2;
    };
    return cv::v_cvt_f32(half(cv::v_cvt_f64(q), cv::v_cvt_f64(s), cv::v_cvt_f64(n)),
                         half(cv::v_cvt_f64_high(q), cv::v_cvt_f64_high(s),
                              cv::v_cvt_f64_high(n)));
  }

  // round(d) [px], halves up, from a kQDisp value.
  int RoundedDisparity(int q) const { return (q + centre_ + (1 << (shift_ - 1))) >> shift_; }

  int RowsIn(int y, int radius) const {
    return std::min(height_ - 1, y + radius) - std::max(0, y - radius) + 1;
  }

  // The features of row y from the column sums and the ring.
  void Features(int y) {
    const int w = width_;
    // Window sums along the row (the columns beyond the image are zeros).
    for (int k : {kWV5, kWD5, kWS5, kWM5, kWZ5}) RowSum<2>(columns_[k].data(), 0, w, sums_[k].data());
    RowSum<4>(columns_[kWG9].data(), 0, w, sums_[kWG9].data());
    for (int k : {kWA2, kWA4, kWA8}) RowSum<3>(columns_[k].data(), 0, w, sums_[k].data());
    for (int k : {kWV15, kWD15, kWS15}) {  // 15 = three abutting 5-wide sums.
      int* h5 = wide_.data() + 5;
      RowSum<2>(columns_[k].data(), -5, w + 5, h5);
      int* out = sums_[k].data();
      for (int x = 0; x < w; x += kLanes) {
        cv::v_store(out + x, cv::v_load(h5 + x - 5) + cv::v_load(h5 + x) + cv::v_load(h5 + x + 5));
      }
    }

    const int* n5 = sums_[kWV5].data();
    const int* n15 = sums_[kWV15].data();
    const int* s5 = sums_[kWD5].data();
    const int* s15 = sums_[kWD15].data();
    const int* q5 = sums_[kWS5].data();
    const int* q15 = sums_[kWS15].data();
    const int* g9 = sums_[kWG9].data();
    const int* m5 = sums_[kWM5].data();
    const int* z5 = sums_[kWZ5].data();
    const int* dq = Row(y, kQDisp);
    float* f_mean = features_[kMeanDeviation5].data();
    float* f_std5 = features_[kStd5].data();
    float* f_std15 = features_[kStd15].data();
    float* f_border = features_[kBorderDistance].data();
    float* f_position = features_[kDisparityPosition].data();
    float* f_texture = features_[kTexture].data();
    float* f_match = features_[kMatchError].data();
    float* f_zero = features_[kZeroShiftGain].data();
    const float* cols5 = columns_in_[2].data();
    const float* cols9 = columns_in_[4].data();
    using cv::v_float32x4;
    using cv::v_int32x4;
    const v_int32x4 one = cv::v_setall_s32(1);
    const v_float32x4 zero = cv::v_setzero_f32(), unit = cv::v_setall_f32(1.0f),
                      inv_unit = cv::v_setall_f32(1.0f / unit_),
                      inv_unit2 = cv::v_setall_f32(1.0f / (unit_ * unit_)),
                      centre = cv::v_setall_f32(static_cast<float>(centre_)),
                      rows5 = cv::v_setall_f32(static_cast<float>(RowsIn(y, 2))),
                      texture_scale = cv::v_setall_f32(8.0f * static_cast<float>(RowsIn(y, 4))),
                      edge_y = cv::v_setall_f32(static_cast<float>(std::min(y, height_ - 1 - y))),
                      last_x = cv::v_setall_f32(static_cast<float>(w - 1)),
                      min_d = cv::v_setall_f32(in_.min_disparity),
                      inv_range = cv::v_setall_f32(1.0f / in_.num_disparities),
                      lane = v_float32x4(0.0f, 1.0f, 2.0f, 3.0f);
    for (int x = 0; x < w; x += kLanes) {
      const v_float32x4 inv5 = unit / cv::v_cvt_f32(cv::v_max(cv::v_load(n5 + x), one));
      const v_float32x4 inv15 = unit / cv::v_cvt_f32(cv::v_max(cv::v_load(n15 + x), one));
      const v_float32x4 q = cv::v_cvt_f32(cv::v_load(dq + x));  // [1/u px], centred
      const v_float32x4 mean5 = cv::v_cvt_f32(cv::v_load(s5 + x)) * inv5;
      const v_float32x4 mean15 = cv::v_cvt_f32(cv::v_load(s15 + x)) * inv15;
      cv::v_store(f_mean + x, cv::v_abs(q - mean5) * inv_unit);
      const v_float32x4 var5 = Variance(q5 + x, s5 + x, n5 + x) * inv_unit2;  // [px^2]
      const v_float32x4 var15 = Variance(q15 + x, s15 + x, n15 + x) * inv_unit2;
      cv::v_store(f_std5 + x, cv::v_sqrt(cv::v_max(var5, zero)));
      cv::v_store(f_std15 + x, cv::v_sqrt(cv::v_max(var15, zero)));
      const v_float32x4 d = (q + centre) * inv_unit;  // [px], to 1/u px
      const v_float32x4 fx = cv::v_setall_f32(static_cast<float>(x)) + lane;
      cv::v_store(f_border + x, cv::v_min(cv::v_min(fx - d, last_x - fx), edge_y));
      cv::v_store(f_position + x, (d - min_d) * inv_range);
      cv::v_store(f_texture + x,
                  cv::v_cvt_f32(cv::v_load(g9 + x)) / (texture_scale * cv::v_load(cols9 + x)));
      const v_float32x4 match = cv::v_cvt_f32(cv::v_load(m5 + x)) * inv5;
      cv::v_store(f_match + x, match);
      cv::v_store(f_zero + x,
                  cv::v_cvt_f32(cv::v_load(z5 + x)) / (rows5 * cv::v_load(cols5 + x)) - match);
    }
    Distinctiveness(y);
    MedianDeviation(y);
    LeftRight(y);
    if (in_.costs) Costs(y);
  }

  // The least mean |L(x') - L(x' + s)| over the 7x7 window and s = +-2, +-4, +-8. The window of
  // the shift -s centred on x is the window of +s centred on x - s, so three sums give all six
  // (at x < s, the window at column 0 stands in).
  void Distinctiveness(int y) {
    const int w = width_;
    const cv::v_float32x4 rows7 = cv::v_setall_f32(static_cast<float>(RowsIn(y, 3)));
    const float* cols7 = columns_in_[3].data();
    float* out = features_[kDistinctiveness].data();
    for (int s = 0; s < 3; ++s) {
      const int* h = sums_[kWA2 + s].data();
      float* mean = self_mean_[s].data();
      for (int x = 0; x < w; x += kLanes) {
        cv::v_store(mean + x, cv::v_cvt_f32(cv::v_load(h + x)) / (rows7 * cv::v_load(cols7 + x)));
      }
    }
    const float* m2 = self_mean_[0].data();
    const float* m4 = self_mean_[1].data();
    const float* m8 = self_mean_[2].data();
    const int head = std::min(w, 8);
    for (int x = 0; x < head; ++x) {
      out[x] = std::min({m2[x], m4[x], m8[x], m2[std::max(0, x - 2)], m4[std::max(0, x - 4)],
                         m8[std::max(0, x - 8)]});
    }
    for (int x = head; x < w; x += kLanes) {
      const cv::v_float32x4 a = cv::v_min(cv::v_min(cv::v_load(m2 + x), cv::v_load(m4 + x)),
                                          cv::v_load(m8 + x));
      const cv::v_float32x4 b = cv::v_min(cv::v_min(cv::v_load(m2 + x - 2),
                                                    cv::v_load(m4 + x - 4)),
                                          cv::v_load(m8 + x - 8));
      cv::v_store(out + x, cv::v_min(a, b));
    }
  }

  // |d - median of the 3x3 neighbourhood|, an invalid or off-image neighbour counting as d (it
  // neither supports nor contradicts the pixel). The 19-exchange median network of 9 values.
  void MedianDeviation(int y) {
    const int w = width_;
    const int* vc = Row(y, kQValid);
    const int* dc = Row(y, kQDisp);
    const int* vu = y > 0 ? Row(y - 1, kQValid) : never_valid_.data();
    const int* du = y > 0 ? Row(y - 1, kQDisp) : never_valid_.data();
    const int* vd = y + 1 < height_ ? Row(y + 1, kQValid) : never_valid_.data();
    const int* dd = y + 1 < height_ ? Row(y + 1, kQDisp) : never_valid_.data();
    float* out = features_[kMedianDeviation3].data();
    using cv::v_int32x4;
    const v_int32x4 zero = cv::v_setzero_s32();
    const cv::v_float32x4 inv_unit = cv::v_setall_f32(1.0f / unit_);
    for (int x = 0; x < w; x += kLanes) {
      const v_int32x4 c = cv::v_load(dc + x);
      const auto pick = [&](const int* v, const int* d, int dx) {
        return cv::v_select(cv::v_load(v + x + dx) != zero, cv::v_load(d + x + dx), c);
      };
      v_int32x4 p[9] = {pick(vu, du, -1), pick(vu, du, 0), pick(vu, du, 1),
                        pick(vc, dc, -1), c,               pick(vc, dc, 1),
                        pick(vd, dd, -1), pick(vd, dd, 0), pick(vd, dd, 1)};
      const auto sort = [&p](int a, int b) {
        const v_int32x4 lo = cv::v_min(p[a], p[b]);
        p[b] = cv::v_max(p[a], p[b]);
        p[a] = lo;
      };
      sort(1, 2); sort(4, 5); sort(7, 8);
      sort(0, 1); sort(3, 4); sort(6, 7);
      sort(1, 2); sort(4, 5); sort(7, 8);
      sort(0, 3); sort(5, 8); sort(4, 7);
      sort(3, 6); sort(1, 4); sort(2, 5);
      sort(4, 7); sort(4, 2); sort(6, 4);
      sort(4, 2);
      cv::v_store(out + x, cv::v_cvt_f32(cv::v_reinterpret_as_s32(cv::v_abs(c - p[4]))) * inv_unit);
    }
  }

  // |d - d_R(x - d)|, 8 px when x - d is off the image or the right view has no match there.
  void LeftRight(int y) {
    const int w = width_;
    const float* d = in_.disparity->ptr<float>(y);
    const uchar* ok = in_.valid->ptr<uchar>(y);
    const int* dq = Row(y, kQDisp);
    const float* dr = in_.right_value->ptr<float>(y);
    const uchar* okr = in_.right_valid->ptr<uchar>(y);
    float* out = features_[kLrDiff].data();
    for (int x = 0; x < w; ++x) {
      float lr = 8.0f;
      if (ok[x]) {
        const int xr = x - RoundedDisparity(dq[x]);
        if (xr >= 0 && xr < w && okr[xr]) lr = std::min(8.0f, std::abs(d[x] - dr[xr]));
      }
      out[x] = lr;
    }
  }

  void Costs(int y) {
    const int w = width_;
    const float* m = in_.margin->ptr<float>(y);
    const int* best = in_.best_cost->ptr<int>(y);
    const int* curvature = in_.curvature->ptr<int>(y);
    float* f_margin = features_[kCostMargin].data();
    float* f_best = features_[kCostBest].data();
    float* f_curvature = features_[kCostCurvature].data();
    const float inv_area = 1.0f / in_.block_area;
    for (int x = 0; x < w; ++x) {
      f_margin[x] = std::isfinite(m[x]) ? m[x] : 3.0f;
      f_best[x] = static_cast<float>(best[x]) * inv_area;
      f_curvature[x] = static_cast<float>(curvature[x]) * inv_area;
    }
  }

  const PassInputs& in_;
  const int width_, height_, num_features_;
  int shift_ = 4;       // log2 of u, kQDisp's units per px.
  float unit_ = 16.0f;  // u
  int centre_ = 0;      // round(u x the middle of the search range) [1/u px]
  PaddedRow<int> ring_[kRing][kRowQuantities];
  PaddedRow<int> columns_[kWindows];
  PaddedRow<int> sums_[kWindows];
  PaddedRow<int> wide_;
  PaddedRow<int> never_valid_;
  PaddedRow<float> features_[kFeatureCount];
  PaddedRow<float> self_mean_[3];
  PaddedRow<uchar> left_rows_[3];  // Rows r - 1, r, r + 1 of the left view (edges replicated).
  PaddedRow<uchar> ok_row_, right_row_;
  PaddedRow<float> disparity_row_;
  PaddedRow<float> columns_in_[5];  // [radius]: columns of a (2 radius + 1)-wide window inside.
};

}  // namespace

std::vector<FeatureDefinition> ConfidenceFeatureDefinitions(FeatureInputs inputs) {
  std::vector<FeatureDefinition> out;
  for (const auto& d : kDefinitions) {
    if (!d.needs_costs || inputs == FeatureInputs::kDisparityAndCosts) out.push_back(d);
  }
  return out;
}

std::vector<std::string> ConfidenceFeatureNames(FeatureInputs inputs) {
  std::vector<std::string> names;
  for (const auto& d : ConfidenceFeatureDefinitions(inputs)) names.emplace_back(d.name);
  return names;
}

int FeatureBin(const FeatureDefinition& f, float value) {
  // ConfidenceModel::Predict does the same arithmetic on whole rows. Clamping before the cast
  // keeps +-inf in the end bins.
  const float t = (value - f.lo) * (kFeatureBins / (f.hi - f.lo));
  return std::isnan(t) ? 0
                       : static_cast<int>(std::clamp(std::floor(t), 0.0f, kFeatureBins - 1.0f));
}

ConfidenceFeatures::ConfidenceFeatures(const Observation& observation, FeatureInputs inputs)
    : inputs_(inputs), definitions_(ConfidenceFeatureDefinitions(inputs)) {
  if (!observation.has_source()) {
    throw InvalidArgument(
        "confidence features need the matcher that produced the disparity (for the right "
        "view's match); build the Observation with a MatchSource");
  }
  const Disparity& disparity = observation.disparity();
  if (inputs == FeatureInputs::kDisparityAndCosts &&
      (disparity.best_cost.empty() || disparity.uniqueness_margin.empty() ||
       disparity.cost_curvature.empty())) {
    throw InvalidArgument(
        "the cost features need a matcher that exposes its matching costs (fast-bm); this "
        "disparity has no best_cost / uniqueness_margin / cost_curvature: use the "
        "disparity-only features");
  }
  valid_ = observation.ValidMask();
  disparity_ = disparity.value;
  min_disparity_ = ParameterOr(observation, "minDisparity", 0.0f);
  num_disparities_ = std::max(1.0f, ParameterOr(observation, "numDisparities", 64.0f));
  const float block = ParameterOr(observation, "blockSize", 1.0f);
  block_area_ = std::max(1.0f, block * block);
  const Disparity& right = observation.RightDisparity();
  right_value_ = right.value;
  right_valid_ = right.valid;
  left_ = observation.pair().left;
  right_ = observation.pair().right;
  CV_Assert(left_.type() == CV_8UC1 && right_.type() == CV_8UC1 &&
            disparity_.type() == CV_32FC1 && right_value_.type() == CV_32FC1 &&
            left_.size() == disparity_.size() && right_value_.size() == disparity_.size());
  if (inputs == FeatureInputs::kDisparityAndCosts) {
    best_cost_ = disparity.best_cost;
    margin_ = disparity.uniqueness_margin;
    curvature_ = disparity.cost_curvature;
  }
}

void ConfidenceFeatures::ComputeRows(int y0, int y1, const RowSink& sink) const {
  y0 = std::max(0, y0);
  y1 = std::min(valid_.rows, y1);
  if (y0 >= y1) return;
  const PassInputs in{&valid_, &disparity_, &right_value_, &right_valid_, &left_, &right_,
                      &best_cost_, &margin_, &curvature_,
                      inputs_ == FeatureInputs::kDisparityAndCosts, min_disparity_,
                      num_disparities_, block_area_};
  BandPass pass(in, count());
  pass.Run(y0, y1, sink);
}

void ConfidenceFeatures::ForEachRow(const RowSink& sink) const {
  const int rows = valid_.rows;
  // One band per thread, none under 32 rows: a band's start-up (its first 15 rows' quantities)
  // is a small share of its work.
  const int bands = std::clamp(std::min(rows / 32, cv::getNumThreads()), 1, std::max(1, rows));
  if (bands == 1) {
    ComputeRows(0, rows, sink);
    return;
  }
  cv::parallel_for_(
      cv::Range(0, bands),
      [&](const cv::Range& r) {
        for (int b = r.start; b < r.end; ++b) {
          ComputeRows(rows * b / bands, rows * (b + 1) / bands, sink);
        }
      },
      bands);
}

void ConfidenceFeatures::Values(int x, int y, float* out) const {
  ComputeRows(y, y + 1, [&](const FeatureRow& row) {
    for (int j = 0; j < count(); ++j) out[j] = row.values[static_cast<std::size_t>(j)][x];
  });
}

}  // namespace stereoloop
