#pragma once
// Counter-based random numbers: every random value is a pure function of (seed, stream, counter),
// so a frame's noise does not depend on what was drawn before it, on the order of loops, or on the
// time. Same seed, same bytes.

#include <array>
#include <cmath>
#include <cstdint>

namespace stereomap::sim {

/// SplitMix64's finaliser: a bijective 64-bit mix with good avalanche.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// A 64-bit random word for (seed, stream, a, b): streams separate uses (left noise, right noise,
/// sonar, odometry, textures), a and b are counters such as frame and pixel.
constexpr std::uint64_t counter_hash(std::uint64_t seed, std::uint64_t stream, std::uint64_t a,
                                     std::uint64_t b) {
  return mix64(mix64(mix64(seed ^ (stream * 0xd1b54a32d192ed03ULL)) ^ a) ^ b);
}

/// Uniform in [0, 1) from the top 53 bits.
constexpr double to_unit(std::uint64_t h) {
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

/// Standard normal deviates from 32 random bits by a 4096-entry inverse-CDF table with linear
/// interpolation on the low bits: exact quantiles at the knots, tails cut at about ±3.7σ.
/// Cheap enough for one or two per pixel per frame.
class NormalTable {
 public:
  NormalTable();
  /// A standard normal value from the 32 bits `bits`.
  [[nodiscard]] float operator()(std::uint32_t bits) const {
    const std::uint32_t i = bits >> 20;  // 12 bits: knot
    const float f = static_cast<float>(bits & 0xfffffu) * (1.0f / 1048576.0f);
    return table_[i] + f * (table_[i + 1] - table_[i]);
  }

 private:
  std::array<float, 4097> table_{};
};

/// A standard normal deviate from a 64-bit word by Box–Muller (for the few non-pixel draws:
/// sonar, odometry), full-precision tails.
inline double normal_from(std::uint64_t h) {
  const double u1 = (static_cast<double>(h >> 40) + 0.5) * (1.0 / 16777216.0);
  const double u2 = static_cast<double>((h >> 16) & 0xffffffULL) * (1.0 / 16777216.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

/// Streams of counter_hash used by the simulator (kept here so no two uses collide).
enum class RngStream : std::uint64_t {
  kLeftNoise = 1,
  kRightNoise = 2,
  kSonar = 3,
  kOdometry = 4,
  kTexture = 5,
};

}  // namespace stereomap::sim
