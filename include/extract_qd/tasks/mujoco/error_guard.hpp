#pragma once
// MuJoCo errors as failed evaluations. MuJoCo's default error handler (mju_error: a stack
// overflow, a corrupt model state, ...) prints and calls exit(): one bad genotype would end the
// whole simulator process, and, sent again, the next one. This library installs a handler, when
// it is loaded, that throws MujocoError instead; a rollout turns it into a failed evaluation with
// the error text, resets its mjData (mj_resetData) before the next rollout, and the process lives on.
// mujoco.h stays private: nothing here needs it.
#include <stdexcept>
#include <string>

namespace eqd::mujoco_guard {

struct MujocoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Installs the throwing error handler unless another one is set (idempotent, thread-safe; done
// at load time already, callable again for clarity).
void install();
bool installed();  // our handler is the active one
// Tests only: puts MuJoCo's own handler back (print, then exit the process), to show what the
// guard prevents.
void restore_default_handler();

// Runs `body`; a MuJoCo error raised inside becomes the returned text ("" when none was raised).
template <typename Body>
std::string run(Body&& body) {
  try {
    body();
    return {};
  } catch (const MujocoError& e) {
    return e.what();
  }
}

// A test hook (task.debug_mujoco_error_above): while a Poison lives on this thread, the next
// MuJoCo forward pass on this thread raises a MuJoCo error through mju_error, exactly as a
// genotype that breaks the simulator would. Other threads are not affected.
class Poison {
 public:
  Poison();
  ~Poison();
  Poison(const Poison&) = delete;
  Poison& operator=(const Poison&) = delete;
  bool consumed() const;  // the error was raised
};

}  // namespace eqd::mujoco_guard
