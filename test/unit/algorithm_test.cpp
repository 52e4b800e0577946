// ExtractQD ask/tell: budget per generation, result validation, failures, ordering independence.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/tasks/arm.hpp"
#include "test_support.hpp"

namespace eqd {
namespace {

// tiny_task (test_support.hpp): descriptor x0 in 4 cells; here fitness -(x1 - 0.5)^2 + N(0, 0.1^2).
using test::tiny_task;

EvaluationResult evaluate_tiny(const Job& job) {
  EvaluationResult r;
  r.job_id = job.id;
  Rng rng(job.noise_seed);
  std::normal_distribution<double> normal(0.0, 0.1);
  for (std::uint32_t s = 0; s < job.samples; ++s) {
    r.fitness.push_back(-(job.genotype[1] - 0.5) * (job.genotype[1] - 0.5) + normal(rng));
    r.descriptors.push_back(job.genotype[0]);
  }
  return r;
}

std::vector<EvaluationResult> evaluate_all(const std::vector<Job>& jobs) {
  std::vector<EvaluationResult> out;
  for (const Job& j : jobs) out.push_back(evaluate_tiny(j));
  return out;
}

AlgorithmConfig tiny_eme() {
  AlgorithmConfig c;
  c.name = "tiny_eme";
  c.sampling_size = 16;
  c.samples = 2;
  c.depth = 2;
  c.extraction.type = "random_exponential";
  c.extraction.proportion = 0.25;  // 4 extracts, (16 - 4) / 2 = 6 offspring
  return c;
}

AlgorithmConfig preset(const std::string& name) {
  AlgorithmConfig c;
  c.name = name;
  if (name == "me_sampling") c.samples = 32;
  if (name == "as") {
    c.samples = 2;
    c.depth = 2;
    c.extraction.type = "whole_container";
  }
  if (name == "eme") {
    c.samples = 2;
    c.depth = 8;
    c.extraction.type = "random_exponential";
  }
  return c;
}

void step(ExtractQD& a) { a.tell(evaluate_all(a.ask())); }

void expect_same_archive(const GridContainer& a, const GridContainer& b) {
  ASSERT_EQ(a.cells().size(), b.cells().size());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t c = 0; c < a.cells().size(); ++c) {
    ASSERT_EQ(a.cells()[c].size(), b.cells()[c].size()) << "cell " << c;
    for (std::size_t r = 0; r < a.cells()[c].size(); ++r) {
      const Individual& x = *a.cells()[c][r];
      const Individual& y = *b.cells()[c][r];
      EXPECT_EQ(x.id, y.id);
      EXPECT_EQ(x.genotype, y.genotype);
      EXPECT_EQ(x.estimates.fitness, y.estimates.fitness);
      EXPECT_EQ(x.estimates.descriptor, y.estimates.descriptor);
      EXPECT_EQ(x.samples.total_received(), y.samples.total_received());
    }
  }
}

// ---------- budget ----------

TEST(Budget, PresetsOnTheArm) {
  const std::size_t cells = 256;  // the arm's 16 x 16 grid
  const Budget me = plan_budget(preset("me"), cells * 1);
  EXPECT_EQ(me.offspring, 1024u);
  EXPECT_EQ(me.max_extracts, 0u);
  EXPECT_EQ(plan_budget(preset("me_sampling"), cells).offspring, 32u);
  const Budget as = plan_budget(preset("as"), cells * 2);
  EXPECT_EQ(as.max_extracts, 512u);
  EXPECT_EQ(as.offspring, 256u);
  const Budget eme = plan_budget(preset("eme"), cells * 8);
  EXPECT_EQ(eme.max_extracts, 256u);
  EXPECT_EQ(eme.offspring, 384u);
  EXPECT_EQ(eme.samples_per_offspring, 2u);
  EXPECT_EQ(eme.sampling_size, 1024u);
  // Random extraction is capped by the container's capacity.
  EXPECT_EQ(plan_budget(preset("eme"), 100).max_extracts, 100u);
  EXPECT_EQ(plan_budget(preset("eme"), 100).offspring, 462u);
}

TEST(Budget, WholeContainerOnTooBigAGridIsRefusedWithTheNumbers) {
  try {
    plan_budget(preset("as"), 1024 * 2);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("2048"), std::string::npos) << m;
    EXPECT_NE(m.find("1024"), std::string::npos) << m;
    EXPECT_NE(m.find("as"), std::string::npos) << m;
  }
  // The same through the algorithm's constructor on a 32 x 32 grid.
  TaskSpec big = tiny_task();
  big.descriptor = {Vector::Zero(2), Vector::Ones(2)};
  big.cells_per_dimension = {32, 32};
  EXPECT_THROW(ExtractQD(preset("as"), big, 0), std::invalid_argument);
  EXPECT_NO_THROW(ExtractQD(preset("eme"), big, 0));
  // Exactly at the limit is fine: 1022 extracts + 2 samples = 1024.
  EXPECT_EQ(plan_budget(preset("as"), 1022).offspring, 1u);
  EXPECT_THROW(plan_budget(preset("as"), 1023), std::invalid_argument);
}

