// Independent, reproducible random streams: one std::mt19937_64 per sensor and purpose, seeded from
// the simulation seed and a fixed stream number through SplitMix64, so that changing one sensor's
// parameters (or the number of draws it makes) never changes another sensor's numbers.
#pragma once

#include <cstdint>
#include <random>

namespace nav::sim {

enum class Stream : std::uint64_t {
  kImuConstants = 1,  // turn-on biases, scale factors
  kAccelNoise = 2,
  kGyroNoise = 3,
  kBiasWalk = 4,
  kBiasSteps = 5,
  kVibration = 6,
  kOnboard = 7,
  kMagNoise = 8,
  kMagDisturbance = 9,
  kGpsNoise = 10,
  kGpsEvents = 11,        // dropouts, outliers, outages
  kMagAnomaly = 12,       // drive-time local magnetic anomalies
  kGyroInstability = 13,  // the gyro's Gauss-Markov bias instability
};

// SplitMix64 finaliser (Steele, Lea, Flood 2014): a bijective mix of 64 bits.
inline std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

inline std::mt19937_64 MakeStream(std::uint64_t seed, Stream stream) {
  return std::mt19937_64(SplitMix64(SplitMix64(seed) ^ static_cast<std::uint64_t>(stream)));
}

}  // namespace nav::sim
