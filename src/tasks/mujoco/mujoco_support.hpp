#pragma once
// Private helpers of the MuJoCo backend (not installed).
#include <string>

namespace eqd::mujoco_detail {

// Replaces MuJoCo's default warning handler (stdout + ./MUJOCO_LOG.TXT) by one that keeps the
// last message per thread; idempotent, and leaves a handler someone else installed alone.
void install_quiet_warning_handler();
// The last MuJoCo warning text seen on this thread (empty if none, or another handler is set).
std::string last_warning();
void clear_last_warning();

}  // namespace eqd::mujoco_detail
