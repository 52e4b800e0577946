// Runner: Evaluator, determinism, metrics, corrected archive, outputs.
#include <gtest/gtest.h>

#include "test_support.hpp"
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/runner/thread_pool.hpp"
#include "extract_qd/tasks/arm.hpp"

namespace eqd {
namespace {

namespace fs = std::filesystem;

using test::vec;

Experiment experiment(const std::string& algorithm, std::uint64_t seed, std::uint64_t generations,
                      std::vector<std::string> extra = {}) {
  std::vector<std::string> o{"run.seed=" + std::to_string(seed), "run.generations=" + std::to_string(generations)};
  o.insert(o.end(), extra.begin(), extra.end());
  return compose_experiment({"arm_fitness_noise", algorithm, "", o});
}

struct Trial {
  std::unique_ptr<ExtractQD> algorithm;
  RunOutput output;
};
Trial run(const Experiment& e, std::size_t threads) {
  Trial r;
  r.algorithm = std::make_unique<ExtractQD>(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator evaluator(e.task, threads);
  r.output = run_in_process(e, *r.algorithm, evaluator);
  return r;
}

// Every cell, every rank: id, genotype, samples and estimates bit for bit.
::testing::AssertionResult same_archive(const GridContainer& a, const GridContainer& b) {
  if (a.size() != b.size()) return ::testing::AssertionFailure() << "sizes " << a.size() << " vs " << b.size();
  for (std::size_t c = 0; c < a.cells().size(); ++c) {
    const auto& x = a.cells()[c];
    const auto& y = b.cells()[c];
    if (x.size() != y.size()) return ::testing::AssertionFailure() << "cell " << c << " depth differs";
    for (std::size_t r = 0; r < x.size(); ++r) {
      const Individual& p = *x[r];
      const Individual& q = *y[r];
      const bool same =
          p.id == q.id && p.genotype == q.genotype && p.parent_id == q.parent_id &&
          p.birth_generation == q.birth_generation && p.samples.total_received() == q.samples.total_received() &&
          p.samples.fitness_values() == q.samples.fitness_values() && p.estimates.fitness == q.estimates.fitness &&
          p.estimates.fitness_mean == q.estimates.fitness_mean && p.estimates.descriptor == q.estimates.descriptor &&
          p.estimates.descriptor_spread == q.estimates.descriptor_spread;
      if (!same) return ::testing::AssertionFailure() << "cell " << c << " rank " << r << " differs";
    }
  }
  return ::testing::AssertionSuccess();
}

// ---------- thread pool and evaluator ----------

TEST(ThreadPool, VisitsEveryIndexOnceAndRethrows) {
  ThreadPool pool(3);
  EXPECT_EQ(pool.size(), 3u);
  for (std::size_t n : {0u, 1u, 7u, 1000u}) {
    std::vector<std::atomic<int>> hits(n);
    pool.parallel_for(n, [&](std::size_t i, std::size_t slot) {
      ASSERT_LT(slot, 3u);
      ++hits[i];
    });
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(hits[i].load(), 1) << i;
  }
  EXPECT_THROW(pool.parallel_for(100,
                                 [](std::size_t i, std::size_t) {
                                   if (i == 42) throw std::runtime_error("boom");
                                 }),
               std::runtime_error);
  // Still usable afterwards.
  std::atomic<int> sum{0};
  pool.parallel_for(10, [&](std::size_t i, std::size_t) { sum += static_cast<int>(i); });
  EXPECT_EQ(sum.load(), 45);
  EXPECT_EQ(resolve_thread_count(5), 5u);
  EXPECT_GE(resolve_thread_count(0), 1u);
}

TEST(Evaluator, ResultsAlignWithJobsWhateverTheThreadCount) {
  const auto task = std::make_shared<ArmTask>(ArmConfig::defaults_for("arm_fitness_noise"));
  std::vector<Job> jobs;
  Rng rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::uint64_t i = 0; i < 300; ++i) {
    Job j;
    j.id = 1000 + i;
    j.genotype = Vector::NullaryExpr(8, [&](Eigen::Index) { return u(rng); });
    j.samples = 1 + i % 3;
    j.noise_seed = derive_seed(17, j.id);
    jobs.push_back(j);
  }
  Evaluator one(task, 1);
  Evaluator two(task, 2);
  EXPECT_EQ(one.threads(), 1u);
  EXPECT_EQ(two.threads(), 2u);
  const auto a = one.evaluate(jobs);
  const auto b = two.evaluate(jobs);
  auto worker = task->make_worker();
  ASSERT_EQ(a.size(), jobs.size());
  ASSERT_EQ(b.size(), jobs.size());
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const EvaluationResult ref = worker->evaluate(jobs[i]);
    EXPECT_EQ(a[i].job_id, jobs[i].id);
    EXPECT_EQ(b[i].job_id, jobs[i].id);
    EXPECT_EQ(a[i].fitness, ref.fitness);
    EXPECT_EQ(b[i].fitness, ref.fitness);
    EXPECT_EQ(b[i].descriptors, ref.descriptors);
  }
}

class ThrowingTask final : public Task {
 public:
  ThrowingTask() {
    spec_.name = "throwing";
    spec_.genotype = {Vector::Zero(1), Vector::Ones(1)};
    spec_.descriptor = {Vector::Zero(1), Vector::Ones(1)};
    spec_.cells_per_dimension = {2};
  }
  const TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<TaskWorker> make_worker() const override {
    struct W final : TaskWorker {
      EvaluationResult evaluate(std::uint64_t, const Vector&, std::uint32_t, std::uint64_t) override {
        throw std::runtime_error("segfault in the simulator");
      }
    };
    return std::make_unique<W>();
  }

