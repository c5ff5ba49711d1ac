// The learner's own random generator (xoshiro256** seeded through
// splitmix64) with its own distributions, so that sampling and weight
// initialisation are identical across standard libraries and LibTorch
// versions. Internal to seac::agents.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace seac::agents {

class LearnerRng {
 public:
  explicit LearnerRng(std::uint64_t seed = 0) { reseed(seed); }

  void reseed(std::uint64_t seed) {
    std::uint64_t z = seed;
    for (auto& w : s_) {
      std::uint64_t r = (z += 0x9e3779b97f4a7c15ULL);
      r = (r ^ (r >> 30)) * 0xbf58476d1ce4e5b9ULL;
      r = (r ^ (r >> 27)) * 0x94d049bb133111ebULL;
      w = r ^ (r >> 31);
    }
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  // Standard normal by Box-Muller (both uniforms drawn each call; no cache).
  double normal() {
    double u1 = uniform();
    const double u2 = uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

  // n standard normals into `out` by Box-Muller, both values of each pair of
  // uniforms used (cos, then sin; the sin of the last pair is dropped when n
  // is odd). Nothing is cached between calls, so the stream depends only on
  // the generator and the n of each call. Used for Gaussian action noise.
  void normals(double* out, int n) {
    for (int i = 0; i < n; i += 2) {
      double u1 = uniform();
      const double u2 = uniform();
      if (u1 < 1e-300) u1 = 1e-300;
      const double r = std::sqrt(-2.0 * std::log(u1));
      const double t = 6.283185307179586 * u2;
      out[i] = r * std::cos(t);
      if (i + 1 < n) out[i + 1] = r * std::sin(t);
    }
  }

  const std::array<std::uint64_t, 4>& words() const { return s_; }
  void set_words(const std::array<std::uint64_t, 4>& w) { s_ = w; }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_{};
};

}  // namespace seac::agents
