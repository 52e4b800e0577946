// MuJoCo errors (mju_error) fail their job only: the worker, its thread pool and its process
// live on, and the next rollout is exactly what a fresh worker computes. The error is forced by
// the test hook task.debug_mujoco_error_above (a genotype whose gene 0 exceeds it raises a MuJoCo
// error inside the rollout's first forward pass).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <unistd.h>

#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/mujoco/error_guard.hpp"

namespace eqd {
namespace {

std::shared_ptr<Task> poisoned_walker(double above) {
  YAML::Node task = YAML::Load("{name: walker, episode_length: 20}");
  task["debug_mujoco_error_above"] = above;
  return make_experiment_task(task, "task");
}

Job job(const Task& task, std::uint64_t id, double gene0) {
  Job j;
  j.id = id;
  j.genotype = Vector::Constant(static_cast<Eigen::Index>(task.spec().genotype.dimension()), 0.05);
  j.genotype[0] = gene0;
  j.samples = 2;
  j.noise_seed = 1234 + id;
  return j;
}

TEST(MujocoErrorGuard, IsInstalledWhenTheLibraryLoads) { EXPECT_TRUE(mujoco_guard::installed()); }

TEST(MujocoErrorGuard, APoisonedGenotypeFailsItsJobAndTheWorkerLivesOn) {
  const auto task = poisoned_walker(0.5);
  auto worker = task->make_worker();
  const EvaluationResult bad = worker->evaluate(job(*task, 1, 0.9));
  EXPECT_FALSE(bad.ok);
  EXPECT_NE(bad.error.find("MuJoCo error"), std::string::npos) << bad.error;
  EXPECT_NE(bad.error.find("poisoned genotype"), std::string::npos) << bad.error;
  // The same worker evaluates the next genotype exactly as a fresh one does.
  const EvaluationResult after = worker->evaluate(job(*task, 2, 0.1));
  const EvaluationResult fresh = task->make_worker()->evaluate(job(*task, 2, 0.1));
  ASSERT_TRUE(after.ok) << after.error;
  EXPECT_EQ(after.fitness, fresh.fitness);
  EXPECT_EQ(after.descriptors, fresh.descriptors);
  // And on a thread pool, through the evaluator every node uses.
  Evaluator evaluator(task, 2);
  const auto results = evaluator.evaluate({job(*task, 3, 0.9), job(*task, 4, 0.1), job(*task, 5, 0.95)});
  EXPECT_FALSE(results[0].ok);
  EXPECT_TRUE(results[1].ok);
  EXPECT_FALSE(results[2].ok);
  EXPECT_EQ(results[1].fitness, task->make_worker()->evaluate(job(*task, 4, 0.1)).fitness);
}

TEST(MujocoErrorGuard, WithoutTheGuardTheSameGenotypeEndsTheProcess) {
  // What every simulator did before the guard: MuJoCo's own handler prints and exits.
  const auto task = poisoned_walker(0.5);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    if (!std::freopen("/dev/null", "r", stdin)) _exit(3);  // MuJoCo's handler waits for Enter
    mujoco_guard::restore_default_handler();
    auto worker = task->make_worker();
    worker->evaluate(job(*task, 1, 0.9));
    _exit(0);  // reached only if the process survived
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0) << "the process survived a MuJoCo error without the guard";
}

TEST(MujocoErrorGuard, TheHookIsRefusedWhereNoMuJoCoRuns) {
  YAML::Node task = YAML::Load("{name: arm_fitness_noise, debug_mujoco_error_above: 0.5}");
  const auto arm = make_experiment_task(task, "task");
  Job j;
  j.id = 1;
  j.genotype = Vector::Constant(8, 0.9);
  j.noise_seed = 1;
  const EvaluationResult r = arm->make_worker()->evaluate(j);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("stepped no MuJoCo model"), std::string::npos) << r.error;
}

}  // namespace
}  // namespace eqd
