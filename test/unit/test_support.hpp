#pragma once
// Small helpers shared by the unit tests.
#include <initializer_list>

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

}  // namespace eqd::test
