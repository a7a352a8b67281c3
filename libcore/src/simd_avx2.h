// The AVX2 SIMD type of the per-ISA kernels (confidence_pass_kernel.h): 256-bit vectors of eight
// int32 or float lanes, with the same results as simd_128.h lane for lane (no FMA: the kernels'
// float arithmetic rounds as the baseline's does). Included inside a kernel's namespace, in a
// region compiled for AVX2 (confidence_pass_avx2.cc). Expects <immintrin.h>.

struct Simd {
  static constexpr int kLanes = 8;
  struct I {
    __m256i v;
  };
  struct F {
    __m256 v;
  };

  static I LoadI(const int* p) { return {_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p))}; }
  static F LoadF(const float* p) { return {_mm256_loadu_ps(p)}; }
  static void Store(int* p, const I& a) { _mm256_storeu_si256(reinterpret_cast<__m256i*>(p), a.v); }
  static void Store(float* p, const F& a) { _mm256_storeu_ps(p, a.v); }
  static I SetI(int a) { return {_mm256_set1_epi32(a)}; }
  static F SetF(float a) { return {_mm256_set1_ps(a)}; }
  static F Iota() { return {_mm256_setr_ps(0.0f, 1.0f, 2.0f, 3.0f, 4.0f, 5.0f, 6.0f, 7.0f)}; }
  static I LoadBytes(const unsigned char* p) {
    return {_mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)))};
  }
  static I Min(const I& a, const I& b) { return {_mm256_min_epi32(a.v, b.v)}; }
  static I Max(const I& a, const I& b) { return {_mm256_max_epi32(a.v, b.v)}; }
  // minps/maxps, as OpenCV's v_min/v_max for floats (the second operand on NaN).
  static F Min(const F& a, const F& b) { return {_mm256_min_ps(a.v, b.v)}; }
  static F Max(const F& a, const F& b) { return {_mm256_max_ps(a.v, b.v)}; }
  static I Abs(const I& a) { return {_mm256_abs_epi32(a.v)}; }
  static F Abs(const F& a) { return {_mm256_andnot_ps(_mm256_set1_ps(-0.0f), a.v)}; }
  static I AbsDiff(const I& a, const I& b) { return {_mm256_abs_epi32(_mm256_sub_epi32(a.v, b.v))}; }
  static I ShiftLeft1(const I& a) { return {_mm256_slli_epi32(a.v, 1)}; }
  static I Round(const F& a) { return {_mm256_cvtps_epi32(a.v)}; }  // To nearest, ties to even.
  static F ToF(const I& a) { return {_mm256_cvtepi32_ps(a.v)}; }
  static F Sqrt(const F& a) { return {_mm256_sqrt_ps(a.v)}; }
  static I NonZero(const I& a) {
    const __m256i zero = _mm256_cmpeq_epi32(a.v, _mm256_setzero_si256());
    return {_mm256_xor_si256(zero, _mm256_set1_epi32(-1))};
  }
  static I Select(const I& mask, const I& a, const I& b) {
    return {_mm256_blendv_epi8(b.v, a.v, mask.v)};
  }
  static F Variance(const I& q, const I& s, const I& n) {
    const __m256i n1 = _mm256_max_epi32(n.v, _mm256_set1_epi32(1));
    const __m128 lo = VarianceHalf(_mm256_castsi256_si128(q.v), _mm256_castsi256_si128(s.v),
                                   _mm256_castsi256_si128(n1));
    const __m128 hi = VarianceHalf(_mm256_extracti128_si256(q.v, 1),
                                   _mm256_extracti128_si256(s.v, 1),
                                   _mm256_extracti128_si256(n1, 1));
    return {_mm256_set_m128(hi, lo)};
  }
  static __m128 VarianceHalf(__m128i q4, __m128i s4, __m128i n4) {
    const __m256d qd = _mm256_cvtepi32_pd(q4), sd = _mm256_cvtepi32_pd(s4),
                  nd = _mm256_cvtepi32_pd(n4);
    return _mm256_cvtpd_ps(
        _mm256_div_pd(_mm256_sub_pd(qd, _mm256_div_pd(_mm256_mul_pd(sd, sd), nd)), nd));
  }
};

inline Simd::I operator+(const Simd::I& a, const Simd::I& b) { return {_mm256_add_epi32(a.v, b.v)}; }
inline Simd::I operator-(const Simd::I& a, const Simd::I& b) { return {_mm256_sub_epi32(a.v, b.v)}; }
inline Simd::I operator*(const Simd::I& a, const Simd::I& b) { return {_mm256_mullo_epi32(a.v, b.v)}; }
inline Simd::I operator&(const Simd::I& a, const Simd::I& b) { return {_mm256_and_si256(a.v, b.v)}; }
inline Simd::F operator+(const Simd::F& a, const Simd::F& b) { return {_mm256_add_ps(a.v, b.v)}; }
inline Simd::F operator-(const Simd::F& a, const Simd::F& b) { return {_mm256_sub_ps(a.v, b.v)}; }
inline Simd::F operator*(const Simd::F& a, const Simd::F& b) { return {_mm256_mul_ps(a.v, b.v)}; }
inline Simd::F operator/(const Simd::F& a, const Simd::F& b) { return {_mm256_div_ps(a.v, b.v)}; }
