// The MuJoCo error handler (see error_guard.hpp). Throwing through MuJoCo's C frames is sound on
// this platform: libmujoco is built with unwind tables (.eh_frame), MuJoCo holds no locks or heap
// state across mju_error, and every rollout starts with mj_resetData, which resets the mjData
// stack an interrupted step left in use.
#include "extract_qd/tasks/mujoco/error_guard.hpp"

#include <mujoco/mujoco.h>

#include <mutex>

namespace eqd::mujoco_guard {

namespace {

[[noreturn]] void throw_error(const char* message) {
  throw MujocoError(std::string("MuJoCo error: ") + (message ? message : "(no message)"));
}

thread_local bool poisoned = false;
thread_local bool poison_consumed = false;

void poison_control(const mjModel*, mjData*) {
  if (poisoned && !poison_consumed) {
    poison_consumed = true;
    mju_error("debug: poisoned genotype (task.debug_mujoco_error_above)");
  }
}

// At load time, so no MuJoCo call of this process ever runs under the exiting default handler.
[[maybe_unused]] const bool kInstalledAtLoad = (install(), true);

}  // namespace

void install() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (!mju_user_error) mju_user_error = &throw_error;
  });
}

bool installed() { return mju_user_error == &throw_error; }

void restore_default_handler() {
  if (installed()) mju_user_error = nullptr;
}

Poison::Poison() {
  install();
  static std::once_flag once;
  std::call_once(once, [] {
    if (!mjcb_control) mjcb_control = &poison_control;
  });
  poisoned = true;
  poison_consumed = false;
}

Poison::~Poison() { poisoned = false; }

bool Poison::consumed() const { return poison_consumed; }

}  // namespace eqd::mujoco_guard
