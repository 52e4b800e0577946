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

}  // namespace eqd::test
