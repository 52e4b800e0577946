// Per-rollout variation of a MuJoCo model's physical parameters (mujoco_support.hpp).
#include <stdexcept>

#include "mujoco_support.hpp"

namespace eqd::mujoco_detail {

void vary_model(const mjModel* nominal, mjModel* varied, mjData* scratch, double friction_scale,
                const std::vector<double>& body_scales, const std::vector<double>& gains) {
  if (nominal->ngeom != varied->ngeom || nominal->nbody != varied->nbody || nominal->nu != varied->nu)
    throw std::logic_error("vary_model: the models differ in size");
  mju_copy(varied->geom_friction, nominal->geom_friction, 3 * nominal->ngeom);
  mju_copy(varied->body_mass, nominal->body_mass, nominal->nbody);
  mju_copy(varied->body_inertia, nominal->body_inertia, 3 * nominal->nbody);
  mju_copy(varied->actuator_gainprm, nominal->actuator_gainprm, mjNGAIN * nominal->nu);
  mju_copy(varied->actuator_biasprm, nominal->actuator_biasprm, mjNBIAS * nominal->nu);
  mju_copy(varied->actuator_forcerange, nominal->actuator_forcerange, 2 * nominal->nu);
  if (friction_scale != 1.0)
    for (int g = 0; g < varied->ngeom; ++g) varied->geom_friction[3 * g] *= friction_scale;
  if (!gains.empty()) {
    for (int a = 0; a < varied->nu; ++a) {
      const double k = gains[static_cast<std::size_t>(a)];
      varied->actuator_gainprm[mjNGAIN * a] *= k;
      for (int i = 0; i < 3; ++i) varied->actuator_biasprm[mjNBIAS * a + i] *= k;
      varied->actuator_forcerange[2 * a] *= k;
      varied->actuator_forcerange[2 * a + 1] *= k;
    }
  }
  if (!body_scales.empty()) {
    for (int b = 1; b < varied->nbody; ++b) {
      const double k = body_scales[static_cast<std::size_t>(b - 1)];
      varied->body_mass[b] *= k;
      for (int i = 0; i < 3; ++i) varied->body_inertia[3 * b + i] *= k;
    }
    // Subtree masses, inverse weights and statistics from the new masses. A worker varies the
    // masses in every rollout or in none (its configuration), so these never go stale.
    mj_setConst(varied, scratch);
  }
}

}  // namespace eqd::mujoco_detail
