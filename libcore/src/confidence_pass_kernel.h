// The streaming feature pass, written once against a SIMD type `Simd` (simd_128.h, simd_avx2.h)
// and included by one translation unit per instruction set, inside a namespace of its own so
// that the instantiations never meet (no header guard on purpose).
//
// Per image row r, nine integer "row quantities" are made once; the window statistics are
// column sums over the rows of the window, slid down one row at a time (add the row entering,
// subtract the row leaving), then summed along the row. Everything is exact integer arithmetic,
// so the sliding never drifts, and every inner loop is a loop of Simd::kLanes-wide vectors.
//
// Expects before inclusion: <algorithm>, <cmath>, <cstring>, "confidence_pass.h", and a type
// `Simd` in the enclosing namespace.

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
// Elements on each side of every row buffer: the vector loops run up to the width rounded up to
// a whole vector, and the window sums read up to kMaxRadius + 1 (the 15-wide ones 7 + 5)
// beyond either end.
constexpr int kPad = 32;
constexpr int kSelfShifts[3] = {2, 4, 8};
constexpr int kFloatRows = kFeatureCount + 3 + 1 + 3;  // features, self means, disparity, columns
constexpr int kIntRows = kRing * kRowQuantities + 2 * kWindows + 2;  // ring, columns, sums, wide, zero
constexpr int kByteRows = 5;                            // three left rows, valid, right

inline int RowStride(int width) { return (width + 2 * kPad + 15) / 16 * 16; }

inline std::size_t Scratch(int width) {
  const std::size_t n = static_cast<std::size_t>(RowStride(width + 10));
  return n * (sizeof(float) * kFloatRows + sizeof(int) * kIntRows + kByteRows) + 64;
}

template <class T>
const T* RowOf(const Plane<T>& p, int y) {
  return reinterpret_cast<const T*>(p.data + static_cast<std::size_t>(y) * p.step);
}

// out[x] = sum of in[x - kRadius .. x + kRadius] for x in [from, to), by vectors.
template <int kRadius>
void RowSum(const int* in, int from, int to, int* out) {
  using I = typename Simd::I;
  for (int x = from; x < to; x += Simd::kLanes) {
    I s = Simd::LoadI(in + x - kRadius);
    for (int k = -kRadius + 1; k <= kRadius; ++k) s = s + Simd::LoadI(in + x + k);
    Simd::Store(out + x, s);
  }
}

class BandPass {
  using I = typename Simd::I;
  using F = typename Simd::F;

 public:
  BandPass(const Inputs& in, void* scratch) : in_(in), width_(in.width), height_(in.height) {
    // Carve the scratch into padded rows; every row starts zeroed.
    const std::size_t stride = static_cast<std::size_t>(RowStride(width_ + 10));
    unsigned char* p = static_cast<unsigned char*>(scratch);
    p += (64 - reinterpret_cast<std::uintptr_t>(p) % 64) % 64;
    std::memset(p, 0, Scratch(width_) - 64);
    const auto take_float = [&]() {
      float* row = reinterpret_cast<float*>(p) + kPad;
      p += stride * sizeof(float);
      return row;
    };
    const auto take_int = [&]() {
      int* row = reinterpret_cast<int*>(p) + kPad;
      p += stride * sizeof(int);
      return row;
    };
    for (auto& f : features_) f = take_float();
    for (auto& m : self_mean_) m = take_float();
    disparity_row_ = take_float();
    for (auto& c : columns_in_) c = take_float();
    for (auto& slot : ring_) {
      for (auto& q : slot) q = take_int();
    }
    for (auto& c : columns_) c = take_int();
    for (auto& s : sums_) s = take_int();
    wide_ = take_int();
    never_valid_ = take_int();
    for (auto& row : left_rows_) {
      row = p + kPad;
      p += stride;
    }
    ok_row_ = p + kPad;
    p += stride;
    right_row_ = p + kPad;

    shift_ = in.num_disparities > 256.0f ? 3 : 4;
    unit_ = static_cast<float>(1 << shift_);
    const float range_centre = in.min_disparity + 0.5f * in.num_disparities;
    centre_ = static_cast<int>(std::lround(unit_ * range_centre));
    for (int k = 0; k < 3; ++k) {  // Radii 2, 3, 4: columns of the window inside the image.
      const int r = k + 2;
      float* cols = columns_in_[k];
      for (int x = -kPad; x < width_ + kPad; ++x) {
        cols[x] = x >= 0 && x < width_
                      ? static_cast<float>(std::min(width_ - 1, x + r) - std::max(0, x - r) + 1)
                      : 1.0f;
      }
    }
  }

