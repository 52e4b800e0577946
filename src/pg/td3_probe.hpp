#pragma once
// Torch-free hooks into src/pg for the unit tests: no torch type crosses this header, so code
// outside src/pg can include it without libtorch's headers.
#include <vector>

#include "extract_qd/core/types.hpp"

namespace eqd::pg {

// What the learner's float32 actor network, built from `genotype` for `policy`, outputs for the
// row-major observations (count x observation_size): row-major count x action_size actions.
std::vector<float> actor_actions(const PolicySpec& policy, const Vector& genotype,
                                 const std::vector<float>& observations);

}  // namespace eqd::pg
