// Handing dropped members back for reuse: every ordering and the grid account for each member
// (kept, deferred or dropped, none lost), handing them back changes no decision, and a reset
// individual is the one the constructor builds. tell() hands back the sample buffers of the answers
// it replaces.
#include <gtest/gtest.h>

#include "orderings_support.hpp"

#include <algorithm>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/grid.hpp"
#include "extract_qd/core/individual.hpp"
#include "extract_qd/runner/experiment.hpp"

namespace eqd {
namespace {

struct Named {
  std::string name;
  std::shared_ptr<const DepthOrdering> ordering;
};

std::vector<Named> every_ordering() {
  return {{"fitness", std::make_shared<FitnessRankOrdering>()},
          {"reproducibility", std::make_shared<ReproducibilityRankOrdering>()},
          {"weighted", std::make_shared<WeightedOrdering>(1.0, 2.0)},
          {"low_spread", std::make_shared<LowSpreadOrdering>()},
          {"delta", std::make_shared<DeltaOrdering>(0.1, 0.05)},
          {"seniority", std::make_shared<SeniorityOrdering>()},
          {"seniority_random", std::make_shared<SeniorityOrdering>(SeniorityOrdering::Replacement::kRandom)},
          {"pareto_rank", std::make_shared<ParetoRankOrdering>()},
          {"pareto_front", std::make_shared<ParetoFrontOrdering>()},
          {"adaptive", std::make_shared<AdaptiveSamplingOrdering>()},
          {"sample_gated", std::make_shared<SampleGatedOrdering>(4)},
          {"sample_gated_descriptor", std::make_shared<SampleGatedOrdering>(4, true)}};
}

// A random member: fitness and spread on a coarse grid (so ties happen), 1 to 6 samples.
std::unique_ptr<Individual> random_member(std::uint64_t id, Rng& rng) {
  std::uniform_int_distribution<int> level(0, 5);
  std::uniform_int_distribution<std::size_t> samples(1, 6);
  auto p = who(id, 0.2 * level(rng), 0.0, samples(rng));
  p->estimates.descriptor_spread = 0.1 * level(rng);
  p->birth_generation = id / 3;
  return p;
}

Ids sorted_ids(std::initializer_list<const Members*> groups) {
  Ids out;
  for (const Members* g : groups)
    for (const auto& m : *g) out.push_back(m ? m->id : 0);
  std::sort(out.begin(), out.end());
  return out;
}

TEST(Recycling, EveryOrderingAccountsForEveryMemberAndHandingBackChangesNothing) {
  for (const Named& o : every_ordering()) {
    for (std::uint64_t trial = 0; trial < 200; ++trial) {
      Rng make_rng(trial);
      const std::size_t depth = 1 + trial % 4;
      std::uniform_int_distribution<std::size_t> count(0, 6);
      // Two identical cells: incumbents ranked by the ordering itself, then the same newcomers.
      Members with_bin, plain, scratch, scratch_deferred;
      std::uint64_t id = 1;
      for (std::size_t k = count(make_rng); k > 0; --k) with_bin.push_back(random_member(id++, make_rng));
      Rng order_rng(trial + 1000);
      o.ordering->arrange_or_defer(with_bin, 0, depth, order_rng, scratch_deferred, &scratch);
      for (const auto& m : with_bin) plain.push_back(std::make_unique<Individual>(*m));
      const std::size_t incumbents = with_bin.size();
      for (std::size_t k = count(make_rng); k > 0; --k) {
        auto n = random_member(id++, make_rng);
        plain.push_back(std::make_unique<Individual>(*n));
        with_bin.push_back(std::move(n));
      }
      const Ids before = sorted_ids({&with_bin});

      Members dropped, deferred, plain_deferred;
      Rng rng_a(trial + 7), rng_b(trial + 7);
      o.ordering->arrange_or_defer(with_bin, incumbents, depth, rng_a, deferred, &dropped);
      o.ordering->arrange_or_defer(plain, incumbents, depth, rng_b, plain_deferred);
      const std::string where = o.name + " trial " + std::to_string(trial);
      EXPECT_LE(with_bin.size(), depth) << where;
      EXPECT_EQ(sorted_ids({&with_bin, &deferred, &dropped}), before) << where << ": a member was lost or doubled";
      for (const auto& d : dropped) ASSERT_TRUE(d && d->genotype.size() == 2) << where << ": dropped whole";
      EXPECT_EQ(ids(with_bin), ids(plain)) << where << ": handing back changed the cell";
      EXPECT_EQ(ids(deferred), ids(plain_deferred)) << where;
    }
  }
}

TEST(Recycling, TheGridHandsBackRejectedCandidatesAndEvictedMembers) {
  GridContainer g = one_cell(2, std::make_shared<FitnessRankOrdering>());
  Rng rng(1);
  Members first;
  first.push_back(who(1, 0.5, 0.0));
  first.push_back(who(2, 0.3, 0.0));
  Members dropped;
  g.insert(std::move(first), rng, &dropped);
  EXPECT_TRUE(dropped.empty());
  Members second;
  second.push_back(who(3, 0.1, 0.0));  // rejected
  second.push_back(who(4, 0.9, 0.0));  // new top: evicts 2
  const InsertSummary s = g.insert(std::move(second), rng, &dropped);
  EXPECT_EQ(s.status, (std::vector<InsertStatus>{InsertStatus::kRejected, InsertStatus::kNewTop}));
  EXPECT_EQ(cell_ids(g), (Ids{4, 1}));
  EXPECT_EQ(sorted_ids({&dropped}), (Ids{2, 3}));
  EXPECT_EQ(g.size(), 2u);
}

// FitnessRankOrdering's rule through the grid's general path (grouping by cell, then arrange).
class GroupedFitnessRank final : public DepthOrdering {
 public:
  std::string name() const override { return "fitness"; }