TEST(BudgetDeathTest, ZeroSamplesPerOffspringIsRefusedNotADivisionByZero) {
  AlgorithmConfig c = preset("me");
  c.samples = 0;  // AlgorithmConfig is a plain struct: hand-built configs bypass from_yaml's checks
  EXPECT_EXIT(
      {
        try {
          plan_budget(c, 256);
        } catch (const std::invalid_argument&) {
          std::_Exit(0);
        }
        std::_Exit(1);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST(Ask, MeGives1024SingleSampleJobs) {
  const ArmTask arm(ArmConfig::defaults_for("arm_fitness_noise"));
  ExtractQD a(preset("me"), arm.spec(), 5);
  auto worker = arm.make_worker();
  for (int g = 0; g < 2; ++g) {
    const auto jobs = a.ask();
    ASSERT_EQ(jobs.size(), 1024u);
    std::set<std::uint64_t> ids;
    for (const Job& j : jobs) {
      EXPECT_EQ(j.samples, 1u);
      EXPECT_FALSE(j.reevaluation);
      EXPECT_EQ(j.generation, static_cast<std::uint64_t>(g));
      EXPECT_EQ(j.noise_seed, derive_seed(purpose_seed(5, SeedPurpose::kEvaluationNoise), j.id));
      EXPECT_TRUE((j.genotype.array() >= 0.0).all() && (j.genotype.array() <= 1.0).all());
      ids.insert(j.id);
    }
    EXPECT_EQ(ids.size(), 1024u);
    EXPECT_EQ(*ids.begin(), 1u + 1024u * g);
    std::vector<EvaluationResult> results;
    for (const Job& j : jobs) results.push_back(worker->evaluate(j));
    a.tell(results);
    EXPECT_FALSE(a.generation_open());
    EXPECT_EQ(a.evaluations(), 1024u * (g + 1));
    EXPECT_EQ(a.last_metrics().offspring, 1024u);
    EXPECT_EQ(a.last_metrics().extracted, 0u);
  }
}

TEST(Ask, EmeSplitsTheBudgetBetweenExtractsAndOffspring) {
  const ArmTask arm(ArmConfig::defaults_for("arm_fitness_noise"));
  ExtractQD a(preset("eme"), arm.spec(), 1);
  auto worker = arm.make_worker();
  bool saw_full_share = false;
  for (int g = 0; g < 12; ++g) {
    const std::size_t held = a.container().size();
    const auto jobs = a.ask();
    const std::size_t expected_extracts = std::min<std::size_t>(held, 256);
    // An empty container spends the whole budget on random genotypes (the authors' init batch).
    const std::size_t expected_offspring = held == 0 ? 512 : 384;
    ASSERT_EQ(jobs.size(), expected_extracts + expected_offspring) << "generation " << g;
    std::uint64_t samples = 0;
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      const bool extract = i < expected_extracts;  // extracted elites come first
      EXPECT_EQ(jobs[i].reevaluation, extract);
      EXPECT_EQ(jobs[i].samples, extract ? 1u : 2u);
      samples += jobs[i].samples;
    }
    EXPECT_EQ(a.container().size(), held - expected_extracts);  // extracted elites left the grid
    if (g == 0) {
      EXPECT_EQ(samples, 1024u);
    }
    if (held >= 256) {
      EXPECT_EQ(samples, 1024u);
      saw_full_share = true;
    }
    std::vector<EvaluationResult> results;
    for (const Job& j : jobs) results.push_back(worker->evaluate(j));
    a.tell(results);
    EXPECT_EQ(a.last_metrics().extracted, expected_extracts);
    EXPECT_EQ(a.last_metrics().offspring, expected_offspring);
  }
  EXPECT_TRUE(saw_full_share);
}

TEST(Ask, ArchiveSamplingExtractsTheWholeContainer) {
  const ArmTask arm(ArmConfig::defaults_for("arm_fitness_noise"));
  ExtractQD a(preset("as"), arm.spec(), 2);
  auto worker = arm.make_worker();
  for (int g = 0; g < 4; ++g) {
    const std::size_t held = a.container().size();
    if (g > 0) {
      EXPECT_GT(held, 0u);
    }
    const auto jobs = a.ask();
    EXPECT_EQ(a.container().size(), 0u);
    ASSERT_EQ(jobs.size(), held + (g == 0 ? 512 : 256)) << "generation " << g;
    std::size_t extracts = 0;
    for (const Job& j : jobs) extracts += j.reevaluation;
    EXPECT_EQ(extracts, held);
    std::vector<EvaluationResult> results;
    for (const Job& j : jobs) results.push_back(worker->evaluate(j));
    a.tell(results);
    EXPECT_LE(a.container().size(), 512u);
  }
}

TEST(Ask, WhileAGenerationIsOpenThrows) {
  ExtractQD a(tiny_eme(), tiny_task(), 0);
  const auto jobs = a.ask();
  EXPECT_TRUE(a.generation_open());
  EXPECT_THROW(a.ask(), std::logic_error);
  a.tell({evaluate_tiny(jobs[0])});
  EXPECT_THROW(a.ask(), std::logic_error);
  EXPECT_EQ(a.pending_jobs().size(), jobs.size() - 1);
  std::vector<EvaluationResult> rest;
  for (std::size_t i = 1; i < jobs.size(); ++i) rest.push_back(evaluate_tiny(jobs[i]));
  a.tell(rest);
  EXPECT_FALSE(a.generation_open());
  EXPECT_TRUE(a.pending_jobs().empty());
  EXPECT_NO_THROW(a.ask());
}

// ---------- tell ----------

TEST(Tell, OrderAndGroupingDoNotMatter) {
  ExtractQD ordered(tiny_eme(), tiny_task(), 9);
  ExtractQD shuffled(tiny_eme(), tiny_task(), 9);
  std::mt19937 shuffle_rng(123);
  for (int g = 0; g < 8; ++g) {
    step(ordered);
    auto results = evaluate_all(shuffled.ask());
    std::shuffle(results.begin(), results.end(), shuffle_rng);
    const std::size_t third = results.size() / 3;
    using Batch = std::vector<EvaluationResult>;
    shuffled.tell(Batch(results.begin(), results.begin() + third));
    EXPECT_TRUE(shuffled.generation_open());
    shuffled.tell(Batch(results.begin() + third, results.begin() + 2 * third));
    for (auto it = results.begin() + 2 * third; it != results.end(); ++it) shuffled.tell({*it});
    ASSERT_FALSE(shuffled.generation_open());
    expect_same_archive(ordered.container(), shuffled.container());
  }
  EXPECT_GT(ordered.container().size(), 4u);
  EXPECT_EQ(ordered.evaluations(), shuffled.evaluations());
}

TEST(Tell, MalformedResultsAreRejectedCountedAndChangeNothing) {
  ExtractQD clean(tiny_eme(), tiny_task(), 4);
  ExtractQD noisy(tiny_eme(), tiny_task(), 4);
  step(clean);
  const auto old_jobs = noisy.ask();
  const auto old_results = evaluate_all(old_jobs);
  noisy.tell(old_results);

  // Generation 1: feed every malformed variant first, then the good results.
  const auto clean_results = evaluate_all(clean.ask());
  const auto jobs = noisy.ask();
  auto good = evaluate_all(jobs);
  const EvaluationResult& extract = good.front();  // 1 sample
  ASSERT_TRUE(jobs.front().reevaluation);
  const EvaluationResult& child = good.back();  // 2 samples
  ASSERT_FALSE(jobs.back().reevaluation);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();

  struct Case {
    EvaluationResult r;
    TellStatus expected;
  };
  std::vector<Case> cases;
  auto with = [](EvaluationResult r, auto edit) {
    edit(r);
    return r;
  };
  cases.push_back({with(child, [](EvaluationResult& r) { r.job_id = 0; }), TellStatus::kUnknownId});
  cases.push_back({with(child, [](EvaluationResult& r) { r.job_id = 100000; }), TellStatus::kUnknownId});
  cases.push_back({old_results.front(), TellStatus::kStale});
  cases.push_back({with(child, [](EvaluationResult& r) { r.fitness.pop_back(); }), TellStatus::kWrongSampleCount});
  cases.push_back(
      {with(extract, [](EvaluationResult& r) { r.fitness.push_back(0.0); }), TellStatus::kWrongSampleCount});
  cases.push_back(
      {with(child, [](EvaluationResult& r) { r.descriptors.push_back(0.5); }), TellStatus::kWrongDescriptorDimension});
  cases.push_back(
      {with(extract, [](EvaluationResult& r) { r.descriptors.clear(); }), TellStatus::kWrongDescriptorDimension});
  cases.push_back({with(child, [&](EvaluationResult& r) { r.fitness[1] = nan; }), TellStatus::kNonFinite});
  cases.push_back({with(child, [&](EvaluationResult& r) { r.fitness[0] = -inf; }), TellStatus::kNonFinite});
  cases.push_back({with(extract, [&](EvaluationResult& r) { r.descriptors[0] = nan; }), TellStatus::kNonFinite});
  cases.push_back({with(child, [&](EvaluationResult& r) { r.descriptors[1] = inf; }), TellStatus::kNonFinite});

  std::map<TellStatus, std::uint64_t> expected_counts;
  for (const Case& c : cases) {
    const auto out = noisy.tell({c.r});
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].status, c.expected) << to_string(out[0].status) << ": " << out[0].reason;
    EXPECT_EQ(out[0].job_id, c.r.job_id);
    EXPECT_TRUE(out[0].rejected());
    EXPECT_FALSE(out[0].reason.empty());
    ++expected_counts[c.expected];
    EXPECT_EQ(noisy.pending_jobs().size(), jobs.size()) << "a rejected result must not answer its job";
  }
  EXPECT_EQ(noisy.rejection_counts(), expected_counts);
  EXPECT_EQ(noisy.rejection_counts().at(TellStatus::kNonFinite), 4u);

  // Good results in one call with a duplicate inside it: the duplicate is rejected, the rest accepted.
  auto batch = good;
  batch.push_back(good[2]);
  const auto out = noisy.tell(batch);
  for (std::size_t i = 0; i < good.size(); ++i) EXPECT_EQ(out[i].status, TellStatus::kAccepted);
  EXPECT_EQ(out.back().status, TellStatus::kDuplicate);
  EXPECT_FALSE(noisy.generation_open());
  // After closing, a result of the closed generation is stale.
  EXPECT_EQ(noisy.tell({good[0]})[0].status, TellStatus::kStale);
  EXPECT_EQ(noisy.rejection_counts().at(TellStatus::kDuplicate), 1u);
  EXPECT_EQ(noisy.rejection_counts().at(TellStatus::kStale), 2u);

  clean.tell(clean_results);
  expect_same_archive(clean.container(), noisy.container());
  EXPECT_EQ(clean.evaluations(), noisy.evaluations());
  EXPECT_TRUE(clean.rejection_counts().empty());
}

