// Adapt-ME in parallel form (preset adapt_me_parallel): the adaptive extraction (buffer then challenged elites,
// capped), the variable offspring count of ExtractQD within the budget, and checkpoints holding the buffer and the
// challenged flags.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <unistd.h>
#include <vector>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/runner/checkpoint.hpp"
#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/extraction.hpp"
#include "extract_qd/core/grid.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/arm.hpp"

namespace eqd {
namespace {

namespace fs = std::filesystem;

// `samples` samples of `fitness` at the 1-D descriptor `descriptor`.
std::unique_ptr<Individual> who(std::uint64_t id, double fitness, std::size_t samples, double descriptor) {
  auto p = std::make_unique<Individual>(id, Vector::Constant(2, static_cast<double>(id)), 1, 50, kNoParent, 0);
  for (std::size_t s = 0; s < samples; ++s) p->samples.add(fitness, &descriptor);
  p->recompute_estimates(FitnessEstimator::kMedian);
  return p;
}

// Cell c of the 4-cell grid over [0, 1].
double in_cell(std::size_t c) { return (static_cast<double>(c) + 0.5) / 4.0; }

InsertStatus insert_one(GridContainer& g, std::unique_ptr<Individual> a, Rng& rng) {
  std::vector<std::unique_ptr<Individual>> v;
  v.push_back(std::move(a));
  return g.insert(std::move(v), rng).status.at(0);
}

std::vector<std::uint64_t> ids(const std::vector<std::unique_ptr<Individual>>& v) {
  std::vector<std::uint64_t> out;
  for (const auto& p : v) out.push_back(p->id);
  return out;
}

using Ids = std::vector<std::uint64_t>;

std::set<std::uint64_t> challenged_ids(const GridContainer& g) {
  std::set<std::uint64_t> out;
  for (const auto& cell : g.cells())
    for (const auto& m : cell)
      if (m->challenged) out.insert(m->id);
  return out;
}

// A 4-cell grid of depth 2, every used cell full: cell 0 holds 1 (1.0, 3 samples) over 5 (0.8, 3),
// cell 1 holds 2 (1.0, 2) over 3 (0.5, 1), cell 2 holds 4 (1.0, 1) over 6 (0.9, 2). Newcomers meet
// their cell's last elite: 11 (cell 2, 2.0 on 1 sample) beats 6 on fewer samples and waits for 2;
// 12 (cell 0, 2.0 on 1) beats 5 on fewer and waits for 3; 13 (cell 1, 0.3) is no better than 3,
// so it is dropped and 2 and 3 are challenged.
GridContainer buffered_grid() {
  GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {4}), 2,
                  std::make_shared<AdaptiveSamplingOrdering>());
  Rng rng(0);
  std::vector<std::unique_ptr<Individual>> elites;
  elites.push_back(who(1, 1.0, 3, in_cell(0)));
  elites.push_back(who(5, 0.8, 3, in_cell(0)));
  elites.push_back(who(2, 1.0, 2, in_cell(1)));
  elites.push_back(who(3, 0.5, 1, in_cell(1)));
  elites.push_back(who(4, 1.0, 1, in_cell(2)));
  elites.push_back(who(6, 0.9, 2, in_cell(2)));
  g.insert(std::move(elites), rng);
  EXPECT_EQ(insert_one(g, who(11, 2.0, 1, in_cell(2)), rng), InsertStatus::kDeferred);
  EXPECT_EQ(insert_one(g, who(12, 2.0, 1, in_cell(0)), rng), InsertStatus::kDeferred);
  EXPECT_EQ(insert_one(g, who(13, 0.3, 1, in_cell(1)), rng), InsertStatus::kRejected);
  EXPECT_EQ(ids(g.pending()), Ids({11, 12}));
  EXPECT_EQ(challenged_ids(g), (std::set<std::uint64_t>{2, 3}));
  EXPECT_EQ(g.size(), 6u);
  return g;
}