 private:
  void rank(Members& members, std::size_t incumbents, std::size_t depth, Rng& rng, Members& dropped) const override {
    FitnessRankOrdering().arrange(members, incumbents, depth, rng, &dropped);
  }
};

TEST(Recycling, DepthOneFitnessFastPathMatchesTheGeneralPath) {
  const GridGeometry geometry({Vector::Zero(2), Vector::Ones(2)}, {4, 4});
  GridContainer fast(geometry, 1, std::make_shared<FitnessRankOrdering>());
  GridContainer general(geometry, 1, std::make_shared<GroupedFitnessRank>());
  Rng make_rng(5), rng_a(6), rng_b(6);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> level(0, 40);  // few fitness values: ties happen
  std::uint64_t id = 1;
  std::size_t rejected = 0, displaced_in_batch = 0;
  for (int round = 0; round < 60; ++round) {
    Members a, b;
    for (int k = 0; k < 40; ++k) {
      auto p = std::make_unique<Individual>(id++, Vector::Zero(2), 2, 4, kNoParent, 0);
      const double d[2] = {unit(make_rng), unit(make_rng)};
      p->samples.add(0.25 * level(make_rng), d);
      p->recompute_estimates(FitnessEstimator::kMedian);
      b.push_back(std::make_unique<Individual>(*p));
      a.push_back(std::move(p));
    }
    Members dropped_a, dropped_b;
    const InsertSummary sa = fast.insert(std::move(a), rng_a, &dropped_a);
    const InsertSummary sb = general.insert(std::move(b), rng_b, &dropped_b);
    ASSERT_EQ(sa.status, sb.status) << "round " << round;
    for (std::size_t c = 0; c < geometry.num_cells(); ++c) ASSERT_EQ(cell_ids(fast, c), cell_ids(general, c));
    ASSERT_EQ(sorted_ids({&dropped_a}), sorted_ids({&dropped_b})) << "round " << round;
    ASSERT_EQ(fast.size(), general.size());
    ASSERT_EQ(fast.filled_cells(), general.filled_cells());
    rejected += sa.count(InsertStatus::kRejected);
    displaced_in_batch += dropped_a.size() - sa.count(InsertStatus::kRejected);
  }
  EXPECT_EQ(fast.filled_cells(), 16u);
  EXPECT_GT(rejected, 1000u);          // most candidates lose, ties included
  EXPECT_GT(displaced_in_batch, 30u);  // and incumbents are displaced (45 here)
  // A null candidate is refused before anything moves.
  Members bad;
  auto top = std::make_unique<Individual>(999, Vector::Zero(2), 2, 4, kNoParent, 0);
  const double corner[2] = {0.0, 0.0};
  top->samples.add(9.0, corner);
  top->recompute_estimates(FitnessEstimator::kMedian);
  bad.push_back(std::move(top));
  bad.push_back(nullptr);
  const Ids before = cell_ids(fast, 0);
  EXPECT_THROW(fast.insert(std::move(bad), rng_a), std::invalid_argument);
  EXPECT_EQ(cell_ids(fast, 0), before);
}

TEST(Recycling, ResetGivesTheIndividualTheConstructorBuilds) {
  const Vector genotype = Vector::Constant(3, 0.25);
  Individual used(9, Vector::Constant(3, -1.0), 2, 4, 5, 6);
  for (int s = 0; s < 7; ++s) {
    const double d[2] = {0.1 * s, 0.2};
    used.samples.add(0.3 * s, d);
  }
  used.recompute_estimates(FitnessEstimator::kMean);
  used.challenged = true;
  used.required_samples = 12;
  used.returning_elite = true;
  used.perturbation_seed = 77;
  used.perturbation_sigma = 0.5;

  used.reset(21, genotype, 2, 4, 8, 30);
  const Individual fresh(21, genotype, 2, 4, 8, 30);
  EXPECT_EQ(used.id, fresh.id);
  EXPECT_EQ(used.genotype, fresh.genotype);
  EXPECT_EQ(used.samples.size(), 0u);
  EXPECT_EQ(used.samples.total_received(), 0u);
  EXPECT_EQ(used.samples.capacity(), fresh.samples.capacity());
  EXPECT_EQ(used.samples.descriptor_dimension(), fresh.samples.descriptor_dimension());
  EXPECT_EQ(used.estimates.fitness, fresh.estimates.fitness);
  EXPECT_EQ(used.estimates.fitness_median, fresh.estimates.fitness_median);
  EXPECT_EQ(used.estimates.fitness_mean, fresh.estimates.fitness_mean);
  EXPECT_EQ(used.estimates.descriptor, fresh.estimates.descriptor);
  EXPECT_EQ(used.estimates.descriptor_spread, fresh.estimates.descriptor_spread);
  EXPECT_EQ(used.parent_id, fresh.parent_id);
  EXPECT_EQ(used.birth_generation, fresh.birth_generation);
  EXPECT_EQ(used.challenged, fresh.challenged);
  EXPECT_EQ(used.required_samples, fresh.required_samples);
  EXPECT_EQ(used.returning_elite, fresh.returning_elite);
  EXPECT_EQ(used.perturbation_seed, fresh.perturbation_seed);
  EXPECT_EQ(used.perturbation_sigma, fresh.perturbation_sigma);

  // The same samples then give the same estimates, bit for bit (the buffer starts from slot 0).
  Individual again(21, genotype, 2, 4, 8, 30);
  for (int s = 0; s < 6; ++s) {
    const double d[2] = {0.37 * s, -0.1 * s};
    used.samples.add(1.0 / (s + 1), d);
    again.samples.add(1.0 / (s + 1), d);
  }
  used.recompute_estimates(FitnessEstimator::kMedian);
  again.recompute_estimates(FitnessEstimator::kMedian);
  EXPECT_EQ(used.samples.fitness_values(), again.samples.fitness_values());
  EXPECT_EQ(used.estimates.fitness, again.estimates.fitness);
  EXPECT_EQ(used.estimates.descriptor, again.estimates.descriptor);
  EXPECT_EQ(used.estimates.descriptor_spread, again.estimates.descriptor_spread);

  // Another shape of sample buffer is rebuilt, not kept.
  used.reset(22, genotype, 3, 10, 0, 0);
  EXPECT_EQ(used.samples.descriptor_dimension(), 3u);
  EXPECT_EQ(used.samples.capacity(), 10u);
  EXPECT_EQ(used.estimates.descriptor.size(), 3);
}

TEST(Recycling, MedianOfOneOrTwoSamplesIsMedianOf) {
  // median_of's no-copy cases: the value itself, and the midpoint in either order.
  EXPECT_EQ(median_of({0.3}), 0.3);
  EXPECT_EQ(median_of({0.1, 0.7}), 0.5 * (0.1 + 0.7));
  EXPECT_EQ(median_of({0.7, 0.1}), 0.5 * (0.1 + 0.7));
  EXPECT_EQ(median_of({-2.5, -2.5}), -2.5);
  for (const std::vector<double>& f : std::vector<std::vector<double>>{{0.3}, {0.1, 0.7}, {0.7, 0.1}, {-2.5, -2.5}}) {
    Individual ind(1, Vector::Zero(1), 1, 8, 0, 0);
    for (double v : f) {
      const double d = 0.0;
      ind.samples.add(v, &d);
    }
    ind.recompute_estimates(FitnessEstimator::kMedian);
    EXPECT_EQ(ind.estimates.fitness_median, median_of(f));
  }
}

// The buffers come back empty and with their capacity: the distributed run lends them to the
// transport for the next results (DistributedRun::result_buffers).
TEST(Recycling, TellHandsBackTheBuffersOfTheAnswersItReplaced) {
  const Experiment e = compose_experiment(
      {"arm_fitness_noise", "eme", "", {"run.seed=1", "algorithm.sampling_size=64", "run.output=/tmp/eqd_unused"}});
  ExtractQD a(e.algorithm, e.task->spec(), e.run.seed);
  const auto worker = e.task->make_worker();
  std::size_t previous_jobs = 0;
  for (int g = 0; g < 3; ++g) {
    const std::vector<Job>& jobs = a.ask();
    const std::size_t n = jobs.size();
    std::vector<EvaluationResult> results;
    for (const Job& j : jobs) results.push_back(worker->evaluate(j));
    for (const TellOutcome& o : a.tell(std::move(results))) ASSERT_FALSE(o.rejected()) << o.reason;
    ASSERT_EQ(results.size(), n);
    std::size_t with_capacity = 0;
    for (const EvaluationResult& r : results) {
      EXPECT_TRUE(r.fitness.empty() && r.descriptors.empty() && r.trajectories.empty() && r.error.empty());
      with_capacity += r.fitness.capacity() > 0 && r.descriptors.capacity() > 0;
    }
    // The first generation replaced nothing; later ones replace the previous generation's answers.
    EXPECT_EQ(with_capacity, std::min(n, previous_jobs)) << "generation " << g;
    previous_jobs = n;
  }
}

}  // namespace
}  // namespace eqd
