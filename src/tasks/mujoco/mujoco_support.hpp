#pragma once
// Private helpers of the MuJoCo backends (not installed).
#include <mujoco/mujoco.h>

#include <string>
#include <vector>

namespace eqd::mujoco_detail {

// Replaces MuJoCo's default warning handler (stdout + ./MUJOCO_LOG.TXT) by one that keeps the
// last message per thread; idempotent, and leaves a handler someone else installed alone.
void install_quiet_warning_handler();
// The last MuJoCo warning text seen on this thread (empty if none, or another handler is set).
std::string last_warning();
void clear_last_warning();

// Per-rollout physical parameters (sensor_noise, docs/noise.md) written into `varied`, a copy
// of `nominal` (mj_copyModel) owned by one worker: every sliding friction coefficient times
// `friction_scale`; the mass and inertia of body b (b >= 1) times body_scales[b - 1] (empty:
// nominal), then mj_setConst so the derived constants follow; actuator a's gain, bias and force
// range times gains[a] (empty: nominal), so the motor applies gains[a] times the force its law
// gives, limits included. Every field comes from `nominal` first, so nothing accumulates.
// `scratch` is any mjData of the model (mj_setConst uses it; reset it afterwards).
void vary_model(const mjModel* nominal, mjModel* varied, mjData* scratch, double friction_scale,
                const std::vector<double>& body_scales, const std::vector<double>& gains);

}  // namespace eqd::mujoco_detail