TEST(Tell, FailedOffspringIsDropped) {
  ExtractQD a(tiny_eme(), tiny_task(), 3);
  const auto jobs = a.ask();
  ASSERT_EQ(jobs.size(), 8u);  // empty container: the whole budget on 16 / 2 offspring, no extracts
  std::vector<EvaluationResult> results = evaluate_all(jobs);
  for (std::size_t i = 1; i < results.size(); ++i) {
    results[i].ok = false;
    results[i].error = "simulator exploded";
    results[i].fitness.clear();  // malformed payloads do not matter for a failure
  }
  const auto out = a.tell(results);
  EXPECT_EQ(out[0].status, TellStatus::kAccepted);
  for (std::size_t i = 1; i < out.size(); ++i) {
    EXPECT_EQ(out[i].status, TellStatus::kEvaluationFailed);
    EXPECT_FALSE(out[i].rejected());
    EXPECT_EQ(out[i].reason, "simulator exploded");
  }
  EXPECT_FALSE(a.generation_open());
  EXPECT_TRUE(a.rejection_counts().empty());
  ASSERT_EQ(a.container().size(), 1u);
  const Individual* only = a.container().top(a.container().filled_cell_indices()[0]);
  EXPECT_EQ(only->id, jobs[0].id);
  EXPECT_EQ(only->genotype, jobs[0].genotype);
  EXPECT_EQ(only->samples.total_received(), 2u);
  EXPECT_EQ(a.last_metrics().offspring, 1u);
}

