// Seeded, allocation-free random numbers: the one generator of every seeded
// draw in the library (sensor models, gusts).
//
// xoshiro256++ (Blackman and Vigna, "Scrambled linear pseudorandom number
// generators", ACM TOMS 2021) seeded through splitmix64, with Box-Muller
// normals. Written here rather than std::normal_distribution because the
// standard distributions are implementation-defined: a seeded simulation must
// produce the same samples with libstdc++, libc++ and on the firmware.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace quadsmc::estimation {

/// Plain-data generator state; copy it to fork a stream.
struct Rng {
  std::uint64_t s[4]{};
  double cached_normal{0.0};
  bool has_cached_normal{false};

  explicit Rng(std::uint64_t seed = 0) {
    std::uint64_t z = seed;
    for (auto& word : s) {
      // splitmix64 step: decorrelates nearby seeds.
      z += 0x9e3779b97f4a7c15ULL;
      std::uint64_t x = z;
      x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
      x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
      word = x ^ (x >> 31);
    }
  }

  std::uint64_t NextU64() {
    const std::uint64_t result = Rotl(s[0] + s[3], 23) + s[0];
    const std::uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = Rotl(s[3], 45);
    return result;
  }

  /// Uniform on [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

  /// Uniform on (0, 1]: safe to take the log of.
  double UniformOpen0() { return 1.0 - Uniform(); }

  /// Standard normal (Box-Muller; the second value of each pair is cached).
  double Normal() {
    if (has_cached_normal) {
      has_cached_normal = false;
      return cached_normal;
    }
    const double radius = std::sqrt(-2.0 * std::log(UniformOpen0()));
    const double angle = 2.0 * std::numbers::pi * Uniform();
    cached_normal = radius * std::sin(angle);
    has_cached_normal = true;
    return radius * std::cos(angle);
  }

  bool Bernoulli(double p) { return Uniform() < p; }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
};

}  // namespace quadsmc::estimation