// The paper's rules on one cell of depth 2 holding 1 (1.0, 3 samples) over 5 (0.8, 3).
TEST(AdaptiveSamplingOrdering, NewcomersMeetTheLastEliteOfTheirCell) {
  auto cell = [] {
    GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {1}), 2,
                    std::make_shared<AdaptiveSamplingOrdering>());
    Rng rng(0);
    insert_one(g, who(1, 1.0, 3, 0.5), rng);
    insert_one(g, who(5, 0.8, 3, 0.5), rng);
    return g;
  };
  Rng rng(1);
  {  // Better than the last elite on as many samples: enters, the last elite leaves.
    GridContainer g = cell();
    EXPECT_EQ(insert_one(g, who(7, 0.9, 3, 0.5), rng), InsertStatus::kKeptInDepth);
    EXPECT_EQ(ids(g.cells()[0]), Ids({1, 7}));
    EXPECT_TRUE(challenged_ids(g).empty());
  }
  {  // Better than the top on fewer samples: waits; nobody is challenged.
    GridContainer g = cell();
    EXPECT_EQ(insert_one(g, who(7, 5.0, 2, 0.5), rng), InsertStatus::kDeferred);
    EXPECT_EQ(g.pending().at(0)->required_samples, 3u);
    EXPECT_EQ(ids(g.cells()[0]), Ids({1, 5}));
    EXPECT_TRUE(challenged_ids(g).empty());
  }
  {  // No better than the last elite (a tie counts as no better), even on more samples: dropped,
     // and every elite of the cell is challenged.
    GridContainer g = cell();
    EXPECT_EQ(insert_one(g, who(7, 0.8, 9, 0.5), rng), InsertStatus::kRejected);
    EXPECT_EQ(ids(g.cells()[0]), Ids({1, 5}));
    EXPECT_EQ(challenged_ids(g), (std::set<std::uint64_t>{1, 5}));
    EXPECT_TRUE(g.pending().empty());
  }
  {  // A cell with room takes any newcomer, whatever its samples.
    GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {1}), 2,
                    std::make_shared<AdaptiveSamplingOrdering>());
    insert_one(g, who(1, 1.0, 30, 0.5), rng);
    EXPECT_EQ(insert_one(g, who(7, -4.0, 1, 0.5), rng), InsertStatus::kKeptInDepth);
    EXPECT_EQ(ids(g.cells()[0]), Ids({1, 7}));
  }
}

// ---------- AdaptiveExtraction ----------

TEST(AdaptiveExtraction, TakesTheBufferOldestFirstThenChallengedElitesInCellOrder) {
  GridContainer g = buffered_grid();
  const AdaptiveExtraction ex(10);
  EXPECT_EQ(ex.name(), "adaptive");
  EXPECT_TRUE(ex.fills_budget());
  EXPECT_EQ(ex.max_extracts(g), 10u);
  EXPECT_EQ(ex.planned_extracts(g), 4u);
  Rng rng(0);
  const auto out = ex.extract(g, rng);
  ASSERT_EQ(ids(out), Ids({11, 12, 2, 3}));
  for (const auto& p : out) EXPECT_FALSE(p->challenged) << p->id;
  // Buffered newcomers keep the count they wait for; elites never wait.
  EXPECT_EQ(out[0]->required_samples, 2u);
  EXPECT_EQ(out[1]->required_samples, 3u);
  EXPECT_EQ(out[2]->required_samples, 0u);
  EXPECT_TRUE(g.pending().empty());
  EXPECT_EQ(g.size(), 4u);
  EXPECT_TRUE(g.cells()[1].empty());
  EXPECT_EQ(ex.planned_extracts(g), 0u);
  EXPECT_TRUE(ex.extract(g, rng).empty());
}

