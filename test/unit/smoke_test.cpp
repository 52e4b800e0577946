#include <gtest/gtest.h>

#include "extract_qd/tasks/arm.hpp"

TEST(Smoke, ArmBuilds) {
  eqd::ArmTask task(eqd::ArmConfig::defaults_for("arm_fitness_noise"));
  EXPECT_EQ(task.spec().genotype.dimension(), 8u);
}
