// MuJoCo locomotion tasks: registration, configuration, models, specs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/mujoco/locomotion.hpp"

namespace eqd {
namespace {

namespace fs = std::filesystem;

YAML::Node section(const std::string& name) {
  YAML::Node n(YAML::NodeType::Map);
  n["name"] = name;
  return n;
}

std::unique_ptr<Task> build(const YAML::Node& node) { return make_task(node, "task"); }

// The message of the std::invalid_argument `f` throws ("" if it throws nothing or something else).
template <typename F>
std::string invalid_argument_message(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  } catch (...) {
    return "(other exception)";
  }
  return "(no exception)";
}

TEST(MujocoTasks, AllFiveAreRegistered) {
  const std::vector<std::string> names = task_names();
  for (const std::string& n : locomotion_task_names())
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
}

struct Expected {
  std::string name;
  std::size_t genes;
  std::size_t descriptor_dim;
  std::size_t cells;
  int observations;
  int actions;
  double fitness_offset;
};

TEST(MujocoTasks, SpecsFollowTheDocumentedFormulas) {
  // genes = sum over layers (in + 1) x out, observations 17 / 29 / 18, actions 6 / 8 / 6; the
  // paper's counts (270, 312, 5702, 5766, 6600) and the authors' offsets x 1000 steps.
  const Expected expected[] = {
      {"walker", 270, 2, 256, 17, 6, 1.413 * 1000},        {"ant", 312, 2, 1024, 29, 8, 3.0 * 1000},
      {"qdrl_walker", 5702, 2, 1024, 17, 6, 1.413 * 1000}, {"qdrl_cheetah", 5766, 2, 1024, 18, 6, 9.231 * 1000},
      {"qdrl_ant", 6600, 4, 1296, 29, 8, 3.24 * 1000},
  };
  for (const Expected& e : expected) {
    SCOPED_TRACE(e.name);
    const auto task = build(section(e.name));
    const auto* loco = dynamic_cast<const LocomotionTask*>(task.get());
    ASSERT_NE(loco, nullptr);
    const TaskSpec& s = task->spec();
    EXPECT_EQ(s.name, e.name);
    EXPECT_EQ(s.genotype.dimension(), e.genes);
    EXPECT_EQ(s.initial_genotype.dimension(), e.genes);
    EXPECT_EQ(loco->observation_size(), e.observations);
    EXPECT_EQ(loco->action_size(), e.actions);
    EXPECT_EQ(s.descriptor.dimension(), e.descriptor_dim);
    std::size_t cells = 1;
    for (int c : s.cells_per_dimension) cells *= static_cast<std::size_t>(c);
    EXPECT_EQ(cells, e.cells);
    EXPECT_DOUBLE_EQ(s.fitness_offset, e.fitness_offset);
    EXPECT_FALSE(task->has_ground_truth());
    EXPECT_TRUE((s.initial_genotype.lower.array() >= s.genotype.lower.array()).all());
    EXPECT_TRUE((s.initial_genotype.upper.array() <= s.genotype.upper.array()).all());
    EXPECT_EQ(s.policy.hidden_activation, HiddenActivation::kRelu);  // QDax's MLP default
    EXPECT_EQ(loco->config().episode_length, 1000u);
  }
  EXPECT_EQ(build(section("ant"))->spec().descriptor.upper, Vector::Constant(2, 30.0));
  EXPECT_EQ(build(section("walker"))->spec().descriptor.upper, Vector::Ones(2));
}

TEST(MujocoTasks, HiddenLayersAreAConfigKey) {
  YAML::Node n = section("walker");
  n["hidden_layers"] = YAML::Load("[8]");
  EXPECT_EQ(build(n)->spec().genotype.dimension(), 198u);  // the authors' main.py default "8"
  n["hidden_layers"] = YAML::Load("[]");
  EXPECT_EQ(build(n)->spec().genotype.dimension(), 18u * 6u);  // linear layer + tanh
}

TEST(MujocoTasks, TheAntObservesItsPositionUnlessTold) {
  // Paper tables: 29 observations (312 and 6600 genes); Brax's ant without x, y: 27 (296, 6472).
  for (const char* name : {"ant", "qdrl_ant"}) {
    SCOPED_TRACE(name);
    YAML::Node n = section(name);
    n["observe_xy"] = false;
    const auto task = build(n);
    EXPECT_EQ(dynamic_cast<const LocomotionTask&>(*task).observation_size(), 27);
    EXPECT_EQ(task->spec().policy.observation_size, 27);
    EXPECT_EQ(task->spec().genotype.dimension(), std::string(name) == "ant" ? 296u : 6472u);
  }
  YAML::Node n = section("walker");
  n["observe_xy"] = true;  // an ant key
  EXPECT_NE(invalid_argument_message([&] { build(n); }).find("task.observe_xy"), std::string::npos);
}

TEST(MujocoTasks, HiddenActivationIsAConfigKeyAndReachesThePolicy) {
  YAML::Node n = section("qdrl_walker");
  n["hidden_activation"] = "tanh";
  EXPECT_EQ(build(n)->spec().policy.hidden_activation, HiddenActivation::kTanh);
  n["hidden_activation"] = "sigmoid";
  EXPECT_NE(invalid_argument_message([&] { build(n); }).find("task.hidden_activation"), std::string::npos);
}

TEST(MujocoTasks, ConfigFilesMatchTheBuiltInDefaults) {
  for (const std::string& name : locomotion_task_names()) {
    SCOPED_TRACE(name);
    const YAML::Node file = load_yaml_file(config_directory() + "/tasks/" + name + ".yaml");
    const LocomotionConfig from_file = LocomotionConfig::from_yaml(file["task"], "task");
    const LocomotionConfig built_in = LocomotionConfig::defaults_for(name);
    EXPECT_EQ(from_file.model, built_in.model);
    EXPECT_EQ(from_file.episode_length, built_in.episode_length);
    EXPECT_EQ(from_file.frame_skip, built_in.frame_skip);
    EXPECT_EQ(from_file.hidden_layers, built_in.hidden_layers);
    EXPECT_EQ(from_file.hidden_activation, built_in.hidden_activation);
    EXPECT_EQ(from_file.observe_xy, built_in.observe_xy);
    EXPECT_EQ(from_file.contact_cost_weight, built_in.contact_cost_weight);
    EXPECT_EQ(from_file.healthy_z_max, built_in.healthy_z_max);
    EXPECT_EQ(from_file.healthy_angle_max, built_in.healthy_angle_max);
    EXPECT_EQ(from_file.genotype_bound, built_in.genotype_bound);
    EXPECT_EQ(from_file.initial_state_noise, built_in.initial_state_noise);
    EXPECT_EQ(from_file.ctrl_cost_weight, built_in.ctrl_cost_weight);
    EXPECT_EQ(from_file.forward_reward_weight, built_in.forward_reward_weight);
    EXPECT_EQ(from_file.survival_reward, built_in.survival_reward);
    EXPECT_EQ(from_file.terminate_when_unhealthy, built_in.terminate_when_unhealthy);
    EXPECT_EQ(from_file.healthy_z_min, built_in.healthy_z_min);
    EXPECT_EQ(from_file.cells_per_dimension, built_in.cells_per_dimension);
    EXPECT_EQ(from_file.fitness_offset_per_step, built_in.fitness_offset_per_step);
    EXPECT_EQ(from_file.position_bound, built_in.position_bound);
  }
}

TEST(MujocoTasks, BadKeysNameThemselves) {
  YAML::Node n = section("walker");
  n["episode_lenght"] = 10;
  EXPECT_NE(invalid_argument_message([&] { build(n); }).find("task.episode_lenght"), std::string::npos);

  n = section("walker");
  n["position_bound"] = 5.0;  // an ant key
  EXPECT_NE(invalid_argument_message([&] { build(n); }).find("task.position_bound"), std::string::npos);

  n = section("qdrl_cheetah");
  n["contact_cost_weight"] = 5e-4;  // an ant key
  EXPECT_NE(invalid_argument_message([&] { build(n); }).find("task.contact_cost_weight"), std::string::npos);

  n = section("ant");
  n["healthy_angle_max"] = 1.0;  // a planar-robot key
  EXPECT_NE(invalid_argument_message([&] { build(n); }).find("task.healthy_angle_max"), std::string::npos);

  const std::pair<const char*, const char*> bad_values[] = {
      {"episode_length", "0"},
      {"frame_skip", "-1"},
      {"hidden_layers", "[8, 0]"},
      {"hidden_layers", "eight"},
      {"initial_state_noise", "-0.1"},
      {"cells_per_dimension", "[4, 4, 4]"},
      {"terminate_when_unhealthy", "maybe"},
      {"healthy_z_min", "3.0"},
      {"genotype_bound", "0"},
      {"model", "no_such_model.xml"},
  };
  for (const auto& [key, value] : bad_values) {
    n = section("walker");
    n[key] = YAML::Load(value);
    EXPECT_NE(invalid_argument_message([&] { build(n); }).find(std::string("task.") + key), std::string::npos)
        << key << " = " << value;
  }
}

TEST(MujocoTasks, ModelThatDoesNotFitTheTaskIsRefusedNamingTheKey) {
  YAML::Node n = section("walker");
  n["model"] = "ant.xml";  // loads, but has 8 actuators
  const std::string message = invalid_argument_message([&] { build(n); });
  EXPECT_NE(message.find("task.model"), std::string::npos) << message;
  EXPECT_NE(message.find("nu 6"), std::string::npos) << message;

  const fs::path broken = fs::temp_directory_path() / "eqd_broken_model.xml";
  std::ofstream(broken) << "<mujoco><worldbody><body></mujoco>";
  n["model"] = broken.string();
  EXPECT_NE(invalid_argument_message([&] { build(n); }).find("task.model"), std::string::npos);
  fs::remove(broken);
}

TEST(MujocoTasks, ModelFolderFollowsTheEnvironment) {
  const fs::path dir = fs::temp_directory_path() / "eqd_urdf_override";
  fs::create_directories(dir);
  fs::copy_file(resolve_model_path("walker.xml"), dir / "walker.xml", fs::copy_options::overwrite_existing);
  ::setenv("EXTRACT_QD_URDF_DIR", dir.c_str(), 1);
  const auto task = build(section("walker"));
  const std::string used = dynamic_cast<const LocomotionTask&>(*task).model_path();
  ::unsetenv("EXTRACT_QD_URDF_DIR");
  EXPECT_EQ(used, (dir / "walker.xml").string());
  fs::remove_all(dir);
  EXPECT_NE(dynamic_cast<const LocomotionTask&>(*build(section("walker"))).model_path(), used);
}

TEST(MujocoTasks, EveryModelLoadsAndSimulates) {
  for (const std::string& name : locomotion_task_names()) {
    SCOPED_TRACE(name);
    YAML::Node n = section(name);
    n["episode_length"] = 20;
    const auto task = build(n);
    auto worker = task->make_worker();
    const Bounds& init = task->spec().initial_genotype;
    const Vector g = (init.lower + init.upper) / 2 + (init.upper - init.lower) / 3;  // deterministic, non-zero
    const EvaluationResult r = worker->evaluate(7, g, 2, 11);
    ASSERT_TRUE(r.ok) << r.error;
    EXPECT_EQ(r.job_id, 7u);
    EXPECT_EQ(r.fitness.size(), 2u);
    EXPECT_EQ(r.descriptors.size(), 2u * task->spec().descriptor.dimension());
    const auto& rollouts = dynamic_cast<const LocomotionWorker&>(*worker).last_rollouts();
    ASSERT_EQ(rollouts.size(), 2u);
    EXPECT_GE(rollouts[0].control_steps, 1u);
    EXPECT_GT(dynamic_cast<const LocomotionWorker&>(*worker).physics_steps(), 0u);
  }
}

}  // namespace
}  // namespace eqd
