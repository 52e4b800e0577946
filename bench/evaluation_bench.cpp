// Cost of one arm evaluation job, and of the per-job noise generator it constructs.
//
// ArmWorker::evaluate seeds a fresh eqd::Rng (std::mt19937_64) from the job's noise seed for
// every job; the rng_* benchmarks isolate that cost next to a SplitMix64 stream, a generator
// with one word of state, to show how much of a job is spent seeding. Automatic timing; explicit
// seeds. bench/run turns the JSON output into `figure <benchmark>_ns <value> ns` lines.
#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>

#include "extract_qd/core/random.hpp"
#include "extract_qd/tasks/arm.hpp"

namespace {

constexpr std::uint64_t kSeed = 0x5EED0100;

void evaluate_arm_job(benchmark::State& state, std::uint32_t samples) {
  const eqd::ArmTask task(eqd::ArmConfig::defaults_for("arm_fitness_noise"));
  auto worker = task.make_worker();
  eqd::Rng rng(kSeed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  eqd::Vector genotype(8);
  for (Eigen::Index k = 0; k < genotype.size(); ++k) genotype[k] = unit(rng);
  std::uint64_t job = 1;
  for (auto _ : state) {
    eqd::EvaluationResult r = worker->evaluate(job, genotype, samples, eqd::derive_seed(kSeed, job));
    benchmark::DoNotOptimize(r.fitness.data());
    ++job;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * samples);
}

// One offspring job of ME (N = 1), of EME / AS (N = 2), and of ME-Sampling (N = 32).
void arm_evaluate_job_1_sample(benchmark::State& state) { evaluate_arm_job(state, 1); }
void arm_evaluate_job_2_samples(benchmark::State& state) { evaluate_arm_job(state, 2); }
void arm_evaluate_job_32_samples(benchmark::State& state) { evaluate_arm_job(state, 32); }

// What ArmWorker::evaluate does before its first noise draw: seed a 312-word Mersenne Twister
// (and the first draw regenerates all 312 words).
void rng_mt19937_64_seed_and_first_draw(benchmark::State& state) {
  std::uint64_t seed = kSeed;
  for (auto _ : state) {
    eqd::Rng rng(seed++);
    benchmark::DoNotOptimize(rng());
  }
}

// For comparison: a one-word generator seeded from the same value.
struct SplitMix64 {
  using result_type = std::uint64_t;
  std::uint64_t state;
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return ~result_type{0}; }
  result_type operator()() {
    state += 0x9E3779B97F4A7C15ULL;
    return eqd::mix64(state);
  }
};

void rng_splitmix64_seed_and_first_draw(benchmark::State& state) {
  std::uint64_t seed = kSeed;
  for (auto _ : state) {
    SplitMix64 rng{seed++};
    benchmark::DoNotOptimize(rng());
  }
}

BENCHMARK(arm_evaluate_job_1_sample)->Unit(benchmark::kNanosecond);
BENCHMARK(arm_evaluate_job_2_samples)->Unit(benchmark::kNanosecond);
BENCHMARK(arm_evaluate_job_32_samples)->Unit(benchmark::kNanosecond);
BENCHMARK(rng_mt19937_64_seed_and_first_draw)->Unit(benchmark::kNanosecond);
BENCHMARK(rng_splitmix64_seed_and_first_draw)->Unit(benchmark::kNanosecond);

}  // namespace

BENCHMARK_MAIN();
