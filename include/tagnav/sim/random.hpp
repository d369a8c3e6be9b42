#pragma once
/// \file
/// Counter-based random numbers for the simulator. Every draw is addressed by (seed, stream,
/// keys): the value does not depend on the order in which draws are made, so the output is
/// the same whatever order tags come back from a radius query, and changing one model (say the
/// IMU noise) never changes the realisation of another (say the RF channel). The mixing is
/// SplitMix64 [Steele14]; normal deviates by Box-Muller. Portable: no std:: distribution
/// (whose algorithms are implementation-defined) is used, so datasets are byte-identical
/// across standard libraries.

#include <cmath>
#include <cstdint>
#include <numbers>

namespace tagnav::sim {

/// Independent random streams of one simulation run (OpenVINS: separate seeds for truth and
/// noise). The numeric values are part of the output's definition: do not renumber.
enum class Stream : std::uint64_t {
  kWorld = 1,        ///< truth: tag-to-tag r(1) spread, transmit phases, dead tags
  kChannel = 2,      ///< RF noise: shadowing, fading, outliers, receiver outages
  kImu = 3,          ///< IMU white noise and bias random walk
  kWheel = 4,        ///< wheel-speed noise and scale factor
  kCompass = 5,      ///< compass noise, bias and disturbance
  kCalibration = 6,  ///< calibration-sample generation (Song §6.1 protocol)
  kRanges = 7,       ///< ranging-radio noise, NLOS and dropouts
  kGnss = 8,         ///< GNSS position, speed and course errors
  kOdometry = 9,     ///< odometry speed and yaw-rate noise
};

/// SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
[[nodiscard]] constexpr std::uint64_t mix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30U)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27U)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31U);
}

/// A stateless random stream: bits(a, b, c) is a pure function of the seed, the stream and
/// the three keys.
class RandomStream {
 public:
  constexpr RandomStream(std::uint64_t seed, Stream stream) noexcept
      : key_(mix64(mix64(seed) ^ (static_cast<std::uint64_t>(stream) * 0xD1B54A32D192ED03ULL))) {}

  /// 64 random bits for the given keys.
  [[nodiscard]] constexpr std::uint64_t bits(std::uint64_t a, std::uint64_t b = 0,
                                             std::uint64_t c = 0) const noexcept {
    return mix64(mix64(mix64(key_ ^ a) ^ b) ^ c);
  }
  /// Uniform deviate in the open interval (0, 1).
  [[nodiscard]] double uniform(std::uint64_t a, std::uint64_t b = 0,
                               std::uint64_t c = 0) const noexcept {
    // 53 random bits, offset by half an ulp so that neither 0 nor 1 is returned.
    return (static_cast<double>(bits(a, b, c) >> 11U) + 0.5) * 0x1.0p-53;
  }
  /// Standard normal deviate (Box-Muller, cosine branch).
  [[nodiscard]] double normal(std::uint64_t a, std::uint64_t b = 0,
                              std::uint64_t c = 0) const noexcept {
    const double u1 = uniform(a, b, c);
    const double u2 = uniform(a ^ 0xA5A5A5A5A5A5A5A5ULL, b, c + 0x5851F42D4C957F2DULL);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  /// A second standard normal deviate independent of normal(a, b, c) (sine branch of the same
  /// pair).
  [[nodiscard]] double normal2(std::uint64_t a, std::uint64_t b = 0,
                               std::uint64_t c = 0) const noexcept {
    const double u1 = uniform(a, b, c);
    const double u2 = uniform(a ^ 0xA5A5A5A5A5A5A5A5ULL, b, c + 0x5851F42D4C957F2DULL);
    return std::sqrt(-2.0 * std::log(u1)) * std::sin(2.0 * std::numbers::pi * u2);
  }

 private:
  std::uint64_t key_;
};

}  // namespace tagnav::sim
