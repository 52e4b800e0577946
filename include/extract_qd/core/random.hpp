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
  kAlgorithm = 1,        // selection, variation, extraction
  kEvaluationNoise = 2,  // noise of optimisation jobs
  kReevaluation = 3,     // noise of corrected-archive re-evaluations
  kNoisyProbe = 4,       // `eqd_run --evaluate`
  kPolicyGradient = 5,   // the TD3 learner: network initialisation, replay batches, target noise
};

// xoshiro256** (Blackman & Vigna), seeded through SplitMix64: 32 bytes of state, so a fresh
// generator per job costs nanoseconds where a mt19937_64 costs microseconds. Used for the noise
// of one job; satisfies UniformRandomBitGenerator, so std distributions accept it.
class NoiseRng {
 public:
  using result_type = std::uint64_t;
  explicit NoiseRng(std::uint64_t seed) {
    for (auto& word : state_) {  // the SplitMix64 sequence from `seed`
      word = mix64(seed);
      seed += 0x9E3779B97F4A7C15ULL;
    }
  }
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type{0}; }
  result_type operator()() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t state_[4];
};

inline std::uint64_t purpose_seed(std::uint64_t run_seed, SeedPurpose purpose) {
  return derive_seed(run_seed, static_cast<std::uint64_t>(purpose));
}

}  // namespace eqd