TEST(Tell, FailedExtractedEliteReturnsUnchanged) {
  ExtractQD a(tiny_eme(), tiny_task(), 6);
  for (int g = 0; g < 5; ++g) step(a);
  struct Snapshot {
    std::uint64_t received;
    double fitness;
    Vector genotype;
  };
  std::map<std::uint64_t, Snapshot> before;
  for (const auto& cell : a.container().cells())
    for (const auto& s : cell) before[s->id] = {s->samples.total_received(), s->estimates.fitness, s->genotype};
  const std::size_t size_before = a.container().size();

  const auto jobs = a.ask();
  std::vector<EvaluationResult> results = evaluate_all(jobs);
  std::size_t extracts = 0;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    extracts += jobs[i].reevaluation;
    results[i].ok = false;  // offspring fail too, so only the elites can come back
  }
  ASSERT_EQ(extracts, 4u);
  const auto out = a.tell(results);
  for (const auto& o : out) EXPECT_EQ(o.status, TellStatus::kEvaluationFailed);
  EXPECT_EQ(a.last_metrics().extracted, 4u);
  EXPECT_EQ(a.last_metrics().offspring, 0u);
  // Every elite is back where it was, with the samples and estimates it had.
  EXPECT_EQ(a.container().size(), size_before);
  std::size_t seen = 0;
  for (const auto& cell : a.container().cells())
    for (const auto& s : cell) {
      ASSERT_EQ(before.count(s->id), 1u);
      const Snapshot& b = before[s->id];
      EXPECT_EQ(s->samples.total_received(), b.received);
      EXPECT_EQ(s->estimates.fitness, b.fitness);
      EXPECT_EQ(s->genotype, b.genotype);
      ++seen;
    }
  EXPECT_EQ(seen, before.size());
}

