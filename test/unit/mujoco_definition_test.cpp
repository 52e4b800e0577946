// The MuJoCo tasks as the authors' Brax v1 environments define them (docs/tasks.md): where the
// initial-state noise goes, the observation layouts, the survival reward of the terminating step,
// the health band, the pre-step descriptor convention and the optional contact cost.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "extract_qd/core/random.hpp"
#include "extract_qd/tasks/mujoco/locomotion.hpp"

namespace eqd {
namespace {

using Keys = std::vector<std::pair<std::string, std::string>>;

std::unique_ptr<Task> build(const std::string& name, const Keys& keys = {}) {
  YAML::Node n(YAML::NodeType::Map);
  n["name"] = name;
  for (const auto& [k, v] : keys) n[k] = YAML::Load(v);
  return make_task(n, "task");
}

Vector random_genotype(const Task& task, std::uint64_t seed) {
  const Bounds& b = task.spec().initial_genotype;
  Rng rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Vector g(b.lower.size());
  for (Eigen::Index i = 0; i < g.size(); ++i) g[i] = b.lower[i] + u(rng) * (b.upper[i] - b.lower[i]);
  return g;
}

Vector zeros(const Task& task) { return Vector::Zero(static_cast<Eigen::Index>(task.spec().genotype.dimension())); }

const LocomotionWorker& loco(const TaskWorker& w) { return dynamic_cast<const LocomotionWorker&>(w); }

// One job with its transitions recorded.
EvaluationResult record(TaskWorker& w, const Vector& g, std::uint32_t samples, std::uint64_t seed) {
  Job job;
  job.id = 1;
  job.genotype = g;
  job.samples = samples;
  job.noise_seed = seed;
  job.record_transitions = true;
  return w.evaluate(job);
}

struct Layout {
  const char* task;
  std::size_t root_qpos, root_qvel;  // the root's coordinates come first in qpos and qvel
  double noise;                      // the task's default half-width
};

TEST(MujocoDefinition, InitialNoiseMovesTheJointsOnlyAndStaysWithinItsBound) {
  // Brax's reset: qpos = default angles + U(-r, r) and qvel = U(-r, r) over the joints' degrees of
  // freedom; the root (planar x, z, pitch; the ant's free joint) starts as the model says.
  const Layout layouts[] = {{"walker", 3, 3, 0.05}, {"qdrl_cheetah", 3, 3, 0.1}, {"ant", 7, 6, 0.1}};
  for (const Layout& l : layouts) {
    SCOPED_TRACE(l.task);
    const auto rest_task = build(l.task, {{"episode_length", "1"}, {"initial_state_noise", "0"}});
    auto rest_worker = rest_task->make_worker();
    ASSERT_TRUE(rest_worker->evaluate(1, zeros(*rest_task), 1, 1).ok);
    const RolloutInfo rest = loco(*rest_worker).last_rollouts()[0];
    const auto task = build(l.task, {{"episode_length", "1"}});
    EXPECT_EQ(dynamic_cast<const LocomotionTask&>(*task).config().initial_state_noise, l.noise);
    auto w = task->make_worker();
    double widest = 0.0;
    for (std::uint64_t seed = 0; seed < 20; ++seed) {
      ASSERT_TRUE(w->evaluate(1, zeros(*task), 1, seed).ok);
      const RolloutInfo& info = loco(*w).last_rollouts()[0];
      ASSERT_EQ(info.initial_qpos.size(), rest.initial_qpos.size());
      for (std::size_t i = 0; i < l.root_qpos; ++i)
        EXPECT_EQ(info.initial_qpos[i], rest.initial_qpos[i]) << "root qpos " << i;
      for (std::size_t i = 0; i < l.root_qvel; ++i) EXPECT_EQ(info.initial_qvel[i], 0.0) << "root qvel " << i;
      for (std::size_t i = l.root_qpos; i < info.initial_qpos.size(); ++i) {
        const double delta = info.initial_qpos[i] - rest.initial_qpos[i];
        EXPECT_NE(delta, 0.0) << "joint qpos " << i;
        EXPECT_LE(std::abs(delta), l.noise) << "joint qpos " << i;
        widest = std::max(widest, std::abs(delta));
      }
      for (std::size_t i = l.root_qvel; i < info.initial_qvel.size(); ++i) {
        EXPECT_NE(info.initial_qvel[i], 0.0) << "joint qvel " << i;
        EXPECT_LE(std::abs(info.initial_qvel[i]), l.noise) << "joint qvel " << i;
      }
    }
    EXPECT_GT(widest, 0.8 * l.noise);  // uniform over the whole range, not a fraction of it
  }
  // Brax's walker default, as a value of the same key.
  const auto brax = build("walker", {{"episode_length", "1"}, {"initial_state_noise", "0.005"}});
  auto w = brax->make_worker();
  ASSERT_TRUE(w->evaluate(1, zeros(*brax), 1, 4).ok);
  for (double v : loco(*w).last_rollouts()[0].initial_qvel) EXPECT_LE(std::abs(v), 0.005);
}

// The observation Brax v1 computes from a MuJoCo state, by hand.
std::vector<double> expected_observation(const std::string& task, bool observe_xy, const std::vector<double>& q,
                                         const std::vector<double>& v) {
  std::vector<double> o;
  if (task == "walker" || task == "qdrl_walker") {
    o.insert(o.end(), q.begin() + 1, q.end());  // z, pitch, 6 joints: no x
    o.insert(o.end(), v.begin(), v.end());      // vx, vz, pitch rate, 6 joints, unclipped
  } else if (task == "qdrl_cheetah") {
    o.push_back(q[1]);
    o.push_back(std::cos(q[2] / 2));  // torso quaternion w, y: rotation about +y by the pitch
    o.push_back(std::sin(q[2] / 2));
    o.insert(o.end(), q.begin() + 3, q.end());
    o.insert(o.end(), v.begin(), v.end());
  } else {
    o.insert(o.end(), q.begin() + (observe_xy ? 0 : 2), q.end());
    o.insert(o.end(), v.begin(), v.begin() + 3);
    const Eigen::Quaterniond rot(q[3], q[4], q[5], q[6]);
    const Eigen::Vector3d world = rot * Eigen::Vector3d(v[3], v[4], v[5]);  // body -> world frame
    o.insert(o.end(), world.data(), world.data() + 3);
    o.insert(o.end(), v.begin() + 6, v.end());
  }
  return o;
}

TEST(MujocoDefinition, ObservationsFollowBraxsLayouts) {
  const std::pair<std::string, bool> cases[] = {
      {"walker", true}, {"qdrl_cheetah", true}, {"ant", true}, {"ant", false}, {"qdrl_ant", true}};
  for (const auto& [name, xy] : cases) {
    SCOPED_TRACE(name + (xy ? "" : " without x, y"));
    Keys keys{{"episode_length", "30"}, {"terminate_when_unhealthy", "false"}};
    if (name == "ant" || name == "qdrl_ant") keys.push_back({"observe_xy", xy ? "true" : "false"});
    const auto task = build(name, keys);
    const int size = dynamic_cast<const LocomotionTask&>(*task).observation_size();
    EXPECT_EQ(size, name == "walker" ? 17 : name == "qdrl_cheetah" ? 18 : xy ? 29 : 27);
    auto w = task->make_worker();
    const EvaluationResult r = record(*w, random_genotype(*task, 5), 1, 3);
    ASSERT_TRUE(r.ok) << r.error;
    const Trajectory& t = r.trajectories[0];
    const RolloutInfo& info = loco(*w).last_rollouts()[0];
    ASSERT_EQ(t.observations.size(), (t.steps + 1) * static_cast<std::size_t>(size));
    // The first observation is of the initial state, the last of the final state.
    const std::vector<double> first = expected_observation(name, xy, info.initial_qpos, info.initial_qvel);
    const std::vector<double> last = expected_observation(name, xy, info.final_qpos, info.final_qvel);
    ASSERT_EQ(first.size(), static_cast<std::size_t>(size));
    const std::size_t end = t.steps * static_cast<std::size_t>(size);
    for (int i = 0; i < size; ++i) {
      EXPECT_NEAR(t.observations[static_cast<std::size_t>(i)], first[static_cast<std::size_t>(i)], 1e-6) << i;
      EXPECT_NEAR(t.observations[end + static_cast<std::size_t>(i)], last[static_cast<std::size_t>(i)],
                  1e-5 * (1.0 + std::abs(last[static_cast<std::size_t>(i)])))
          << i;
    }
    // Where x (and y) should be absent, the moved robot's position is not among the values.
    const bool has_xy = (name == "ant" || name == "qdrl_ant") && xy;
    if (has_xy) {
      EXPECT_NEAR(t.observations[end], info.final_x, 1e-5);
      EXPECT_NEAR(t.observations[end + 1], info.final_y, 1e-5);
    } else if (std::abs(info.final_x) > 1e-3) {
      for (int i = 0; i < size; ++i)
        EXPECT_GT(std::abs(t.observations[end + static_cast<std::size_t>(i)] - info.final_x), 1e-7) << i;
    }
  }
}

TEST(MujocoDefinition, EveryCountedStepEarnsTheSurvivalRewardTheLastIncluded) {
  // Zero actions: no energy cost, so the fitness is the steps plus the displacement over dt
  // exactly (the speed terms telescope), whatever step ends the episode.
  const auto task = build("walker", {{"episode_length", "400"}});
  auto w = task->make_worker();
  const EvaluationResult r = w->evaluate(1, zeros(*task), 4, 7);
  ASSERT_TRUE(r.ok) << r.error;
  const double dt = dynamic_cast<const LocomotionTask&>(*task).control_dt();
  std::size_t terminated = 0;
  for (std::size_t s = 0; s < 4; ++s) {
    const RolloutInfo& info = loco(*w).last_rollouts()[s];
    const double steps = static_cast<double>(info.control_steps);
    EXPECT_NEAR(r.fitness[s], steps + (info.final_x - info.initial_qpos[0]) / dt, 1e-6) << s;
    if (!info.terminated) continue;
    ++terminated;
    // Brax's health band ended it: torso below 0.7 m (or above 2 m), or |pitch| above 1 rad.
    const double z = info.final_qpos[1], pitch = info.final_qpos[2];
    EXPECT_TRUE(z < 0.7 || z > 2.0 || std::abs(pitch) > 1.0) << "z " << z << " pitch " << pitch;
  }
  EXPECT_GT(terminated, 0u);  // the passive walker falls
}

TEST(MujocoDefinition, FinalPositionIsTheOneBeforeTheLastCountedStep) {
  // QDax's get_final_xy_position reads the state descriptor of the last counted transition,
  // which is its state before the step; the ant's x, y lead its observation.
  const auto task = build("ant", {{"episode_length", "40"}, {"position_bound", "30"}});
  auto w = task->make_worker();
  const EvaluationResult r = record(*w, random_genotype(*task, 9), 1, 2);
  ASSERT_TRUE(r.ok) << r.error;
  const Trajectory& t = r.trajectories[0];
  const std::size_t before_last = (t.steps - 1) * 29;
  EXPECT_NEAR(r.descriptors[0], t.observations[before_last], 1e-5);
  EXPECT_NEAR(r.descriptors[1], t.observations[before_last + 1], 1e-5);
  const RolloutInfo& info = loco(*w).last_rollouts()[0];
  EXPECT_GT(std::hypot(r.descriptors[0] - info.final_x, r.descriptors[1] - info.final_y), 1e-6);  // not the final one
}

TEST(MujocoDefinition, ContactCostIsOffByDefaultAndGymsWhenWeighted) {
  // The paper's Ant fitness is "- energy + survival"; Brax adds a small contact cost, offered as
  // contact_cost_weight (Gym Ant-v3's clipped external forces here, as MuJoCo has no Brax contact
  // velocities). With zero actions and no termination: 1 per step minus the contact cost.
  const Keys base{{"episode_length", "50"}, {"initial_state_noise", "0"}};
  const auto plain = build("ant", base);
  Keys weighted_keys = base;
  weighted_keys.push_back({"contact_cost_weight", "5e-4"});
  const auto weighted = build("ant", weighted_keys);
  const EvaluationResult p = plain->make_worker()->evaluate(1, zeros(*plain), 1, 1);
  const EvaluationResult c = weighted->make_worker()->evaluate(1, zeros(*weighted), 1, 1);
  ASSERT_TRUE(p.ok && c.ok) << p.error << c.error;
  EXPECT_EQ(p.fitness[0], 50.0);
  EXPECT_LT(c.fitness[0], 50.0 - 1e-6);                // the feet touch the floor
  EXPECT_GT(c.fitness[0], 50.0 - 50 * 6 * 14 * 5e-4);  // every force clipped to 1 on at most 14 bodies
}

}  // namespace
}  // namespace eqd