  void Run(int y0, int y1, const RowSink& sink) {
    // Column sums of row y0: the rows of every window around it.
    for (int r = std::max(0, y0 - kMaxRadius); r <= std::min(height_ - 1, y0 + kMaxRadius); ++r) MakeRow(r);
    for (int w = 0; w < kWindows; ++w) {
      int* c = columns_[w];
      const Window& win = kWindowsOf[w];
      for (int r = std::max(0, y0 - win.radius); r <= std::min(height_ - 1, y0 + win.radius); ++r) {
        const int* q = Row(r, win.quantity);
        for (int x = 0; x < width_; ++x) c[x] += q[x];
      }
    }
    const float* values[kFeatureCount];
    for (int j = 0; j < kFeatureCount; ++j) values[j] = features_[j];
    for (int y = y0; y < y1; ++y) {
      if (y > y0) SlideTo(y);
      Features(y);
      sink(y, values);
    }
  }

 private:
  int* Row(int r, RowQuantity q) { return ring_[r & (kRing - 1)][q]; }

  // Row r of the left view into left_rows_[slot], replicated kPad columns beyond either end.
  void CopyLeft(int r, int slot) {
    const std::uint8_t* src = RowOf(in_.left, r < 0 ? 0 : (r >= height_ ? height_ - 1 : r));
    unsigned char* dst = left_rows_[slot];
    std::memcpy(dst, src, static_cast<std::size_t>(width_));
    std::memset(dst - kPad, src[0], kPad);
    std::memset(dst + width_, src[width_ - 1], kPad);
  }

  // The row quantities of image row r into its ring slot.
  void MakeRow(int r) {
    const int w = width_;
    CopyLeft(r - 1, 0);
    CopyLeft(r, 1);
    CopyLeft(r + 1, 2);
    std::memcpy(ok_row_, RowOf(in_.valid, r), static_cast<std::size_t>(w));
    std::memcpy(right_row_, RowOf(in_.right, r), static_cast<std::size_t>(w));
    std::memcpy(disparity_row_, RowOf(in_.disparity, r), sizeof(float) * static_cast<std::size_t>(w));
    const unsigned char* ok = ok_row_;
    const unsigned char* lu = left_rows_[0];
    const unsigned char* l = left_rows_[1];
    const unsigned char* ld = left_rows_[2];
    const unsigned char* rt = right_row_;
    const float* d = disparity_row_;
    int* qv = Row(r, kQValid);
    int* qd = Row(r, kQDisp);
    int* qs = Row(r, kQDispSq);
    int* qg = Row(r, kQGradient);
    int* qm = Row(r, kQMatch);
    int* qz = Row(r, kQZero);
    int* qa[3] = {Row(r, kQSelf2), Row(r, kQSelf4), Row(r, kQSelf8)};
    const I one = Simd::SetI(1), centre = Simd::SetI(centre_), bound = Simd::SetI(2048),
            neg_bound = Simd::SetI(-2048);
    const F unit = Simd::SetF(unit_);
    for (int x = 0; x < w; x += Simd::kLanes) {
      const I valid = Simd::NonZero(Simd::LoadBytes(ok + x));  // All ones where valid.
      const I q = Simd::Min(bound, Simd::Max(neg_bound, Simd::Round(Simd::LoadF(d + x) * unit) - centre));
      Simd::Store(qv + x, one & valid);
      Simd::Store(qd + x, q & valid);
      Simd::Store(qs + x, (q * q) & valid);
      const I left = Simd::LoadBytes(l + x);
      Simd::Store(qz + x, Simd::AbsDiff(left, Simd::LoadBytes(rt + x)));
      const I g = (Simd::LoadBytes(lu + x + 1) - Simd::LoadBytes(lu + x - 1)) +
                  Simd::ShiftLeft1(Simd::LoadBytes(l + x + 1) - Simd::LoadBytes(l + x - 1)) +
                  (Simd::LoadBytes(ld + x + 1) - Simd::LoadBytes(ld + x - 1));
      Simd::Store(qg + x, Simd::Abs(g));
      for (int s = 0; s < 3; ++s) {
        // The replicated padding stands for L(W - 1) beyond the edge, as the definition says.
        Simd::Store(qa[s] + x, Simd::AbsDiff(left, Simd::LoadBytes(l + x + kSelfShifts[s])));
      }
    }
    // The vector loop wrote up to a vector's width beyond the row; the window sums read the
    // columns beyond the image as zeros.
    for (int q = 0; q < kRowQuantities; ++q) {
      int* row = Row(r, static_cast<RowQuantity>(q));
      for (int x = w; x < w + Simd::kLanes; ++x) row[x] = 0;
    }
    for (int x = 0; x < w; ++x) {  // A gather: scalar.
      if (!ok[x]) {
        qm[x] = 0;
        continue;
      }
      const int xr = x - RoundedDisparity(qd[x]);
      const int e = static_cast<int>(l[x]) - static_cast<int>(rt[xr < 0 ? 0 : (xr >= w ? w - 1 : xr)]);
      qm[x] = (xr >= 0 && xr < w) ? (e < 0 ? -e : e) : 255;
    }
  }

