// SampleBuffer, Individual estimates and median_of.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "extract_qd/core/individual.hpp"

namespace eqd {
namespace {

std::vector<double> sorted(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v;
}

void add_scalar(SampleBuffer& b, double fitness, double d0, double d1) {
  const double d[2] = {d0, d1};
  b.add(fitness, d);
}

TEST(SampleBuffer, ZeroCapacityThrows) { EXPECT_THROW(SampleBuffer(2, 0), std::invalid_argument); }

TEST(SampleBuffer, HoldsEverythingBelowCapacity) {
  SampleBuffer b(2, 4);
  add_scalar(b, 1.0, 10.0, 11.0);
  add_scalar(b, 2.0, 20.0, 21.0);
  EXPECT_EQ(b.size(), 2u);
  EXPECT_EQ(b.total_received(), 2u);
  EXPECT_EQ(b.capacity(), 4u);
  EXPECT_EQ(b.descriptor_dimension(), 2u);
  EXPECT_EQ(b.fitness_values(), (std::vector<double>{1.0, 2.0}));
  EXPECT_DOUBLE_EQ(b.descriptor_at(1)[0], 20.0);
  EXPECT_DOUBLE_EQ(b.descriptor_at(1)[1], 21.0);
}

TEST(SampleBuffer, CapKeepsNewestSamples) {
  SampleBuffer b(2, 3);
  for (int i = 1; i <= 5; ++i) add_scalar(b, i, 10.0 * i, 10.0 * i + 1.0);
  EXPECT_EQ(b.size(), 3u);
  EXPECT_EQ(b.total_received(), 5u);
  EXPECT_EQ(sorted(b.fitness_values()), (std::vector<double>{3.0, 4.0, 5.0}));
  // Each held descriptor still belongs to its fitness sample.
  for (std::size_t s = 0; s < b.size(); ++s) {
    const double f = b.fitness_values()[s];
    EXPECT_DOUBLE_EQ(b.descriptor_at(s)[0], 10.0 * f);
    EXPECT_DOUBLE_EQ(b.descriptor_at(s)[1], 10.0 * f + 1.0);
  }
}

TEST(SampleBuffer, CapKeepsNewestOverManyWraps) {
  SampleBuffer b(1, 4);
  for (int i = 0; i < 103; ++i) {
    const double d = -i;
    b.add(i, &d);
  }
  EXPECT_EQ(b.size(), 4u);
  EXPECT_EQ(b.total_received(), 103u);
  EXPECT_EQ(sorted(b.fitness_values()), (std::vector<double>{99.0, 100.0, 101.0, 102.0}));
  for (std::size_t s = 0; s < b.size(); ++s) EXPECT_DOUBLE_EQ(b.descriptor_at(s)[0], -b.fitness_values()[s]);
}

TEST(MedianOf, OddEvenAndEmpty) {
  EXPECT_DOUBLE_EQ(median_of({5.0, 1.0, 3.0}), 3.0);
  EXPECT_DOUBLE_EQ(median_of({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_DOUBLE_EQ(median_of({7.0}), 7.0);
  EXPECT_DOUBLE_EQ(median_of({-1.0, 10.0}), 4.5);
  EXPECT_DOUBLE_EQ(median_of({2.0, 2.0, 9.0, 9.0, 9.0, 0.0}), 5.5);
  EXPECT_TRUE(std::isnan(median_of({})));
}

Individual make(std::size_t capacity = 500) { return Individual(7, Vector::Constant(3, 0.5), 2, capacity, 3, 11); }

TEST(Individual, ConstructorKeepsIdentityAndStartsWithoutEstimates) {
  Individual ind = make();
  EXPECT_EQ(ind.id, 7u);
  EXPECT_EQ(ind.parent_id, 3u);
  EXPECT_EQ(ind.birth_generation, 11u);
  EXPECT_EQ(ind.genotype.size(), 3);
  EXPECT_EQ(ind.samples.size(), 0u);
  EXPECT_EQ(ind.estimates.fitness, -std::numeric_limits<double>::infinity());
  EXPECT_EQ(ind.estimates.descriptor.size(), 2);
  // Recomputing with no samples leaves the estimates alone.
  ind.recompute_estimates(FitnessEstimator::kMedian);
  EXPECT_EQ(ind.estimates.fitness, -std::numeric_limits<double>::infinity());
}

TEST(Individual, EstimatesOddCount) {
  Individual ind = make();
  // Fitness 1, 2, 9: median 2, mean 4.
  // Descriptors (0,0), (3,0), (0,3): mean (1,1); squared distances 2, 5, 5 -> RMS sqrt(4) = 2.
  add_scalar(ind.samples, 1.0, 0.0, 0.0);
  add_scalar(ind.samples, 2.0, 3.0, 0.0);
  add_scalar(ind.samples, 9.0, 0.0, 3.0);
  ind.recompute_estimates(FitnessEstimator::kMedian);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness_median, 2.0);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness_mean, 4.0);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness, 2.0);
  EXPECT_DOUBLE_EQ(ind.estimates.descriptor[0], 1.0);
  EXPECT_DOUBLE_EQ(ind.estimates.descriptor[1], 1.0);
  EXPECT_DOUBLE_EQ(ind.estimates.descriptor_spread, 2.0);

  ind.recompute_estimates(FitnessEstimator::kMean);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness, 4.0);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness_median, 2.0);
}

