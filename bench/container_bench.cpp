// Container benchmarks: batch insertion and extraction on a 32x32 grid of depth 8.
//
// What is timed (see bench/README.md):
//  * Benchmarks marked "manual time" time only the call under test with a steady clock
//    (SetIterationTime); the input for the next call (fresh candidates, a fresh empty container,
//    putting extracted elites back) is built outside the timed region, without PauseTiming.
//  * Round-trip benchmarks time everything in the loop body (automatic timing): the container
//    is back in its starting state after each iteration, so every iteration does the same work.
//
// Every random stream has an explicit seed, so the inputs are identical from run to run.
//
// bench/run turns the JSON output into `figure <benchmark>_us <value> us` lines.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/extraction.hpp"
#include "extract_qd/core/grid.hpp"
#include "extract_qd/core/individual.hpp"

namespace {

using eqd::GridContainer;
using eqd::Individual;
using eqd::Rng;
using Slot = std::unique_ptr<Individual>;
using Clock = std::chrono::steady_clock;

constexpr int kSide = 32;                     // 32 x 32 = 1024 cells
constexpr std::size_t kDepth = 8;             // capacity 8192
constexpr std::size_t kBatch = 1024;          // candidates per insertion
constexpr std::size_t kExtract = 256;         // EME: p = 0.25 of S = 1024
constexpr std::size_t kGenes = 8;             // arm genotype
constexpr std::size_t kBuffer = 500;          // sample_buffer_size of the presets
constexpr std::size_t kElitesSamples = 4;     // samples held by each elite of the prepared full grid
constexpr std::size_t kOffspringSamples = 2;  // EME's N

// Explicit seeds, one per stream.
constexpr std::uint64_t kSeedFullGrid = 0x5EED0001;
constexpr std::uint64_t kSeedCandidates = 0x5EED0002;
constexpr std::uint64_t kSeedContainerRng = 0x5EED0003;  // handed to insert()/extract()

eqd::GridGeometry geometry() {
  return eqd::GridGeometry(eqd::Bounds{eqd::Vector::Zero(2), eqd::Vector::Ones(2)}, {kSide, kSide});
}

GridContainer empty_container(std::size_t depth = kDepth) {
  return GridContainer(geometry(), depth, std::make_shared<eqd::FitnessRankOrdering>());
}

// An individual at descriptor (x, y) whose samples are noisy around `fitness`, like a real one;
// built into a spare one (reset) when `spare` holds any.
Slot make_individual(std::uint64_t id, double x, double y, double fitness, std::size_t samples, Rng& rng,
                     std::vector<Slot>* spare = nullptr) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.1);
  eqd::Vector genotype(static_cast<Eigen::Index>(kGenes));
  for (Eigen::Index k = 0; k < genotype.size(); ++k) genotype[k] = unit(rng);
  Slot who;
  if (spare && !spare->empty()) {
    who = std::move(spare->back());
    spare->pop_back();
    who->reset(id, genotype, 2, kBuffer, eqd::kNoParent, 0);
  } else {
    who = std::make_unique<Individual>(id, std::move(genotype), 2, kBuffer, eqd::kNoParent, 0);
  }
  const double descriptor[2] = {x, y};
  for (std::size_t s = 0; s < samples; ++s) who->samples.add(fitness + noise(rng), descriptor);
  who->recompute_estimates(eqd::FitnessEstimator::kMedian);
  return who;
}

// Offspring-like candidates: descriptor uniform over [0, 1)^2 (about one per cell), fitness
// from the same distribution as the prepared elites, N = 2 samples each.
std::vector<Slot> make_candidates(std::size_t count, Rng& rng, std::uint64_t& next_id,
                                  std::vector<Slot>* spare = nullptr) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> fitness(-1.0, 0.0);
  std::vector<Slot> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const double x = unit(rng);
    const double y = unit(rng);
    out.push_back(make_individual(next_id++, x, y, fitness(rng), kOffspringSamples, rng, spare));
  }
  return out;
}

// Every cell holding `depth` individuals (descriptor inside the cell), like a late generation.
GridContainer full_container(std::uint64_t& next_id, std::size_t depth = kDepth) {
  Rng rng(kSeedFullGrid);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> fitness(-1.0, 0.0);
  std::vector<Slot> all;
  all.reserve(static_cast<std::size_t>(kSide * kSide) * depth);
  for (int i = 0; i < kSide; ++i) {
    for (int j = 0; j < kSide; ++j) {
      for (std::size_t k = 0; k < depth; ++k) {
        const double x = (i + unit(rng)) / kSide;
        const double y = (j + unit(rng)) / kSide;
        all.push_back(make_individual(next_id++, x, y, fitness(rng), kElitesSamples, rng));
      }
    }
  }
  GridContainer container = empty_container(depth);
  Rng insert_rng(kSeedContainerRng);
  container.insert(std::move(all), insert_rng);
  if (container.size() != container.capacity()) throw std::logic_error("full_container: grid is not full");
  return container;
}