TEST(Tell, ExtractedElitesGainExactlyOneSampleAndTheEstimatorIsConfigurable) {
  for (const FitnessEstimator estimator : {FitnessEstimator::kMedian, FitnessEstimator::kMean}) {
    AlgorithmConfig c = tiny_eme();
    c.fitness_estimator = estimator;
    ExtractQD a(c, tiny_task(), 8);
    for (int g = 0; g < 4; ++g) step(a);
    std::map<std::uint64_t, std::size_t> received;
    for (const auto& cell : a.container().cells())
      for (const auto& s : cell) received[s->id] = s->samples.total_received();
    const auto jobs = a.ask();
    std::set<std::uint64_t> extracted;  // ids that left the grid
    for (const auto& [id, n] : received) extracted.insert(id);
    for (const auto& cell : a.container().cells())
      for (const auto& s : cell) extracted.erase(s->id);
    ASSERT_EQ(extracted.size(), 4u);
    a.tell(evaluate_all(jobs));
    for (const auto& cell : a.container().cells())
      for (const auto& s : cell) {
        const auto it = received.find(s->id);
        const std::size_t expected = it == received.end() ? 2 : it->second + extracted.count(s->id);
        EXPECT_EQ(s->samples.total_received(), expected) << "id " << s->id;
        const double want =
            estimator == FitnessEstimator::kMean ? s->estimates.fitness_mean : s->estimates.fitness_median;
        EXPECT_EQ(s->estimates.fitness, want);
      }
  }
}

TEST(TellStatus, Names) {
  EXPECT_STREQ(to_string(TellStatus::kAccepted), "accepted");
  EXPECT_STREQ(to_string(TellStatus::kEvaluationFailed), "evaluation_failed");
  EXPECT_STREQ(to_string(TellStatus::kUnknownId), "unknown_id");
  EXPECT_STREQ(to_string(TellStatus::kDuplicate), "duplicate");
  EXPECT_STREQ(to_string(TellStatus::kStale), "stale");
  EXPECT_STREQ(to_string(TellStatus::kWrongSampleCount), "wrong_sample_count");
  EXPECT_STREQ(to_string(TellStatus::kWrongDescriptorDimension), "wrong_descriptor_dimension");
  EXPECT_STREQ(to_string(TellStatus::kNonFinite), "non_finite");
}

}  // namespace
}  // namespace eqd
