// Seeded pseudo-random numbers for the simulator. Everything here is specified bit for bit
// (no std:: distributions, whose output differs between standard libraries), so the same
// seed gives the same dataset on every platform.
#pragma once

#include <cmath>
#include <cstdint>

namespace rmgs::sim {

// SplitMix64 finalizer: a strong 64-bit mix, used to derive independent streams.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A seed for sub-stream `stream` of `seed` (e.g. one per sensor, one per scan).
constexpr std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream) {
  return mix64(seed ^ mix64(stream + 0x632BE59BD9B4E019ull));
}

// Uniform double in [0, 1) from the top 53 bits.
inline double to_unit(std::uint64_t x) {
  return static_cast<double>(x >> 11) * 0x1.0p-53;
}

// xoshiro256** (Blackman & Vigna): a fast sequential generator for the IMU noise.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    std::uint64_t z = seed;
    for (auto& w : s_)
      w = mix64(z++);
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
  double uniform() { return to_unit(next()); }
  // Standard normal by Box-Muller (both values are used).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]: log stays finite
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2.0 * M_PI * u2);
    has_spare_ = true;
    return r * std::cos(2.0 * M_PI * u2);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
  double spare_ = 0;
  bool has_spare_ = false;
};

// Counter-based draws: the k-th value for a key depends on nothing else, so parallel
// workers (one LiDAR point each) produce the same numbers in any order.
inline double hashed_uniform(std::uint64_t key, std::uint64_t k) {
  return to_unit(mix64(key ^ mix64(k)));
}
inline double hashed_normal(std::uint64_t key, std::uint64_t k) {
  const double u1 = 1.0 - hashed_uniform(key, 2 * k);
  const double u2 = hashed_uniform(key, 2 * k + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

}  // namespace rmgs::sim