double seconds_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

void report_status(benchmark::State& state, std::size_t new_cell, std::size_t new_top, std::size_t kept,
                   std::size_t rejected) {
  const double total = static_cast<double>(new_cell + new_top + kept + rejected);
  if (total == 0) return;
  state.counters["new_cell"] = static_cast<double>(new_cell) / total;
  state.counters["new_top"] = static_cast<double>(new_top) / total;
  state.counters["kept"] = static_cast<double>(kept) / total;
  state.counters["rejected"] = static_cast<double>(rejected) / total;
}

// (a) 1024 candidates into a grid that is already full (steady state). Insertion into a full
// grid leaves it full, so the same container serves every iteration; only the fresh candidates
// are built (untimed) between calls. Timed: insert(), including freeing whoever is evicted or
// rejected.
void insert_1024_into_full_1024x8(benchmark::State& state) {
  std::uint64_t next_id = 1;
  GridContainer container = full_container(next_id);
  Rng candidate_rng(kSeedCandidates);
  Rng container_rng(kSeedContainerRng);
  std::size_t counts[4] = {0, 0, 0, 0};
  for (auto _ : state) {
    std::vector<Slot> batch = make_candidates(kBatch, candidate_rng, next_id);
    const auto t0 = Clock::now();
    eqd::InsertSummary summary = container.insert(std::move(batch), container_rng);
    const auto t1 = Clock::now();
    state.SetIterationTime(seconds_between(t0, t1));
    benchmark::DoNotOptimize(summary.status.data());
    for (eqd::InsertStatus s : summary.status) ++counts[static_cast<int>(s)];
  }
  report_status(state, counts[0], counts[1], counts[2], counts[3]);
}

// (a') The same at depth 1 (MAP-Elites' container, as sferes2's grid): 1024 candidates into a full
// 32 x 32 grid; the figure to read is ns_per_solution. With `recycle`, as the generation loop runs
// it: the grid hands back whoever it drops (rejected candidates, evicted members) and the next
// candidates are built from them (ExtractQD's spare individuals), so no individual is freed or
// allocated per solution; the candidates are the same, value for value. Timed: insert(),
// including freeing the rejected candidates unless recycled.
void insert_into_full_depth_one(benchmark::State& state, bool recycle) {
  std::uint64_t next_id = 1;
  GridContainer container = full_container(next_id, 1);
  Rng candidate_rng(kSeedCandidates);
  Rng container_rng(kSeedContainerRng);
  std::vector<Slot> spare;
  std::vector<Slot>* dropped = recycle ? &spare : nullptr;
  std::size_t counts[4] = {0, 0, 0, 0};
  double seconds = 0.0;
  for (auto _ : state) {
    std::vector<Slot> batch = make_candidates(kBatch, candidate_rng, next_id, dropped);
    const auto t0 = Clock::now();
    eqd::InsertSummary summary = container.insert(std::move(batch), container_rng, dropped);
    const auto t1 = Clock::now();
    state.SetIterationTime(seconds_between(t0, t1));
    seconds += seconds_between(t0, t1);
    benchmark::DoNotOptimize(summary.status.data());
    for (eqd::InsertStatus s : summary.status) ++counts[static_cast<int>(s)];
  }
  report_status(state, counts[0], counts[1], counts[2], counts[3]);
  state.counters["ns_per_solution"] =
      1e9 * seconds / static_cast<double>(std::max<benchmark::IterationCount>(state.iterations(), 1) * kBatch);
}
void insert_1024_into_full_1024x1(benchmark::State& state) { insert_into_full_depth_one(state, false); }
void insert_1024_into_full_1024x1_recycled(benchmark::State& state) { insert_into_full_depth_one(state, true); }

// (a) 1024 candidates into a freshly constructed empty grid (like generation 0). The empty
// container and the candidates are built, and the previous filled container destroyed, untimed.
void insert_1024_into_empty_1024x8(benchmark::State& state) {
  std::uint64_t next_id = 1;
  Rng candidate_rng(kSeedCandidates);
  Rng container_rng(kSeedContainerRng);
  std::optional<GridContainer> container;
  std::size_t counts[4] = {0, 0, 0, 0};
  for (auto _ : state) {
    container.reset();
    container.emplace(empty_container());
    std::vector<Slot> batch = make_candidates(kBatch, candidate_rng, next_id);
    const auto t0 = Clock::now();
    eqd::InsertSummary summary = container->insert(std::move(batch), container_rng);
    const auto t1 = Clock::now();
    state.SetIterationTime(seconds_between(t0, t1));
    benchmark::DoNotOptimize(summary.status.data());
    for (eqd::InsertStatus s : summary.status) ++counts[static_cast<int>(s)];
  }
  report_status(state, counts[0], counts[1], counts[2], counts[3]);
}