  // Moves every column sum from row y - 1 to row y.
  void SlideTo(int y) {
    if (y + kMaxRadius < height_) MakeRow(y + kMaxRadius);
    for (int w = 0; w < kWindows; ++w) {
      const Window& win = kWindowsOf[w];
      int* c = columns_[w];
      const int enter = y + win.radius, leave = y - win.radius - 1;
      if (enter < height_ && leave >= 0) {
        const int* qa = Row(enter, win.quantity);
        const int* qs = Row(leave, win.quantity);
        for (int x = 0; x < width_; x += Simd::kLanes) {
          Simd::Store(c + x, Simd::LoadI(c + x) + Simd::LoadI(qa + x) - Simd::LoadI(qs + x));
        }
      } else if (enter < height_) {
        const int* qa = Row(enter, win.quantity);
        for (int x = 0; x < width_; x += Simd::kLanes) {
          Simd::Store(c + x, Simd::LoadI(c + x) + Simd::LoadI(qa + x));
        }
      } else if (leave >= 0) {
        const int* qs = Row(leave, win.quantity);
        for (int x = 0; x < width_; x += Simd::kLanes) {
          Simd::Store(c + x, Simd::LoadI(c + x) - Simd::LoadI(qs + x));
        }
      }
    }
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
    for (int k : {kWV5, kWD5, kWS5, kWM5, kWZ5}) RowSum<2>(columns_[k], 0, w, sums_[k]);
    RowSum<4>(columns_[kWG9], 0, w, sums_[kWG9]);
    for (int k : {kWA2, kWA4, kWA8}) RowSum<3>(columns_[k], 0, w, sums_[k]);
    for (int k : {kWV15, kWD15, kWS15}) {  // 15 = three abutting 5-wide sums.
      int* h5 = wide_ + 5;
      RowSum<2>(columns_[k], -5, w + 5, h5);
      int* out = sums_[k];
      for (int x = 0; x < w; x += Simd::kLanes) {
        Simd::Store(out + x, Simd::LoadI(h5 + x - 5) + Simd::LoadI(h5 + x) + Simd::LoadI(h5 + x + 5));
      }
    }

    const int* n5 = sums_[kWV5];
    const int* n15 = sums_[kWV15];
    const int* s5 = sums_[kWD5];
    const int* s15 = sums_[kWD15];  // n15, s15, q15: the 15 x 15 statistics.
    const int* q5 = sums_[kWS5];
    const int* q15 = sums_[kWS15];
    const int* g9 = sums_[kWG9];
    const int* m5 = sums_[kWM5];
    const int* z5 = sums_[kWZ5];
    const int* dq = Row(y, kQDisp);
    float* f_mean = features_[kMeanDeviation5];
    float* f_std5 = features_[kStd5];
    float* f_std15 = features_[kStd15];
    float* f_border = features_[kBorderDistance];
    float* f_position = features_[kDisparityPosition];
    float* f_texture = features_[kTexture];
    float* f_match = features_[kMatchError];
    float* f_zero = features_[kZeroShiftGain];
    const float* cols5 = columns_in_[0];
    const float* cols9 = columns_in_[2];
    const I one = Simd::SetI(1);
    const F zero = Simd::SetF(0.0f), unit = Simd::SetF(1.0f),
            inv_unit = Simd::SetF(1.0f / unit_), inv_unit2 = Simd::SetF(1.0f / (unit_ * unit_)),
            centre = Simd::SetF(static_cast<float>(centre_)),
            rows5 = Simd::SetF(static_cast<float>(RowsIn(y, 2))),
            texture_scale = Simd::SetF(8.0f * static_cast<float>(RowsIn(y, 4))),
            edge_y = Simd::SetF(static_cast<float>(std::min(y, height_ - 1 - y))),
            last_x = Simd::SetF(static_cast<float>(w - 1)), min_d = Simd::SetF(in_.min_disparity),
            inv_range = Simd::SetF(1.0f / in_.num_disparities), lane = Simd::Iota();
    for (int x = 0; x < w; x += Simd::kLanes) {
      const F inv5 = unit / Simd::ToF(Simd::Max(Simd::LoadI(n5 + x), one));
      const F q = Simd::ToF(Simd::LoadI(dq + x));  // [1/u px], centred
      const F mean5 = Simd::ToF(Simd::LoadI(s5 + x)) * inv5;
      Simd::Store(f_mean + x, Simd::Abs(q - mean5) * inv_unit);
      const F var5 = Simd::Variance(Simd::LoadI(q5 + x), Simd::LoadI(s5 + x), Simd::LoadI(n5 + x));
      const F var15 =
          Simd::Variance(Simd::LoadI(q15 + x), Simd::LoadI(s15 + x), Simd::LoadI(n15 + x));
      Simd::Store(f_std5 + x, Simd::Sqrt(Simd::Max(var5 * inv_unit2, zero)));  // [px]
      Simd::Store(f_std15 + x, Simd::Sqrt(Simd::Max(var15 * inv_unit2, zero)));
      const F d = (q + centre) * inv_unit;  // [px], to 1/u px
      const F fx = Simd::SetF(static_cast<float>(x)) + lane;
      Simd::Store(f_border + x, Simd::Min(Simd::Min(fx - d, last_x - fx), edge_y));
      Simd::Store(f_position + x, (d - min_d) * inv_range);
      Simd::Store(f_texture + x,
                  Simd::ToF(Simd::LoadI(g9 + x)) / (texture_scale * Simd::LoadF(cols9 + x)));
      const F match = Simd::ToF(Simd::LoadI(m5 + x)) * inv5;
      Simd::Store(f_match + x, match);
      Simd::Store(f_zero + x,
                  Simd::ToF(Simd::LoadI(z5 + x)) / (rows5 * Simd::LoadF(cols5 + x)) - match);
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
    const F rows7 = Simd::SetF(static_cast<float>(RowsIn(y, 3)));
    const float* cols7 = columns_in_[1];
    float* out = features_[kDistinctiveness];
    for (int s = 0; s < 3; ++s) {
      const int* h = sums_[kWA2 + s];
      float* mean = self_mean_[s];
      for (int x = 0; x < w; x += Simd::kLanes) {
        Simd::Store(mean + x, Simd::ToF(Simd::LoadI(h + x)) / (rows7 * Simd::LoadF(cols7 + x)));
      }
    }
    const float* m2 = self_mean_[0];
    const float* m4 = self_mean_[1];
    const float* m8 = self_mean_[2];
    const int head = std::min(w, 8);
    for (int x = 0; x < head; ++x) {
      const float a = std::min(std::min(m2[x], m4[x]), m8[x]);
      const float b = std::min(std::min(m2[std::max(0, x - 2)], m4[std::max(0, x - 4)]), m8[std::max(0, x - 8)]);
      out[x] = std::min(a, b);
    }
    for (int x = head; x < w; x += Simd::kLanes) {
      const F a = Simd::Min(Simd::Min(Simd::LoadF(m2 + x), Simd::LoadF(m4 + x)), Simd::LoadF(m8 + x));
      const F b = Simd::Min(Simd::Min(Simd::LoadF(m2 + x - 2), Simd::LoadF(m4 + x - 4)),
                            Simd::LoadF(m8 + x - 8));
      Simd::Store(out + x, Simd::Min(a, b));
    }
  }

  static I Pick(const int* valid, const int* d, int x, I centre) {
    return Simd::Select(Simd::NonZero(Simd::LoadI(valid + x)), Simd::LoadI(d + x), centre);
  }

  static void Sort(I* p, int a, int b) {
    const I lo = Simd::Min(p[a], p[b]);
    p[b] = Simd::Max(p[a], p[b]);
    p[a] = lo;
  }

  // |d - median of the 3x3 neighbourhood|, an invalid or off-image neighbour counting as d (it
  // neither supports nor contradicts the pixel). The 19-exchange median network of 9 values.
  void MedianDeviation(int y) {
    const int w = width_;
    const int* vc = Row(y, kQValid);
    const int* dc = Row(y, kQDisp);
    const int* vu = y > 0 ? Row(y - 1, kQValid) : never_valid_;
    const int* du = y > 0 ? Row(y - 1, kQDisp) : never_valid_;
    const int* vd = y + 1 < height_ ? Row(y + 1, kQValid) : never_valid_;
    const int* dd = y + 1 < height_ ? Row(y + 1, kQDisp) : never_valid_;
    float* out = features_[kMedianDeviation3];
    const F inv_unit = Simd::SetF(1.0f / unit_);
    for (int x = 0; x < w; x += Simd::kLanes) {
      const I c = Simd::LoadI(dc + x);
      I p[9] = {Pick(vu, du, x - 1, c), Pick(vu, du, x, c), Pick(vu, du, x + 1, c),
                Pick(vc, dc, x - 1, c), c,                  Pick(vc, dc, x + 1, c),
                Pick(vd, dd, x - 1, c), Pick(vd, dd, x, c), Pick(vd, dd, x + 1, c)};
      Sort(p, 1, 2); Sort(p, 4, 5); Sort(p, 7, 8);
      Sort(p, 0, 1); Sort(p, 3, 4); Sort(p, 6, 7);
      Sort(p, 1, 2); Sort(p, 4, 5); Sort(p, 7, 8);
      Sort(p, 0, 3); Sort(p, 5, 8); Sort(p, 4, 7);
      Sort(p, 3, 6); Sort(p, 1, 4); Sort(p, 2, 5);
      Sort(p, 4, 7); Sort(p, 4, 2); Sort(p, 6, 4);
      Sort(p, 4, 2);
      Simd::Store(out + x, Simd::ToF(Simd::Abs(c - p[4])) * inv_unit);
    }
  }

  // |d - d_R(x - d)|, 8 px when x - d is off the image or the right view has no match there.
  void LeftRight(int y) {
    const int w = width_;
    const float* d = RowOf(in_.disparity, y);
    const std::uint8_t* ok = RowOf(in_.valid, y);
    const int* dq = Row(y, kQDisp);
    const float* dr = RowOf(in_.right_value, y);
    const std::uint8_t* okr = RowOf(in_.right_valid, y);
    float* out = features_[kLrDiff];
    for (int x = 0; x < w; ++x) {
      float lr = 8.0f;
      if (ok[x]) {
        const int xr = x - RoundedDisparity(dq[x]);
        if (xr >= 0 && xr < w && okr[xr]) lr = std::min(8.0f, std::fabs(d[x] - dr[xr]));
      }
      out[x] = lr;
    }
  }

  void Costs(int y) {
    const int w = width_;
    const float* m = RowOf(in_.margin, y);
    const std::int32_t* best = RowOf(in_.best_cost, y);
    const std::int32_t* curvature = RowOf(in_.curvature, y);
    float* f_margin = features_[kCostMargin];
    float* f_best = features_[kCostBest];
    float* f_curvature = features_[kCostCurvature];
    const float inv_area = 1.0f / in_.block_area;
    for (int x = 0; x < w; ++x) {
      f_margin[x] = std::isfinite(m[x]) ? m[x] : 3.0f;
      f_best[x] = static_cast<float>(best[x]) * inv_area;
      f_curvature[x] = static_cast<float>(curvature[x]) * inv_area;
    }
  }

  const Inputs& in_;
  const int width_, height_;
  int shift_ = 4;       // log2 of u, kQDisp's units per px.
  float unit_ = 16.0f;  // u
  int centre_ = 0;      // round(u x the middle of the search range) [1/u px]
  int* ring_[kRing][kRowQuantities];
  int* columns_[kWindows];
  int* sums_[kWindows];
  int* wide_;
  int* never_valid_;
  float* features_[kFeatureCount];
  float* self_mean_[3];
  float* disparity_row_;
  float* columns_in_[3];  // Radii 2, 3, 4: columns of the window inside the image.
  unsigned char* left_rows_[3];  // Rows r - 1, r, r + 1 of the left view (edges replicated).
  unsigned char* ok_row_;
  unsigned char* right_row_;
};
