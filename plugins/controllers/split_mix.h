// SplitMix64 (Steele, Lea & Flood, OOPSLA 2014): a tiny generator whose output is fixed by its
// definition, so that a controller's seed gives the same points on every platform and standard
// library (std::uniform_real_distribution's output is not specified).
#pragma once

#include <cstdint>

namespace stereoloop::controllers {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }  // [0, 1)
  // Uniform on 0..k-1 (k >= 1).
  int Below(int k) { return static_cast<int>(Next() % static_cast<std::uint64_t>(k)); }

 private:
  std::uint64_t state_;
};

}  // namespace stereoloop::controllers