TEST(Individual, EstimatesEvenCount) {
  Individual ind = make();
  // Fitness 4, 1, 10, 2: median (2 + 4) / 2 = 3, mean 17 / 4 = 4.25.
  // Descriptors at the corners of a 2 x 4 box around (1, 2): every distance sqrt(1 + 4) -> spread sqrt(5).
  add_scalar(ind.samples, 4.0, 0.0, 0.0);
  add_scalar(ind.samples, 1.0, 2.0, 0.0);
  add_scalar(ind.samples, 10.0, 0.0, 4.0);
  add_scalar(ind.samples, 2.0, 2.0, 4.0);
  ind.recompute_estimates(FitnessEstimator::kMedian);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness, 3.0);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness_mean, 4.25);
  EXPECT_DOUBLE_EQ(ind.estimates.descriptor[0], 1.0);
  EXPECT_DOUBLE_EQ(ind.estimates.descriptor[1], 2.0);
  EXPECT_NEAR(ind.estimates.descriptor_spread, std::sqrt(5.0), 1e-12);
  ind.recompute_estimates(FitnessEstimator::kMean);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness, 4.25);
}

TEST(Individual, SingleSampleHasZeroSpread) {
  Individual ind = make();
  add_scalar(ind.samples, -0.3, 0.25, 0.75);
  ind.recompute_estimates(FitnessEstimator::kMedian);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness, -0.3);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness_mean, -0.3);
  EXPECT_DOUBLE_EQ(ind.estimates.descriptor[0], 0.25);
  EXPECT_DOUBLE_EQ(ind.estimates.descriptor[1], 0.75);
  EXPECT_DOUBLE_EQ(ind.estimates.descriptor_spread, 0.0);
}

TEST(Individual, EstimatesUseOnlyTheNewestSamples) {
  Individual ind = make(3);
  // Old outliers 100, 200 are evicted by 1, 2, 3.
  add_scalar(ind.samples, 100.0, 50.0, 50.0);
  add_scalar(ind.samples, 200.0, 60.0, 60.0);
  add_scalar(ind.samples, 1.0, 1.0, 0.0);
  add_scalar(ind.samples, 2.0, 2.0, 0.0);
  add_scalar(ind.samples, 3.0, 3.0, 0.0);
  ind.recompute_estimates(FitnessEstimator::kMean);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness_mean, 2.0);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness_median, 2.0);
  EXPECT_DOUBLE_EQ(ind.estimates.descriptor[0], 2.0);
  EXPECT_DOUBLE_EQ(ind.estimates.descriptor[1], 0.0);
  // Distances 1, 0, 1 -> RMS sqrt(2/3).
  EXPECT_NEAR(ind.estimates.descriptor_spread, std::sqrt(2.0 / 3.0), 1e-12);
  EXPECT_EQ(ind.samples.total_received(), 5u);
}

TEST(Individual, MedianIsRobustToAnOutlierWhereMeanIsNot) {
  Individual ind = make();
  for (double f : {0.1, 0.2, 0.3, 0.4, 50.0}) add_scalar(ind.samples, f, 0.0, 0.0);
  ind.recompute_estimates(FitnessEstimator::kMedian);
  EXPECT_DOUBLE_EQ(ind.estimates.fitness, 0.3);
  ind.recompute_estimates(FitnessEstimator::kMean);
  EXPECT_NEAR(ind.estimates.fitness, 10.2, 1e-12);
}

}  // namespace
}  // namespace eqd