// (b) EME's extraction step: RandomExponentialExtraction of 256 from the full 1024x8 grid.
// Timed: extract() only. The 256 extracted elites are then put back (untimed), which restores
// exactly the same full grid, so every iteration extracts from identical contents.
void eme_extract_256_from_full_1024x8(benchmark::State& state) {
  std::uint64_t next_id = 1;
  GridContainer container = full_container(next_id);
  const eqd::RandomExponentialExtraction extraction(kExtract);
  Rng container_rng(kSeedContainerRng);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    std::vector<Slot> out = extraction.extract(container, container_rng);
    const auto t1 = Clock::now();
    state.SetIterationTime(seconds_between(t0, t1));
    if (out.size() != kExtract) state.SkipWithError("extracted the wrong number of elites");
    container.insert(std::move(out), container_rng);
  }
}

// (b) Round trip, all timed: extract 256 and insert the same 256 back.
void eme_extract_256_and_reinsert_full_1024x8(benchmark::State& state) {
  std::uint64_t next_id = 1;
  GridContainer container = full_container(next_id);
  const eqd::RandomExponentialExtraction extraction(kExtract);
  Rng container_rng(kSeedContainerRng);
  for (auto _ : state) {
    std::vector<Slot> out = extraction.extract(container, container_rng);
    eqd::InsertSummary summary = container.insert(std::move(out), container_rng);
    benchmark::DoNotOptimize(summary.status.data());
  }
  if (container.size() != container.capacity()) state.SkipWithError("round trip lost elites");
}

// The container side of one EME generation at S = 1024 on this grid: extract 256, then insert
// those 256 (their estimates unchanged) together with 384 fresh offspring. Timed: extract() and
// insert(); the offspring are built untimed. Evaluation, sample bookkeeping and
// recompute_estimates() of the extracted elites are not included.
void eme_generation_container_step_1024x8(benchmark::State& state) {
  std::uint64_t next_id = 1;
  GridContainer container = full_container(next_id);
  const eqd::RandomExponentialExtraction extraction(kExtract);
  Rng candidate_rng(kSeedCandidates);
  Rng container_rng(kSeedContainerRng);
  for (auto _ : state) {
    std::vector<Slot> offspring = make_candidates((1024 - kExtract) / 2, candidate_rng, next_id);
    const auto t0 = Clock::now();
    std::vector<Slot> batch = extraction.extract(container, container_rng);
    for (Slot& s : offspring) batch.push_back(std::move(s));
    eqd::InsertSummary summary = container.insert(std::move(batch), container_rng);
    const auto t1 = Clock::now();
    state.SetIterationTime(seconds_between(t0, t1));
    benchmark::DoNotOptimize(summary.status.data());
  }
}

// (b) Whole-container extraction (Archive-Sampling) of the full 1024x8 grid: 8192 elites.
// Timed: extract() only; the elites are put back untimed.
void whole_extract_from_full_1024x8(benchmark::State& state) {
  std::uint64_t next_id = 1;
  GridContainer container = full_container(next_id);
  const eqd::WholeContainerExtraction extraction;
  Rng container_rng(kSeedContainerRng);
  for (auto _ : state) {
    const auto t0 = Clock::now();
    std::vector<Slot> out = extraction.extract(container, container_rng);
    const auto t1 = Clock::now();
    state.SetIterationTime(seconds_between(t0, t1));
    if (out.size() != container.capacity()) state.SkipWithError("extracted the wrong number of elites");
    container.insert(std::move(out), container_rng);
  }
}

// Round trip, all timed: take all 8192 and insert them back into the (now empty, capacity kept)
// grid. This is most of Archive-Sampling's container work per generation at this size.
void whole_extract_and_reinsert_full_1024x8(benchmark::State& state) {
  std::uint64_t next_id = 1;
  GridContainer container = full_container(next_id);
  const eqd::WholeContainerExtraction extraction;
  Rng container_rng(kSeedContainerRng);
  for (auto _ : state) {
    std::vector<Slot> out = extraction.extract(container, container_rng);
    eqd::InsertSummary summary = container.insert(std::move(out), container_rng);
    benchmark::DoNotOptimize(summary.status.data());
  }
  if (container.size() != container.capacity()) state.SkipWithError("round trip lost elites");
}

BENCHMARK(insert_1024_into_full_1024x8)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(insert_1024_into_empty_1024x8)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(insert_1024_into_full_1024x1)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(insert_1024_into_full_1024x1_recycled)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(eme_extract_256_from_full_1024x8)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(eme_extract_256_and_reinsert_full_1024x8)->Unit(benchmark::kMicrosecond);
BENCHMARK(eme_generation_container_step_1024x8)->UseManualTime()->Unit(benchmark::kMicrosecond);
// The timed call is ~30x shorter than the untimed re-insertion after it: a short minimum time
// keeps the wall time of this benchmark near the others'.
BENCHMARK(whole_extract_from_full_1024x8)->UseManualTime()->MinTime(0.02)->Unit(benchmark::kMicrosecond);
BENCHMARK(whole_extract_and_reinsert_full_1024x8)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
