#pragma once
// Small helpers shared by the unit tests.
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <utility>
#include <vector>

#include "extract_qd/core/individual.hpp"
#include "extract_qd/core/types.hpp"

namespace eqd::test {

// A Vector written inline: vec({0.1, 0.2}).
inline Vector vec(std::initializer_list<double> values) {
  Vector out(static_cast<Eigen::Index>(values.size()));
  Eigen::Index i = 0;
  for (double x : values) out[i++] = x;
  return out;
}

// A tiny task: genotype in [0, 1]^2, descriptor in [0, 1] over 4 cells (its evaluation is each
// test's own).
inline TaskSpec tiny_task() {
  TaskSpec t;
  t.name = "tiny";
  t.genotype = {Vector::Zero(2), Vector::Ones(2)};
  t.descriptor = {Vector::Zero(1), Vector::Ones(1)};
  t.cells_per_dimension = {4};
  t.fitness_offset = 1.0;
  return t;
}

// An individual with the given (fitness, 1-D descriptor) samples and mean estimates.
inline std::unique_ptr<Individual> with_samples(std::uint64_t id,
                                                const std::vector<std::pair<double, double>>& samples) {
  auto p = std::make_unique<Individual>(id, Vector::Constant(2, static_cast<double>(id)), 1, 50, kNoParent, 0);
  for (const auto& [f, d] : samples) p->samples.add(f, &d);
  p->recompute_estimates(FitnessEstimator::kMean);
  return p;
}

}  // namespace eqd::test
