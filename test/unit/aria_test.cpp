// ARIA: perturbation sampling and the natural-evolution-strategy variation.
#include <gtest/gtest.h>

#include <cmath>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/arm.hpp"

namespace eqd {
namespace {

TEST(Perturbation, DirectionsAreReproducibleStandardNormals) {
  EXPECT_EQ(perturbation_direction(8, 42, 3), perturbation_direction(8, 42, 3));
  EXPECT_NE(perturbation_direction(8, 42, 3), perturbation_direction(8, 42, 4));
  EXPECT_NE(perturbation_direction(8, 42, 3), perturbation_direction(8, 43, 3));
  double sum = 0.0, squares = 0.0;
  const int n = 4096;
  for (int s = 0; s < n; ++s) {
    const Vector d = perturbation_direction(8, 5, static_cast<std::uint32_t>(s));
    sum += d.sum();
    squares += d.squaredNorm();
  }
  const double count = 8.0 * n;
  EXPECT_NEAR(sum / count, 0.0, 0.03);
  EXPECT_NEAR(std::sqrt(squares / count), 1.0, 0.03);
}

TEST(Perturbation, AWorkerEvaluatesEachSampleOnItsOwnPerturbedGenotype) {
  ArmTask task(ArmConfig::defaults_for("arm_fitness_noise"));
  auto worker = task.make_worker();
  Job job;
  job.id = 9;
  job.genotype = Vector::Constant(8, 0.4);
  job.samples = 5;
  job.noise_seed = 1234;
  job.perturbation_sigma = 0.05;
  const EvaluationResult r = worker->evaluate(job);
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_EQ(r.fitness.size(), 5u);
  ASSERT_EQ(r.descriptors.size(), 10u);
  for (std::uint32_t s = 0; s < 5; ++s) {
    const Vector g = job.genotype + 0.05 * perturbation_direction(8, 1234, s);
    const EvaluationResult one = worker->evaluate(9, g, 1, derive_seed(1234, s));
    EXPECT_EQ(r.fitness[s], one.fitness[0]) << s;
    EXPECT_EQ(r.descriptors[2 * s], one.descriptors[0]) << s;
    EXPECT_EQ(r.descriptors[2 * s + 1], one.descriptors[1]) << s;
  }
  // Without perturbation every sample is of the genotype itself: noise-free descriptors all equal.
  job.perturbation_sigma = 0.0;
  const EvaluationResult plain = worker->evaluate(job);
  for (std::uint32_t s = 1; s < 5; ++s) EXPECT_EQ(plain.descriptors[2 * s], plain.descriptors[0]);
  EXPECT_NE(r.descriptors[0], r.descriptors[2]);
}

// A parent whose samples were generated from its own perturbation directions by `score`.
template <typename Score>
std::unique_ptr<Individual> parent_with(std::size_t n, double sigma, Score score) {
  auto who = std::make_unique<Individual>(1, Vector::Constant(2, 0.5), 2, n, kNoParent, 0);
  who->perturbation_seed = 77;
  who->perturbation_sigma = sigma;
  for (std::size_t s = 0; s < n; ++s) {
    const Vector eps = perturbation_direction(2, 77, static_cast<std::uint32_t>(s));
    double fitness = 0.0;
    Vector d(2);
    score(eps, fitness, d);
    who->samples.add(fitness, d.data());
  }
  who->recompute_estimates(FitnessEstimator::kMedian);
  return who;
}

TEST(AriaNes, StepsUpTheFitnessGradientInsideTheCell) {
  GridContainer one_cell(GridGeometry({Vector::Zero(2), Vector::Ones(2)}, {1, 1}), 1,
                         std::make_shared<FitnessRankOrdering>());
  const AriaNesVariation nes(0.1, 0.01);
  const auto parent = parent_with(400, 0.1, [](const Vector& eps, double& f, Vector& d) {
    f = eps[0];  // fitness grows along gene 0 only
    d << 0.5, 0.5;
  });
  const Vector step = nes.step(*parent, one_cell, 0);
  EXPECT_GT(step[0], 0.0);
  EXPECT_GT(std::abs(step[0]), 5.0 * std::abs(step[1]));
  // The expected size: lr / (n sigma) * sum u_s eps_s0 ~ lr / sigma * E[u eps] ~ 0.1 * 0.28.
  EXPECT_NEAR(step[0], 0.01 / 0.1 * 0.28, 0.01);
}

TEST(AriaNes, SamplesOutsideTheTargetPullTowardsItAndRankBelowInsideOnes) {
  // Two cells along x: the target is cell 1 (x in [0.5, 1]); the descriptor's x follows gene 1.
  GridContainer two_cells(GridGeometry({Vector::Zero(2), Vector::Ones(2)}, {2, 1}), 1,
                          std::make_shared<FitnessRankOrdering>());
  const AriaNesVariation nes(0.1, 0.01);
  const auto parent = parent_with(400, 0.1, [](const Vector& eps, double& f, Vector& d) {
    f = -eps[0];                    // inside the target, fitness would pull gene 0 down...
    d << 0.25 + 0.2 * eps[1], 0.5;  // ...but few samples get there: closeness pulls gene 1 up
  });
  const Vector step = nes.step(*parent, two_cells, 1);
  EXPECT_GT(step[1], 0.0);
  EXPECT_GT(step[1], std::abs(step[0]));
  // Towards its own cell (0), the fitness gradient dominates: gene 0 goes down.
  const Vector own = nes.step(*parent, two_cells, 0);
  EXPECT_LT(own[0], 0.0);
}

TEST(AriaNes, ParentsWithoutTheirPerturbationSamplesGiveNoStep) {
  GridContainer one_cell(GridGeometry({Vector::Zero(2), Vector::Ones(2)}, {1, 1}), 1,
                         std::make_shared<FitnessRankOrdering>());
  const AriaNesVariation nes(0.1, 0.01);
  auto parent = parent_with(50, 0.1, [](const Vector& eps, double& f, Vector& d) {
    f = eps[0];
    d << 0.5, 0.5;
  });
  parent->perturbation_sigma = 0.0;  // unperturbed samples carry no direction
  EXPECT_EQ(nes.step(*parent, one_cell, 0), Vector::Zero(2));
  EXPECT_THROW(AriaNesVariation(0.0, 0.01), std::invalid_argument);
  EXPECT_THROW(AriaNesVariation(0.1, -1.0), std::invalid_argument);
}

TEST(AriaPreset, RefusesExtractionAndAShortBufferAndRunsDeterministically) {
  auto compose = [](std::vector<std::string> extra) {
    std::vector<std::string> o{"run.seed=3", "run.generations=6", "algorithm.sampling_size=2048",
                               "algorithm.samples=256", "algorithm.sample_buffer_size=256"};
    o.insert(o.end(), extra.begin(), extra.end());
    return compose_experiment({"arm_descriptor_noise", "aria", "", o});
  };
  for (const std::string& bad :
       {std::string("algorithm.extraction.type=whole_container"), std::string("algorithm.sample_buffer_size=100")}) {
    const Experiment e = compose({bad});
    try {
      ExtractQD a(e.algorithm, e.task->spec(), e.run.seed);
      FAIL() << bad << " was accepted";
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find(bad.substr(0, bad.find('=')).substr(10)), std::string::npos)
          << error.what();
    }
  }
  const Experiment e = compose({});
  EXPECT_EQ(e.algorithm.selection, "edge");
  auto run = [&](std::size_t threads) {
    auto a = std::make_unique<ExtractQD>(e.algorithm, e.task->spec(), e.run.seed);
    Evaluator ev(e.task, threads);
    const RunOutput out = run_in_process(e, *a, ev);
    return std::make_pair(std::move(a), out);
  };
  auto [a1, out1] = run(1);
  auto [a2, out2] = run(2);
  EXPECT_EQ(a1->evaluations(), 6u * 2048u);
  EXPECT_GT(out1.corrected.coverage, 0.0);
  for (std::size_t c = 0; c < a1->container().cells().size(); ++c) {
    const Individual* x = a1->container().top(c);
    const Individual* y = a2->container().top(c);
    ASSERT_EQ(x == nullptr, y == nullptr) << c;
    if (!x) continue;
    EXPECT_EQ(x->genotype, y->genotype) << c;
    EXPECT_EQ(x->samples.total_received(), 256u);
    EXPECT_EQ(x->perturbation_sigma, 0.02);
  }
  EXPECT_EQ(out1.corrected.qd_score, out2.corrected.qd_score);
}

}  // namespace
}  // namespace eqd