 private:
  TaskSpec spec_;
};

TEST(Evaluator, AThrowingWorkerBecomesAFailedResult) {
  Evaluator e(std::make_shared<ThrowingTask>(), 2);
  Job j;
  j.id = 5;
  j.genotype = vec({0.5});
  const auto r = e.evaluate({j, j});
  ASSERT_EQ(r.size(), 2u);
  EXPECT_FALSE(r[0].ok);
  EXPECT_EQ(r[0].job_id, 5u);
  EXPECT_NE(r[0].error.find("segfault in the simulator"), std::string::npos);
  double f = 0.0;
  Vector d;
  EXPECT_THROW(ThrowingTask().ground_truth(j.genotype, f, d), std::logic_error);
}

// ---------- determinism ----------

TEST(Determinism, SameSeedSameArchiveDifferentSeedDifferentArchive) {
  const Trial a = run(experiment("eme", 11, 15), 1);
  const Trial b = run(experiment("eme", 11, 15), 1);
  const Trial c = run(experiment("eme", 12, 15), 1);
  EXPECT_GT(a.algorithm->container().size(), 100u);
  EXPECT_TRUE(same_archive(a.algorithm->container(), b.algorithm->container()));
  EXPECT_FALSE(same_archive(a.algorithm->container(), c.algorithm->container()));
  EXPECT_EQ(a.output.corrected.qd_score, b.output.corrected.qd_score);
  EXPECT_NE(a.output.corrected.qd_score, c.output.corrected.qd_score);
  ASSERT_EQ(a.output.history.size(), 15u);
  for (std::size_t g = 0; g < 15; ++g) {
    EXPECT_EQ(a.output.history[g].generation, g);
    EXPECT_EQ(a.output.history[g].illusory_qd_score, b.output.history[g].illusory_qd_score);
  }
  // 768 samples in generation 0, then 1024 per generation once 256 elites can be extracted.
  EXPECT_EQ(a.output.history[0].evaluations, 1024u);  // generation 0: 512 random genotypes x 2 samples
  EXPECT_EQ(a.output.history[14].evaluations - a.output.history[13].evaluations, 1024u);
}

TEST(Determinism, OneAndTwoThreadsGiveTheSameArchive) {
  for (const std::string algorithm : {"eme", "as"}) {
    SCOPED_TRACE(algorithm);
    const Trial one = run(experiment(algorithm, 3, 30), 1);
    const Trial two = run(experiment(algorithm, 3, 30), 2);
    EXPECT_TRUE(same_archive(one.algorithm->container(), two.algorithm->container()));
    EXPECT_EQ(one.algorithm->evaluations(), two.algorithm->evaluations());
    EXPECT_EQ(one.output.corrected.qd_score, two.output.corrected.qd_score);
    EXPECT_EQ(one.output.rejected_results, 0u);
  }
}

// ---------- metrics and corrected archive ----------

std::unique_ptr<Individual> elite(std::uint64_t id, double fitness, double d0, double d1, int samples) {
  auto p = std::make_unique<Individual>(id, vec({0.1 * id, 0.2}), 2, 50, kNoParent, 0);
  const double d[2] = {d0, d1};
  for (int s = 0; s < samples; ++s) p->samples.add(fitness, d);
  p->recompute_estimates(FitnessEstimator::kMedian);
  return p;
}

TEST(Metrics, IllusoryMetricsOfAHandMadeGrid) {
  GridContainer g(GridGeometry({Vector::Zero(2), Vector::Ones(2)}, {2, 2}), 2, std::make_shared<FitnessRankOrdering>());
  Rng rng(0);
  std::vector<std::unique_ptr<Individual>> v;
  v.push_back(elite(1, -0.2, 0.1, 0.1, 3));  // cell 0 top
  v.push_back(elite(2, -0.5, 0.2, 0.2, 9));  // cell 0 rank 1: not counted
  v.push_back(elite(3, -0.1, 0.9, 0.9, 5));  // cell 3 top
  g.insert(std::move(v), rng);
  const GenerationMetrics m = illusory_metrics(g, 1.2);
  EXPECT_DOUBLE_EQ(m.illusory_qd_score, (-0.2 + 1.2) + (-0.1 + 1.2));
  EXPECT_DOUBLE_EQ(m.coverage, 0.5);
  EXPECT_DOUBLE_EQ(m.max_fitness, -0.1);
  EXPECT_DOUBLE_EQ(m.average_samples, 4.0);
  EXPECT_DOUBLE_EQ(m.average_samples_received, 4.0);
  // Buffers of 50 keep the newest 50: the paper's Average Samples counts what they hold (the
  // authors' metric), the received figure counts everything.
  GridContainer capped(GridGeometry({Vector::Zero(2), Vector::Ones(2)}, {2, 2}), 1,
                       std::make_shared<FitnessRankOrdering>());
  std::vector<std::unique_ptr<Individual>> w;
  w.push_back(elite(4, 0.0, 0.1, 0.1, 80));
  w.push_back(elite(5, 0.0, 0.9, 0.9, 10));
  capped.insert(std::move(w), rng);
  const GenerationMetrics c = illusory_metrics(capped, 0.0);
  EXPECT_DOUBLE_EQ(c.average_samples, (50.0 + 10.0) / 2.0);
  EXPECT_DOUBLE_EQ(c.average_samples_received, (80.0 + 10.0) / 2.0);
  const GridContainer empty(GridGeometry({Vector::Zero(2), Vector::Ones(2)}, {2, 2}), 1,
                            std::make_shared<FitnessRankOrdering>());
  EXPECT_TRUE(std::isnan(illusory_metrics(empty, 1.0).max_fitness));
  EXPECT_DOUBLE_EQ(illusory_metrics(empty, 1.0).illusory_qd_score, 0.0);
}

TEST(CorrectedArchive, KeepsTheBestEntryPerCellAtDepthOne) {
  const GridGeometry geometry({Vector::Zero(2), Vector::Ones(2)}, {2, 2});
  const auto a = elite(1, 0.9, 0.1, 0.1, 1);  // illusory estimates are irrelevant here
  const auto b = elite(2, 0.9, 0.1, 0.1, 1);
  const auto c = elite(3, 0.9, 0.1, 0.1, 1);
  const auto d = elite(4, 0.9, 0.1, 0.1, 1);
  const auto e = elite(5, 0.9, 0.1, 0.1, 1);
  std::vector<CorrectedEntry> entries;
  auto entry = [&](const std::unique_ptr<Individual>& who, double fitness, const Vector& descriptor) {
    CorrectedEntry x;
    x.id = who->id;
    x.genotype = who->genotype;
    x.illusory_fitness = who->estimates.fitness;
    x.illusory_descriptor = who->estimates.descriptor;
    x.samples = who->samples.total_received();
    x.fitness = fitness;
    x.descriptor = descriptor;
    entries.push_back(x);
  };
  entry(a, -0.30, vec({0.2, 0.2}));         // cell 0
  entry(b, -0.10, vec({0.3, 0.4}));         // cell 0, better: kept
  entry(c, -0.40, vec({0.7, 0.2}));         // cell 2
  entry(d, -0.40, vec({0.8, 0.1}));         // cell 2, tie: the first is kept
  entry(e, std::nan(""), vec({0.9, 0.9}));  // non-finite: ignored
  const CorrectedArchive out = build_corrected_archive(entries, geometry, 1.2);
  ASSERT_EQ(out.elites.size(), 2u);
  EXPECT_EQ(out.elites[0].cell, 0u);
  EXPECT_EQ(out.elites[0].id, 2u);
  EXPECT_DOUBLE_EQ(out.elites[0].fitness, -0.10);
  EXPECT_DOUBLE_EQ(out.elites[0].illusory_fitness, 0.9);
  EXPECT_EQ(out.elites[0].samples, 1u);
  EXPECT_EQ(out.elites[0].genotype, b->genotype);
  EXPECT_EQ(out.elites[1].cell, 2u);
  EXPECT_EQ(out.elites[1].id, 3u);
  EXPECT_DOUBLE_EQ(out.qd_score, (-0.10 + 1.2) + (-0.40 + 1.2));
  EXPECT_DOUBLE_EQ(out.coverage, 0.5);
  EXPECT_DOUBLE_EQ(out.max_fitness, -0.10);
  EXPECT_TRUE(std::isnan(build_corrected_archive({}, geometry, 1.0).max_fitness));
}

TEST(CorrectedArchive, MedianEstimate) {
  double f = 0.0;
  Vector d;
  median_estimate({3.0, 1.0, 2.0}, {0.0, 10.0, 5.0, 0.0, 1.0, 1.0}, 2, f, d);
  EXPECT_DOUBLE_EQ(f, 2.0);
  EXPECT_DOUBLE_EQ(d[0], 1.0);  // median of 0, 5, 1
  EXPECT_DOUBLE_EQ(d[1], 1.0);  // median of 10, 0, 1
  median_estimate({4.0, 1.0, 3.0, 2.0}, {0.0, 4.0, 8.0, 2.0}, 1, f, d);
  EXPECT_DOUBLE_EQ(f, 2.5);
  ASSERT_EQ(d.size(), 1);
  EXPECT_DOUBLE_EQ(d[0], 3.0);
}

TEST(CorrectedArchive, GroundTruthOfTheArmIsItsKinematics) {
  const Experiment ex = experiment("eme", 5, 20);
  const Trial r = run(ex, 2);
  const CorrectedArchive& ca = r.output.corrected;
  ASSERT_GT(ca.elites.size(), 50u);
  const GridGeometry& geometry = r.algorithm->container().geometry();
  double qd = 0.0;
  std::size_t previous_cell = 0;
  for (std::size_t i = 0; i < ca.elites.size(); ++i) {
    const CorrectedElite& e = ca.elites[i];
    double f = 0.0;
    Vector d;
    arm_kinematics(e.genotype, f, d);
    EXPECT_EQ(e.fitness, f);
    EXPECT_EQ(e.descriptor, d);
    EXPECT_EQ(e.cell, geometry.cell_of(d));
    if (i > 0) {
      EXPECT_GT(e.cell, previous_cell);  // ascending, one per cell
    }
    previous_cell = e.cell;
    qd += f + 1.2;
  }
  EXPECT_NEAR(ca.qd_score, qd, 1e-9);
  EXPECT_DOUBLE_EQ(ca.coverage, ca.elites.size() / 256.0);
  // The same when asked directly.
  const CorrectedArchive again = correct_archive(r.algorithm->container(), *ex.task, nullptr);
  EXPECT_EQ(again.qd_score, ca.qd_score);
}

// The arm without ground truth: the corrected archive comes from R re-evaluations.
class BlindArm final : public Task {
 public:
  BlindArm() : arm_(ArmConfig::defaults_for("arm_fitness_noise")) {}
  const TaskSpec& spec() const override { return arm_.spec(); }
  std::unique_ptr<TaskWorker> make_worker() const override { return arm_.make_worker(); }

