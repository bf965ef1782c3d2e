#pragma once
// Random numbers that are the same on every platform and standard library:
// xoshiro256** seeded by splitmix64, with samples derived from the raw bits
// here (the std::*_distribution classes differ between libraries).
#include <cmath>
#include <cstdint>

namespace foamjam {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    for (auto& s : s_) s = splitmix(seed);
  }
  std::uint64_t next() {
    const std::uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0]; s_[3] ^= s_[1]; s_[1] ^= s_[2]; s_[0] ^= s_[3];
    s_[2] ^= t; s_[3] = rotl(s_[3], 45);
    return r;
  }
  // Uniform on [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Symmetric triangular distribution on [mean(1-w), mean(1+w)], mode mean,
  // by inverting its CDF (sqrt is correctly rounded, so this is portable).
  double triangular(double mean, double w) {
    const double u = uniform();
    if (u < 0.5) return mean * (1.0 - w + w * std::sqrt(2.0 * u));
    return mean * (1.0 + w - w * std::sqrt(2.0 * (1.0 - u)));
  }
  // A standard normal sample by Marsaglia's polar method (two uniforms per
  // try, the second sample discarded): std::log makes it the same bits for
  // a given libm, not across every one.
  double normal() {
    for (;;) {
      const double u = 2 * uniform() - 1, v = 2 * uniform() - 1, s = u * u + v * v;
      if (s > 0 && s < 1) return u * std::sqrt(-2 * std::log(s) / s);
    }
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix(std::uint64_t& z) {
    std::uint64_t r = (z += 0x9e3779b97f4a7c15ULL);
    r = (r ^ (r >> 30)) * 0xbf58476d1ce4e5b9ULL;
    r = (r ^ (r >> 27)) * 0x94d049bb133111ebULL;
    return r ^ (r >> 31);
  }
  std::uint64_t s_[4];
};

}  // namespace foamjam