TEST(AdaptiveExtraction, RespectsTheCapAndPlannedExtractsMatches) {
  GridContainer g = buffered_grid();
  const AdaptiveExtraction two(2);
  Rng rng(0);
  std::vector<Ids> rounds;
  for (int round = 0; round < 3; ++round) {
    const std::size_t planned = two.planned_extracts(g);
    const auto out = two.extract(g, rng);
    EXPECT_EQ(out.size(), planned) << "round " << round;
    rounds.push_back(ids(out));
  }
  EXPECT_EQ(rounds, (std::vector<Ids>{{11, 12}, {2, 3}, {}}));

  GridContainer h = buffered_grid();
  const AdaptiveExtraction three(3);
  EXPECT_EQ(three.planned_extracts(h), 3u);
  EXPECT_EQ(ids(three.extract(h, rng)), Ids({11, 12, 2}));
  // Those over the cap stay challenged for the next generation.
  EXPECT_EQ(challenged_ids(h), (std::set<std::uint64_t>{3}));
  EXPECT_EQ(three.planned_extracts(h), 1u);

  GridContainer z = buffered_grid();
  const AdaptiveExtraction zero(0);
  EXPECT_EQ(zero.planned_extracts(z), 0u);
  EXPECT_TRUE(zero.extract(z, rng).empty());
  EXPECT_EQ(z.pending().size(), 2u);
}

TEST(AdaptiveExtraction, FactoryAndBudgetCapAtSamplingSizeMinusN) {
  AlgorithmConfig c;
  c.name = "adapt";
  c.sampling_size = 1024;
  c.samples = 1;
  c.depth = 8;
  c.depth_ordering = "adaptive";
  c.extraction.type = "adaptive";
  c.extraction.max_extracts = 2048;
  const auto ex = make_extraction(c);
  EXPECT_EQ(ex->name(), "adaptive");
  const GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {4}), 8,
                        std::make_shared<AdaptiveSamplingOrdering>());
  EXPECT_EQ(ex->max_extracts(g), 1023u);
  EXPECT_EQ(plan_budget(c, 256 * 8).max_extracts, 1023u);
  c.extraction.max_extracts = 100;
  EXPECT_EQ(make_extraction(c)->max_extracts(g), 100u);
  EXPECT_EQ(plan_budget(c, 256 * 8).max_extracts, 100u);
  EXPECT_EQ(plan_budget(c, 256 * 8).offspring, 924u);
  c.samples = 4;
  c.extraction.max_extracts = 5000;
  EXPECT_EQ(make_extraction(c)->max_extracts(g), 1020u);
}

// A newcomer better than the elite must not enter its cell before it has as many samples as that
// elite. Depth 1: elite 1 has 5 samples of 1.0; newcomer 2 one sample of 2.0, so it waits for 5.
TEST(AdaptMeParallel, ABetterNewcomerWaitsInTheBufferUntilItHasTheEliteSampleCount) {
  GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {1}), 1,
                  std::make_shared<AdaptiveSamplingOrdering>());
  const AdaptiveExtraction extraction(100);
  Rng rng(0);
  insert_one(g, who(1, 1.0, 5, 0.5), rng);
  ASSERT_EQ(insert_one(g, who(2, 2.0, 1, 0.5), rng), InsertStatus::kDeferred);
  ASSERT_EQ(g.pending().at(0)->required_samples, 5u);
  const double descriptor = 0.5;
  int entered_at = -1;
  for (int generation = 0; generation < 8; ++generation) {
    // One generation: extract, one more sample each (the same values: noise-free), insert back.
    auto out = extraction.extract(g, rng);
    for (auto& p : out) {
      EXPECT_EQ(p->id, 2u) << "the elite lost to nobody, so it is never re-sampled";
      p->samples.add(2.0, &descriptor);
      p->recompute_estimates(FitnessEstimator::kMedian);
    }
    g.insert(std::move(out), rng);
    ASSERT_EQ(g.cells()[0].size(), 1u) << "generation " << generation;
    const Individual& top = *g.cells()[0][0];
    if (top.id == 2) {
      ASSERT_GE(top.samples.total_received(), 5u) << "generation " << generation;
      if (entered_at < 0) entered_at = generation;
    } else {
      ASSERT_EQ(g.pending().size(), 1u) << "generation " << generation << ": the newcomer was lost";
    }
  }
  EXPECT_EQ(entered_at, 3) << "four more samples (generations 0-3) give it the elite's 5";
  EXPECT_TRUE(g.pending().empty());
}