 private:
  ArmTask arm_;
};

TEST(CorrectedArchive, ReevaluationMediansWithoutGroundTruth) {
  const Trial r = run(experiment("me", 2, 5), 1);
  const GridContainer& grid = r.algorithm->container();
  const BlindArm blind;
  const auto jobs = corrected_archive_jobs(grid, 201, 2);
  ASSERT_EQ(jobs.size(), grid.filled_cells());
  const std::uint64_t root = purpose_seed(2, SeedPurpose::kReevaluation);
  for (const Job& j : jobs) {
    EXPECT_EQ(j.samples, 201u);
    EXPECT_TRUE(j.reevaluation);
  }
  EXPECT_EQ(jobs[0].noise_seed, derive_seed(root, grid.top(grid.filled_cell_indices()[0])->id));
  Evaluator evaluator(std::make_shared<ArmTask>(ArmConfig::defaults_for("arm_fitness_noise")), 1);
  auto results = evaluator.evaluate(jobs);
  const CorrectedArchive median = correct_archive(grid, blind, &results);
  // Descriptors are noise-free on this task, so each elite keeps its cell; the median fitness of 201
  // samples with sigma 0.1 lies within ~0.03 of the truth.
  ASSERT_EQ(median.elites.size(), grid.filled_cells());
  for (const CorrectedElite& e : median.elites) {
    double f = 0.0;
    Vector d;
    arm_kinematics(e.genotype, f, d);
    EXPECT_NEAR(e.fitness, f, 0.04);
    EXPECT_EQ(e.descriptor, d);
  }
  // A failed re-evaluation drops its elite; missing results are an error.
  results[0].ok = false;
  EXPECT_EQ(correct_archive(grid, blind, &results).elites.size(), grid.filled_cells() - 1);
  results.pop_back();
  EXPECT_THROW(correct_archive(grid, blind, &results), std::invalid_argument);
  EXPECT_THROW(correct_archive(grid, blind, nullptr), std::logic_error);  // no ground truth to fall back on
}

// ---------- outputs ----------

std::vector<std::string> lines_of(const fs::path& p) {
  std::ifstream in(p);
  std::vector<std::string> out;
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(WriteOutputs, MetricsSummaryAndCorrectedArchive) {
  const fs::path dir = fs::temp_directory_path() / ("eqd_outputs_" + std::to_string(::getpid())) / "nested";
  const Experiment e = experiment("eme", 4, 6);
  const Trial r = run(e, 1);
  write_outputs(dir.string(), e, *r.algorithm, r.output);

  const auto metrics = lines_of(dir / "metrics.csv");
  ASSERT_EQ(metrics.size(), 7u);
  EXPECT_EQ(metrics[0].rfind("generation,evaluations,illusory_qd_score,coverage,max_fitness,average_samples,", 0), 0u)
      << metrics[0];
  EXPECT_NE(metrics[0].find("elapsed_s"), std::string::npos);
  for (std::size_t g = 0; g < 6; ++g) {
    std::stringstream row(metrics[g + 1]);
    std::string generation, evaluations;
    std::getline(row, generation, ',');
    std::getline(row, evaluations, ',');
    EXPECT_EQ(generation, std::to_string(g));
    EXPECT_EQ(evaluations, std::to_string(r.output.history[g].evaluations));
  }

  std::ifstream json_in(dir / "summary.json");
  const std::string json((std::istreambuf_iterator<char>(json_in)), std::istreambuf_iterator<char>());
  for (const char* key : {"algorithm", "task", "seed", "generations", "evaluations", "corrected_qd_score",
                          "corrected_coverage", "illusory_qd_score", "average_samples"})
    EXPECT_NE(json.find("\"" + std::string(key) + "\":"), std::string::npos) << key;
  EXPECT_NE(json.find("\"algorithm\": \"eme\""), std::string::npos);
  EXPECT_NE(json.find("\"task\": \"arm_fitness_noise\""), std::string::npos);
  EXPECT_NE(json.find("\"seed\": 4,"), std::string::npos);
  EXPECT_NE(json.find("\"generations\": 6,"), std::string::npos);
  EXPECT_NE(json.find("\"evaluations\": " + std::to_string(r.algorithm->evaluations()) + ","), std::string::npos);
  EXPECT_EQ(json.front(), '{');

  const auto archive = lines_of(dir / "corrected_archive.csv");
  ASSERT_EQ(archive.size(), r.output.corrected.elites.size() + 1);
  EXPECT_EQ(archive[0].rfind("cell,id,fitness,descriptor_0,descriptor_1,", 0), 0u) << archive[0];
  std::stringstream first(archive[1]);
  std::string cell, id;
  std::getline(first, cell, ',');
  std::getline(first, id, ',');
  EXPECT_EQ(cell, std::to_string(r.output.corrected.elites[0].cell));
  EXPECT_EQ(id, std::to_string(r.output.corrected.elites[0].id));
  fs::remove_all(dir.parent_path());
}

}  // namespace
}  // namespace eqd
