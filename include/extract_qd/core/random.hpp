#pragma once
// Explicit, seedable randomness. No global generator anywhere in the package.
#include <cstdint>
#include <random>

namespace eqd {

using Rng = std::mt19937_64;

// SplitMix64 finaliser: a well-mixed 64-bit value from any input, so that
// neighbouring job ids give unrelated noise seeds.
inline std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Seed of a child stream derived from a parent seed and a key (job id, purpose tag...).
inline std::uint64_t derive_seed(std::uint64_t parent, std::uint64_t key) {
  return mix64(mix64(parent) ^ (key * 0xD1B54A32D192ED03ULL + 0x632BE59BD9B4E019ULL));
}

// Purpose tags keep the streams of one run apart.
enum class SeedPurpose : std::uint64_t {
  kAlgorithm = 1,      // selection, variation, extraction
  kEvaluationNoise = 2,  // noise of optimisation jobs
  kReevaluation = 3,   // noise of corrected-archive re-evaluations
  kNoisyProbe = 4,     // `eqd_run --evaluate`
};

inline std::uint64_t purpose_seed(std::uint64_t run_seed, SeedPurpose purpose) {
  return derive_seed(run_seed, static_cast<std::uint64_t>(purpose));
}

}  // namespace eqd
