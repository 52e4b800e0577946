// The sequential Adapt-ME (extraction adaptive_sequential, preset adapt_me): its rules on
// hand-built cells, driven round by round with scripted samples, then through ExtractQD on the arm.
#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <sstream>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/runner/checkpoint.hpp"
#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/grid.hpp"
#include "extract_qd/core/sequential_adaptive.hpp"
#include "extract_qd/runner/experiment.hpp"

namespace eqd {
namespace {

namespace fs = std::filesystem;
using Ids = std::vector<std::uint64_t>;

// Cell c of the 4-cell grid over [0, 1].
double in_cell(std::size_t c) { return (static_cast<double>(c) + 0.5) / 4.0; }

std::unique_ptr<Individual> who(std::uint64_t id, double fitness, std::size_t samples, double descriptor,
                                std::size_t capacity = 50) {
  auto p = std::make_unique<Individual>(id, Vector::Constant(2, static_cast<double>(id)), 1, capacity, kNoParent, 0);
  for (std::size_t s = 0; s < samples; ++s) p->samples.add(fitness, &descriptor);
  p->recompute_estimates(FitnessEstimator::kMean);
  return p;
}

Ids ids(const std::vector<std::unique_ptr<Individual>>& v) {
  Ids out;
  for (const auto& p : v) out.push_back(p->id);
  return out;
}

// A sample script: each individual (by id) gets its next (fitness, descriptor) in turn; the last
// one repeats.
struct Script {
  std::map<std::uint64_t, std::deque<std::pair<double, double>>> next;
  void sample(Individual& x) {
    auto& q = next.at(x.id);
    const auto [f, d] = q.front();
    if (q.size() > 1) q.pop_front();
    x.samples.add(f, &d);
    x.recompute_estimates(FitnessEstimator::kMean);
  }
};

struct Round {
  Ids who;
  std::vector<bool> first;
};

// Drives one generation and records every round.
std::vector<Round> run_generation(SequentialAdaptiveSampling& engine, GridContainer& g, Script& script,
                                  std::vector<std::unique_ptr<Individual>> candidates, std::uint64_t budget) {
  Rng rng(0);
  engine.begin_generation(std::move(candidates), budget);
  std::vector<Round> rounds;
  for (auto requests = engine.next_round(g, rng); !requests.empty(); requests = engine.next_round(g, rng)) {
    Round r;
    for (const SampleRequest& q : requests) {
      r.who.push_back(q.who->id);
      r.first.push_back(q.first_evaluation);
      for (std::uint32_t s = 0; s < q.samples; ++s) script.sample(*q.who);
    }
    rounds.push_back(r);
    engine.round_done(g, rng);
  }
  return rounds;
}

GridContainer grid(std::size_t depth) {
  return GridContainer(GridGeometry({Vector::Zero(1), Vector::Ones(1)}, {4}), depth,
                       std::make_shared<FitnessRankOrdering>());
}

// Cell 0 of depth 2 holds A = 1 (2.0, 3 samples) over B = 2 (1.0, 2 samples).
GridContainer two_elites() {
  GridContainer g = grid(2);
  Rng rng(0);
  std::vector<std::unique_ptr<Individual>> v;
  v.push_back(who(1, 2.0, 3, in_cell(0)));
  v.push_back(who(2, 1.0, 2, in_cell(0)));
  g.insert(std::move(v), rng);
  return g;
}

std::vector<std::unique_ptr<Individual>> one(std::unique_ptr<Individual> x) {
  std::vector<std::unique_ptr<Individual>> v;
  v.push_back(std::move(x));
  return v;
}

std::unique_ptr<Individual> fresh(std::uint64_t id) { return who(id, 0.0, 0, 0.0); }

SequentialAdaptiveSampling engine(SequentialAdaptiveOptions o = {}) { return SequentialAdaptiveSampling(o, 4); }

TEST(SequentialAdaptMe, ACandidateNoBetterThanTheLastEliteGetsTheCellResampledAndIsDropped) {
  GridContainer g = two_elites();
  auto e = engine();
  Script script;
  script.next[9] = {{0.5, in_cell(0)}};
  script.next[1] = {{2.0, in_cell(0)}};
  script.next[2] = {{1.0, in_cell(0)}};
  const auto rounds = run_generation(e, g, script, one(fresh(9)), 100);
  ASSERT_EQ(rounds.size(), 2u);
  EXPECT_EQ(rounds[0].who, Ids({9}));
  EXPECT_TRUE(rounds[0].first[0]);
  EXPECT_EQ(rounds[1].who, Ids({1, 2})) << "every elite of the cell, in rank order, one sample each";
  EXPECT_EQ(ids(g.cells()[0]), Ids({1, 2}));
  EXPECT_EQ(g.cells()[0][0]->samples.total_received(), 4u);
  EXPECT_EQ(g.cells()[0][1]->samples.total_received(), 3u);
  EXPECT_EQ(e.spent(), 3u);
  EXPECT_EQ(e.first_evaluations(), 1u);
  EXPECT_EQ(e.resamples(), 2u);
  EXPECT_EQ(e.carried(), 0u);
}

TEST(SequentialAdaptMe, ABetterCandidateIsSampledUntilItHasTheLastEliteSampleCountThenEnters) {
  GridContainer g = two_elites();
  auto e = engine();
  Script script;
  script.next[9] = {{1.5, in_cell(0)}};
  const auto rounds = run_generation(e, g, script, one(fresh(9)), 100);
  ASSERT_EQ(rounds.size(), 2u) << "B has 2 samples: the candidate needs one more";
  EXPECT_EQ(rounds[1].who, Ids({9}));
  EXPECT_FALSE(rounds[1].first[0]);
  EXPECT_EQ(ids(g.cells()[0]), Ids({1, 9})) << "B, the last elite, leaves";
}

TEST(SequentialAdaptMe, ACandidateThatProvesWorseOnItsNextSampleGetsTheCellResampled) {
  GridContainer g = two_elites();
  auto e = engine();
  Script script;
  script.next[9] = {{1.5, in_cell(0)}, {-0.5, in_cell(0)}};  // mean 1.5 then 0.5
  script.next[1] = {{2.0, in_cell(0)}};
  script.next[2] = {{1.0, in_cell(0)}};
  const auto rounds = run_generation(e, g, script, one(fresh(9)), 100);
  ASSERT_EQ(rounds.size(), 3u);
  EXPECT_EQ(rounds[1].who, Ids({9}));
  EXPECT_EQ(rounds[2].who, Ids({1, 2}));
  EXPECT_EQ(ids(g.cells()[0]), Ids({1, 2}));
}

TEST(SequentialAdaptMe, AfterTheResamplingACandidateThatNowBeatsTheLastEliteGoesOn) {
  GridContainer g = two_elites();
  auto e = engine();
  Script script;
  script.next[9] = {{0.9, in_cell(0)}};
  script.next[1] = {{2.0, in_cell(0)}};
  script.next[2] = {{-2.0, in_cell(0)}};  // B falls to (1 + 1 - 2) / 3 = 0
  const auto rounds = run_generation(e, g, script, one(fresh(9)), 100);
  // Round 2 re-samples the cell; B (3 samples now) is still the last elite, the candidate (0.9)
  // beats it on fewer samples: two more samples, and no second re-sampling of the cell.
  ASSERT_EQ(rounds.size(), 4u);
  EXPECT_EQ(rounds[1].who, Ids({1, 2}));
  EXPECT_EQ(rounds[2].who, Ids({9}));
  EXPECT_EQ(rounds[3].who, Ids({9}));
  EXPECT_EQ(ids(g.cells()[0]), Ids({1, 9}));
  EXPECT_EQ(g.cells()[0][1]->samples.total_received(), 3u);
}

TEST(SequentialAdaptMe, ElitesThatDriftAreConsideredInTheirNewCellBeforeTheCandidate) {
  GridContainer g = two_elites();
  Rng rng(0);
  g.insert(one(who(5, 3.0, 1, in_cell(1))), rng);  // cell 1: one elite, room for one more
  auto e = engine();
  Script script;
  script.next[9] = {{0.5, in_cell(0)}};
  script.next[1] = {{2.0, in_cell(0)}};
  // B's new descriptor sample moves its mean from cell 0 (0.125) to cell 1: (2 x 0.125 + 0.95) / 3 = 0.4.
  script.next[2] = {{1.0, 0.95}};
  const auto rounds = run_generation(e, g, script, one(fresh(9)), 100);
  ASSERT_EQ(rounds.size(), 2u);
  EXPECT_EQ(ids(g.cells()[1]), Ids({5, 2})) << "B drifted into cell 1, which had room";
  EXPECT_EQ(ids(g.cells()[0]), Ids({1, 9})) << "its emptied slot then takes the candidate";
}

TEST(SequentialAdaptMe, WorkTheBudgetCannotFinishCarriesOverUnchanged) {
  GridContainer g = two_elites();
  auto e = engine();
  Script script;
  script.next[9] = {{1.5, in_cell(0)}};
  script.next[10] = {{5.0, in_cell(3)}};
  std::vector<std::unique_ptr<Individual>> c;
  c.push_back(fresh(9));
  c.push_back(fresh(10));
  // One sample: candidate 9's first evaluation; it then needs one more, which the budget lacks.
  auto rounds = run_generation(e, g, script, std::move(c), 1);
  ASSERT_EQ(rounds.size(), 1u);
  EXPECT_EQ(e.carried(), 1u);
  EXPECT_EQ(e.spent(), 1u);
  EXPECT_TRUE(g.cells()[3].empty()) << "candidate 10 was never reached and is dropped";
  // The next generation first finishes candidate 9's consideration, then takes its own.
  std::vector<std::unique_ptr<Individual>> next;
  next.push_back(fresh(11));
  script.next[11] = {{7.0, in_cell(2)}};
  rounds = run_generation(e, g, script, std::move(next), 10);
  ASSERT_EQ(rounds.size(), 2u);
  EXPECT_EQ(rounds[0].who, Ids({9}));
  EXPECT_FALSE(rounds[0].first[0]);
  EXPECT_EQ(rounds[1].who, Ids({11}));
  EXPECT_EQ(ids(g.cells()[0]), Ids({1, 9}));
  EXPECT_EQ(ids(g.cells()[2]), Ids({11}));
  EXPECT_EQ(e.carried(), 0u);
}

TEST(SequentialAdaptMe, AuthorsEmptiedSlotsActAsFullSlotsWhenAsked) {
  for (const bool authors : {false, true}) {
    GridContainer g = two_elites();
    SequentialAdaptiveOptions o;
    o.emptied_slots_count_as_full = authors;
    o.buffer_capacity = 5;
    auto e = engine(o);
    Script script;
    script.next[9] = {{0.5, in_cell(0)}};
    script.next[1] = {{2.0, in_cell(0)}};
    script.next[2] = {{1.0, 0.95}};  // drifts to cell 1
    script.next[10] = {{0.1, in_cell(0)}};
    std::vector<std::unique_ptr<Individual>> c;
    c.push_back(fresh(9));
    c.push_back(fresh(10));
    run_generation(e, g, script, std::move(c), 100);
    if (!authors) {
      // The paper: the emptied slot is room, so candidate 9 takes it at once; 10 then meets 9.
      EXPECT_EQ(e.phantom_slots(0), 0u);
      ASSERT_EQ(ids(g.cells()[0]), Ids({1, 9}));
      EXPECT_EQ(g.cells()[0][1]->samples.total_received(), 2u);
    } else {
      // The authors' code: the emptied slot reads as a full slot of -inf with a full buffer, so
      // 9 is sampled up to the buffer size (5) before it takes it; 10 (0.1) then meets 9 (0.5)
      // and gets the cell re-sampled, which gives 9 its sixth sample.
      EXPECT_EQ(e.phantom_slots(0), 0u);
      ASSERT_EQ(ids(g.cells()[0]), Ids({1, 9}));
      EXPECT_EQ(g.cells()[0][1]->samples.total_received(), 5u + 1u);
      EXPECT_EQ(e.spent(), 1u + 2u + 4u + 1u + 2u);
    }
  }
}

TEST(SequentialAdaptMe, AnEliteWithAFullBufferIsResampledUnlessTheAuthorsRuleIsAsked) {
  for (const bool resample_full : {true, false}) {
    GridContainer g = grid(1);
    Rng rng(0);
    g.insert(one(who(1, 2.0, 5, in_cell(0), 5)), rng);  // a full buffer of 5
    SequentialAdaptiveOptions o;
    o.buffer_capacity = 5;
    o.resample_full_elites = resample_full;
    auto e = engine(o);
    Script script;
    script.next[9] = {{0.5, in_cell(0)}};
    script.next[1] = {{2.0, in_cell(0)}};
    const auto rounds = run_generation(e, g, script, one(fresh(9)), 100);
    EXPECT_EQ(rounds.size(), resample_full ? 2u : 1u);
    EXPECT_EQ(g.cells()[0][0]->samples.total_received(), resample_full ? 6u : 5u);
  }
}

// ---------- through ExtractQD ----------

Experiment arm(const std::string& task, const std::string& preset, std::vector<std::string> overrides) {
  overrides.push_back("run.seed=7");
  return compose_experiment({task, preset, "", overrides});
}

TEST(SequentialAdaptMeRun, RoundsSpendAtMostTheBudgetAndTheArchiveIgnoresThreadCounts) {
  const Experiment e = arm("arm_descriptor_noise", "adapt_me", {"run.generations=12", "algorithm.sampling_size=256"});
  ASSERT_EQ(e.algorithm.extraction.type, "adaptive_sequential");
  std::string first_archive;
  for (const std::size_t threads : {1u, 2u}) {
    ExtractQD a(e.algorithm, e.task->spec(), e.run.seed);
    Evaluator ev(e.task, threads);
    std::uint64_t rounds = 0;
    std::uint64_t before = 0;
    for (int g = 0; g < 12; ++g) {
      std::uint64_t generation_rounds = 0;
      do {
        a.tell(ev.evaluate(a.ask()));
        ASSERT_FALSE(a.awaiting_results());
        ++generation_rounds;
      } while (a.generation_open());
      rounds += generation_rounds;
      const std::uint64_t spent = a.evaluations() - before;
      before = a.evaluations();
      EXPECT_LE(spent, 256u) << "generation " << g;
      EXPECT_GT(spent, 256u - 8u) << "generation " << g << ": the budget should be nearly spent";
      EXPECT_EQ(a.last_metrics().extracted + a.last_metrics().offspring, spent);
      EXPECT_GT(generation_rounds, 1u);
    }
    EXPECT_GT(rounds, 12u * 10u);
    std::ostringstream archive;
    for (const auto& cell : a.container().cells())
      for (const auto& m : cell)
        archive << m->id << ' ' << m->estimates.fitness << ' ' << m->samples.total_received() << '\n';
    if (threads == 1)
      first_archive = archive.str();
    else
      EXPECT_EQ(archive.str(), first_archive);
  }
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(SequentialAdaptMeRun, AResumedRunWithCarriedWorkEqualsTheUninterruptedOne) {
  const fs::path dir = fs::temp_directory_path() / ("eqd_seq_ckpt_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const auto experiment = [&](std::uint64_t generations, const std::string& name) {
    return arm("arm_descriptor_noise", "adapt_me",
               {"run.generations=" + std::to_string(generations), "algorithm.sampling_size=128",
                "run.output=" + (dir / name).string()});
  };
  const Experiment full = experiment(20, "full");
  ExtractQD a(full.algorithm, full.task->spec(), full.run.seed);
  Evaluator ea(full.task, 1);
  const RunOutput full_out = run_in_process(full, a, ea);
  write_outputs(full.run.output, full, a, full_out);

  // Cut where work is carried over into the next generation (the test means nothing otherwise).
  std::uint64_t cut = 0;
  for (std::uint64_t k = 3; k < 18 && cut == 0; ++k) {
    Experiment half = experiment(k, "half" + std::to_string(k));
    half.run.checkpoint_every = k;
    ExtractQD b(half.algorithm, half.task->spec(), half.run.seed);
    Evaluator eb(half.task, 1);
    run_in_process(half, b, eb);
    ASSERT_NE(b.sequential(), nullptr);
    if (b.sequential()->carried() > 0) cut = k;
  }
  ASSERT_GT(cut, 0u);
  Experiment rest = experiment(20, "rest");
  rest.run.resume_from = checkpoint_path(experiment(cut, "half" + std::to_string(cut)));
  ExtractQD c(rest.algorithm, rest.task->spec(), rest.run.seed);
  RunOutput resumed = resume_if_requested(rest, c);
  Evaluator ec(rest.task, 2);
  const RunOutput rest_out = run_in_process(rest, c, ec, {}, std::move(resumed));
  write_outputs(rest.run.output, rest, c, rest_out);
  EXPECT_EQ(c.evaluations(), a.evaluations());
  EXPECT_EQ(c.next_job_id(), a.next_job_id());
  EXPECT_EQ(slurp(full.run.output + "/archive.csv"), slurp(rest.run.output + "/archive.csv"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace eqd
