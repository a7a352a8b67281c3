// The baseline SIMD type of the per-ISA kernels (confidence_pass_kernel.h): OpenCV's 128-bit
// universal intrinsics, SSE2 on x86-64 and NEON on ARM. Included inside a kernel's namespace.
// Expects <opencv2/core/hal/intrin.hpp> before inclusion.

struct Simd {
  static constexpr int kLanes = 4;
  using I = cv::v_int32x4;
  using F = cv::v_float32x4;

  static I LoadI(const int* p) { return cv::v_load(p); }
  static F LoadF(const float* p) { return cv::v_load(p); }
  static void Store(int* p, const I& v) { cv::v_store(p, v); }
  static void Store(float* p, const F& v) { cv::v_store(p, v); }
  static I SetI(int v) { return cv::v_setall_s32(v); }
  static F SetF(float v) { return cv::v_setall_f32(v); }
  static F Iota() { return F(0.0f, 1.0f, 2.0f, 3.0f); }
  // kLanes bytes, zero-extended. Reads 8 bytes (a 64-bit vector load): v_load_expand_q reads its
  // 4 through a misaligned int, which UBSan rightly reports.
  static I LoadBytes(const unsigned char* p) {
    cv::v_uint16x8 words, unused16;
    cv::v_expand(cv::v_load_low(p), words, unused16);
    cv::v_uint32x4 dwords, unused32;
    cv::v_expand(words, dwords, unused32);
    return cv::v_reinterpret_as_s32(dwords);
  }
  static I Min(const I& a, const I& b) { return cv::v_min(a, b); }
  static I Max(const I& a, const I& b) { return cv::v_max(a, b); }
  static F Min(const F& a, const F& b) { return cv::v_min(a, b); }
  static F Max(const F& a, const F& b) { return cv::v_max(a, b); }
  static I Abs(const I& a) { return cv::v_reinterpret_as_s32(cv::v_abs(a)); }
  static F Abs(const F& a) { return cv::v_abs(a); }
  static I AbsDiff(const I& a, const I& b) { return Abs(a - b); }
  static I ShiftLeft1(const I& a) { return a << 1; }
  static I Round(const F& a) { return cv::v_round(a); }  // To nearest, ties to even.
  static F ToF(const I& a) { return cv::v_cvt_f32(a); }
  static F Sqrt(const F& a) { return cv::v_sqrt(a); }
  static I NonZero(const I& a) { return a != cv::v_setzero_s32(); }  // All ones where a != 0.
  static I Select(const I& mask, const I& a, const I& b) { return cv::v_select(mask, a, b); }
  // (q - s^2 / n) / n in double, n clamped to >= 1, rounded to float: the variance times n's
  // units from exact integer sums.
  static F Variance(const I& q, const I& s, const I& n) {
    const I n1 = cv::v_max(n, cv::v_setall_s32(1));
    const cv::v_float64x2 q0 = cv::v_cvt_f64(q), q1 = cv::v_cvt_f64_high(q);
    const cv::v_float64x2 s0 = cv::v_cvt_f64(s), s1 = cv::v_cvt_f64_high(s);
    const cv::v_float64x2 n0 = cv::v_cvt_f64(n1), nh = cv::v_cvt_f64_high(n1);
    return cv::v_cvt_f32((q0 - s0 * s0 / n0) / n0, (q1 - s1 * s1 / nh) / nh);
  }
};