// A newcomer no better than the elite gets the elite re-sampled; back from its re-sampling the
// elite is a resident again, so the next generation's fresh offspring still meet it.
TEST(AdaptMeParallel, AReturningEliteIsMetByTheOffspringOfItsGeneration) {
  GridContainer g(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {1}), 1,
                  std::make_shared<AdaptiveSamplingOrdering>());
  const AdaptiveExtraction extraction(100);
  Rng rng(0);
  insert_one(g, who(1, 1.0, 5, 0.5), rng);
  ASSERT_EQ(insert_one(g, who(2, 0.5, 1, 0.5), rng), InsertStatus::kRejected);
  auto batch = extraction.extract(g, rng);
  ASSERT_EQ(ids(batch), Ids({1}));
  const double descriptor = 0.5;
  batch[0]->samples.add(1.0, &descriptor);
  batch[0]->recompute_estimates(FitnessEstimator::kMedian);
  batch.push_back(who(3, 3.0, 1, 0.5));  // this generation's offspring
  const InsertSummary s = g.insert(std::move(batch), rng);
  ASSERT_EQ(g.cells()[0].size(), 1u);
  EXPECT_EQ(s.status[1], InsertStatus::kDeferred);
  EXPECT_EQ(g.top(0)->id, 1u);
  EXPECT_EQ(g.top(0)->samples.total_received(), 6u);
  EXPECT_EQ(g.pending().at(0)->required_samples, 6u);
}

// ---------- ExtractQD with adapt_me_parallel on the arm ----------

Experiment arm_preset(const std::string& task, const std::string& preset, std::vector<std::string> overrides) {
  overrides.push_back("run.seed=3");
  return compose_experiment({task, preset, "", overrides});
}

TEST(AdaptMeParallel, OffspringFillWhatTheExtractsLeaveAndNeverExceedTheBudget) {
  for (const std::uint64_t n : {1u, 3u}) {
    const Experiment e =
        arm_preset("arm_fitness_noise", "adapt_me_parallel", {"algorithm.samples=" + std::to_string(n)});
    ASSERT_EQ(e.algorithm.samples, n);
    const std::uint64_t s = e.algorithm.sampling_size;
    ASSERT_EQ(s, 1024u);
    ExtractQD a(e.algorithm, e.task->spec(), e.run.seed);
    const auto extraction = make_extraction(e.algorithm);
    auto worker = e.task->make_worker();
    std::set<std::uint64_t> extract_counts;
    std::uint64_t most = 0;
    for (int g = 0; g < 50; ++g) {
      const std::uint64_t planned = extraction->planned_extracts(a.container());
      const std::uint64_t before = a.evaluations();
      const auto jobs = a.ask();
      std::uint64_t extracts = 0;
      std::uint64_t samples = 0;
      for (std::size_t i = 0; i < jobs.size(); ++i) {
        const bool extract = i < planned;  // extracted individuals come first
        EXPECT_EQ(jobs[i].reevaluation, extract) << "generation " << g << " job " << i;
        EXPECT_EQ(jobs[i].samples, extract ? 1u : n);
        extracts += jobs[i].reevaluation;
        samples += jobs[i].samples;
      }
      EXPECT_EQ(extracts, planned) << "generation " << g;
      EXPECT_EQ(jobs.size() - extracts, (s - planned) / n) << "generation " << g;
      EXPECT_LE(samples, s) << "generation " << g;
      EXPECT_GT(samples + n, s) << "generation " << g << ": offspring must fill the budget";
      std::vector<EvaluationResult> results;
      for (const Job& j : jobs) results.push_back(worker->evaluate(j));
      a.tell(results);
      ASSERT_FALSE(a.generation_open());
      EXPECT_EQ(a.evaluations() - before, samples);
      EXPECT_EQ(a.last_metrics().extracted, extracts);
      extract_counts.insert(extracts);
      most = std::max(most, extracts);
    }
    EXPECT_GT(most, 0u) << "N = " << n;
    EXPECT_GE(extract_counts.size(), 5u) << "N = " << n << ": the number of extracts should vary";
    EXPECT_GT(a.container().pending().size() + challenged_ids(a.container()).size(), 0u);
  }
}

