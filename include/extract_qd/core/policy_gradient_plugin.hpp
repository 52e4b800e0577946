#pragma once
// The contract between the core and libextract_qd_pg.so, the `pga` variation's learner: the
// core dlopen's the library when a configuration asks for `pga` (src/core/policy_gradient.cpp)
// and calls this C entry point, so that no other run maps libtorch.
#include <cstdint>

#include "extract_qd/core/config.hpp"
#include "extract_qd/core/policy_gradient.hpp"
#include "extract_qd/core/types.hpp"

namespace eqd {

// Same arguments and errors as make_policy_gradient_learner; the caller owns the result.
using PolicyGradientFactory = PolicyGradientLearner* (*)(const PolicyGradientConfig& config, const PolicySpec& policy,
                                                         const Vector& initial_actor, std::uint64_t seed);

// The entry point's name. Its suffix is the version of this contract: change it whenever
// PolicyGradientLearner, its configuration or these arguments change, so that a stale library
// is refused by name rather than called with the wrong layout.
inline constexpr const char* kPolicyGradientEntryPoint = "eqd_make_policy_gradient_learner_v1";

}  // namespace eqd