// ---------- checkpoint mid-run ----------

std::string read(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

struct Waiting {
  std::uint64_t id;
  std::uint64_t required;
  std::uint64_t received;
  bool operator==(const Waiting& o) const { return id == o.id && required == o.required && received == o.received; }
};

std::vector<Waiting> buffer_of(const GridContainer& g) {
  std::vector<Waiting> out;
  for (const auto& p : g.pending()) out.push_back({p->id, p->required_samples, p->samples.total_received()});
  return out;
}

class AdaptMeCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("eqd_adapt_ckpt_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  Experiment experiment(std::uint64_t generations, const std::string& name) const {
    return compose_experiment(
        {"arm_descriptor_noise",
         "adapt_me_parallel",
         "",
         {"run.seed=5", "run.generations=" + std::to_string(generations), "run.output=" + (dir_ / name).string()}});
  }
  fs::path dir_;
};

TEST_F(AdaptMeCheckpoint, BufferAndChallengedFlagsSurviveAndTheResumedRunEqualsTheUninterruptedOne) {
  const std::uint64_t total = 30;
  const std::uint64_t cut = 12;
  const Experiment full = experiment(total, "full");
  ExtractQD a(full.algorithm, full.task->spec(), full.run.seed);
  Evaluator ea(full.task, 2);
  const RunOutput full_out = run_in_process(full, a, ea);
  write_outputs(full.run.output, full, a, full_out);

  Experiment half = experiment(cut, "half");
  half.run.checkpoint_every = cut;
  ExtractQD b(half.algorithm, half.task->spec(), half.run.seed);
  Evaluator eb(half.task, 1);
  run_in_process(half, b, eb);
  ASSERT_TRUE(fs::exists(checkpoint_path(half)));
  // The checkpoint is only a meaningful test if there is something in flight.
  ASSERT_GT(b.container().pending().size(), 0u);
  ASSERT_GT(challenged_ids(b.container()).size(), 0u);

  Experiment rest = experiment(total, "rest");
  rest.run.resume_from = checkpoint_path(half);
  ExtractQD c(rest.algorithm, rest.task->spec(), rest.run.seed);
  RunOutput resumed = resume_if_requested(rest, c);
  ASSERT_EQ(c.generation(), cut);
  ASSERT_EQ(buffer_of(c.container()), buffer_of(b.container()));
  EXPECT_EQ(challenged_ids(c.container()), challenged_ids(b.container()));
  for (std::size_t k = 0; k < b.container().pending().size(); ++k) {
    const Individual& x = *b.container().pending()[k];
    const Individual& y = *c.container().pending()[k];
    EXPECT_EQ(x.genotype, y.genotype);
    EXPECT_EQ(x.estimates.fitness, y.estimates.fitness);
    EXPECT_EQ(x.estimates.descriptor, y.estimates.descriptor);
  }
  Evaluator ec(rest.task, 2);
  const RunOutput rest_out = run_in_process(rest, c, ec, {}, std::move(resumed));
  write_outputs(rest.run.output, rest, c, rest_out);

  EXPECT_EQ(c.evaluations(), a.evaluations());
  EXPECT_EQ(c.next_job_id(), a.next_job_id());
  EXPECT_EQ(read(full.run.output + "/archive.csv"), read(rest.run.output + "/archive.csv"));
  EXPECT_EQ(buffer_of(c.container()), buffer_of(a.container()));
  EXPECT_EQ(challenged_ids(c.container()), challenged_ids(a.container()));
  EXPECT_DOUBLE_EQ(rest_out.corrected.qd_score, full_out.corrected.qd_score);
  ASSERT_EQ(rest_out.history.size(), total);
  for (std::size_t g = 0; g < total; ++g) {
    EXPECT_EQ(rest_out.history[g].extracted, full_out.history[g].extracted) << g;
    EXPECT_EQ(rest_out.history[g].offspring, full_out.history[g].offspring) << g;
    EXPECT_DOUBLE_EQ(rest_out.history[g].illusory_qd_score, full_out.history[g].illusory_qd_score) << g;
  }
}

}  // namespace
}  // namespace eqd
