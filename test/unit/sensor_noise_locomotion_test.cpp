// Sensor noise on the MuJoCo locomotion tasks: all zero is the paper's tasks bit for bit; a
// closed-loop MLP feels observation noise; measurement noise changes what is scored and nothing
// else, with the configured spread; contact flips move the feet-contact descriptor as predicted;
// actuator and physics noise change the rollout; samples depend on (job seed, sample index) only.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/config.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/mujoco/locomotion.hpp"

namespace eqd {
namespace {

std::unique_ptr<LocomotionTask> make(const std::string& yaml) {
  return std::make_unique<LocomotionTask>(LocomotionConfig::from_yaml(YAML::Load(yaml), "task"));
}

// The deterministic, non-zero genotype of MujocoTasks.EveryModelLoadsAndSimulates.
Vector fixed_genotype(const Task& task) {
  const Bounds& init = task.spec().initial_genotype;
  return (init.lower + init.upper) / 2 + (init.upper - init.lower) / 3;
}

struct Rollouts {
  EvaluationResult result;
  std::vector<RolloutInfo> rollouts;
};
Rollouts run(const LocomotionTask& task, std::uint32_t samples, std::uint64_t seed = 11) {
  LocomotionWorker worker(task);
  Rollouts r{worker.evaluate(7, fixed_genotype(task), samples, seed), worker.last_rollouts()};
  EXPECT_TRUE(r.result.ok) << r.result.error;
  return r;
}

double sd_of(const std::vector<double>& v) {
  double m = 0.0, sq = 0.0;
  for (double x : v) m += x / static_cast<double>(v.size());
  for (double x : v) sq += (x - m) * (x - m);
  return std::sqrt(sq / static_cast<double>(v.size() - 1));
}

TEST(LocomotionSensorNoise, AllZeroIsThePapersTasksBitForBit) {
  // Job (7, seed 11, 2 samples) of the fixed genotype, as the build before sensor noise computed it.
  struct Stored {
    const char* task;
    bool contacts;
    std::vector<double> fitness, descriptors;
  };
  const Stored stored[] = {
      {"{name: walker, episode_length: 100",
       true,
       {0x1.ea1d0db07e0b6p+4, 0x1.24edf1383b52p+4},
       {0x1.b4e81b4e81b4fp-1, 0x1.d0369d0369d03p-1, 0x1.af286bca1af28p-1, 0x1.ca1af286bca1bp-1}},
      {"{name: ant, episode_length: 50",
       false,
       {0x1.3c4094b8aa48p+5, 0x1.39ef159cedbaep+5},
       {-0x1.e0636ed36a082p-5, 0x1.e222a236ddedep-6, -0x1.13d8bc475f87bp-3, -0x1.62dabadad11e5p-5}},
      {"{name: qdrl_cheetah, episode_length: 50",
       true,
       {-0x1.e87c6df936104p+2, -0x1.79fb49e635d95p+1},
       {0x1.eb851eb851eb8p-2, 0x1.47ae147ae147bp-6, 0x1.eb851eb851eb8p-2, 0x1.eb851eb851eb8p-5}},
      {"{name: qdrl_ant, episode_length: 30",
       true,
       {0x1.ff87f3f5b6512p+3, 0x1.0cab333c5fb7p+4},
       {0x1.ddddddddddddep-2, 0x1p-1, 0x1p-1, 0x1.1111111111111p-1, 0x1.bbbbbbbbbbbbcp-2, 0x1.2222222222222p-1,
        0x1.1111111111111p-1, 0x1p-1}},
  };
  const std::string zero =
      ", sensor_noise: {joint_position: 0, joint_position_bias: 0, joint_velocity: 0, joint_velocity_bias: 0,"
      " orientation: 0, orientation_bias: 0, angular_velocity: 0, angular_velocity_bias: 0, linear_velocity: 0,"
      " linear_velocity_bias: 0, body_position: 0, body_position_bias: 0, actuator_torque: 0, actuator_gain: 0,"
      " pose_measurement: exact, tracking_position: 0, friction_scale: [1, 1], mass_scale: [1, 1]";
  for (const Stored& s : stored) {
    SCOPED_TRACE(s.task);
    const Rollouts plain = run(*make(std::string(s.task) + "}"), 2);
    const Rollouts zeroed = run(*make(std::string(s.task) + zero + (s.contacts ? ", contact_flip: 0}}" : "}}")), 2);
    EXPECT_EQ(plain.result.fitness, zeroed.result.fitness);
    EXPECT_EQ(plain.result.descriptors, zeroed.result.descriptors);
    EXPECT_EQ(plain.rollouts[1].final_qpos, zeroed.rollouts[1].final_qpos);
    EXPECT_EQ(plain.result.fitness, s.fitness);
    EXPECT_EQ(plain.result.descriptors, s.descriptors);
  }
}

TEST(LocomotionSensorNoise, TheClosedLoopControllerFeelsObservationNoise) {
  // No initial-state noise: every sample's rollout is the same unless a noise reaches the walk.
  const std::string base = "{name: walker, episode_length: 60, initial_state_noise: 0";
  const Rollouts exact = run(*make(base + "}"), 2);
  EXPECT_EQ(exact.rollouts[0].final_qpos, exact.rollouts[1].final_qpos);
  for (const char* source : {"joint_position: 0.01", "joint_velocity_bias: 0.05", "orientation: 0.01",
                             "angular_velocity: 0.05", "linear_velocity: 0.05", "body_position: 0.01"}) {
    SCOPED_TRACE(source);
    const Rollouts noisy = run(*make(base + ", sensor_noise: {" + source + "}}"), 2);
    EXPECT_NE(noisy.rollouts[0].final_qpos, exact.rollouts[0].final_qpos);
    EXPECT_NE(noisy.rollouts[0].final_qpos, noisy.rollouts[1].final_qpos);
  }
  // The recorded observations are the noisy ones the policy saw.
  const auto task = make(base + ", sensor_noise: {joint_position: 0.01}}");
  LocomotionWorker worker(*task);
  Job job;
  job.id = 1;
  job.genotype = fixed_genotype(*task);
  job.noise_seed = 3;
  job.record_transitions = true;
  const EvaluationResult r = worker.TaskWorker::evaluate(job);
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_EQ(r.trajectories.size(), 1u);
  EXPECT_NE(r.trajectories[0].observations[2], 0.0f);  // the first joint starts at 0: the noise moved it
}

TEST(LocomotionSensorNoise, MeasurementChangesWhatIsScoredAndNothingElse) {
  // The ant's descriptor is its final position: tracking noise moves it, with the configured
  // spread, and leaves the rollout and the fitness (no position term) untouched, bit for bit.
  const std::string ant = "{name: ant, episode_length: 20, initial_state_noise: 0";
  const Rollouts exact = run(*make(ant + "}"), 1);
  const Rollouts tracked =
      run(*make(ant + ", sensor_noise: {pose_measurement: tracking, tracking_position: 0.01}}"), 400);
  std::vector<double> xs;
  for (std::size_t s = 0; s < 400; ++s) {
    EXPECT_EQ(tracked.rollouts[s].final_qpos, exact.rollouts[0].final_qpos);
    EXPECT_EQ(tracked.result.fitness[s], exact.result.fitness[0]);
    xs.push_back(tracked.result.descriptors[2 * s]);
  }
  EXPECT_NEAR(sd_of(xs), 0.01, 0.0012);  // 3.4 standard errors
  EXPECT_NE(tracked.result.descriptors[0], exact.result.descriptors[0]);
  // Odometry integrates the velocity readings the controller also reads (one sensor): with a
  // velocity bias b alone, the measured final position is off by steps x dt x b, where b is
  // what the last observation's velocity differs from the simulated one by.
  const auto dead = make(ant + ", sensor_noise: {pose_measurement: odometry, linear_velocity_bias: 0.1}}");
  LocomotionWorker worker(*dead);
  Job job;
  job.genotype = fixed_genotype(*dead);
  job.noise_seed = 4;
  job.record_transitions = true;
  const EvaluationResult r = worker.TaskWorker::evaluate(job);
  ASSERT_TRUE(r.ok) << r.error;
  const RolloutInfo& info = worker.last_rollouts()[0];
  const std::size_t obs = static_cast<std::size_t>(dead->observation_size());
  const std::size_t vx = 3 + 4 + 8;  // x, y, z, quaternion, 8 joint angles, then the velocity
  const double bias_x = r.trajectories[0].observations[info.control_steps * obs + vx] - info.final_qvel[0];
  const double bias_y = r.trajectories[0].observations[info.control_steps * obs + vx + 1] - info.final_qvel[1];
  const double time = static_cast<double>(info.control_steps) * dead->control_dt();
  EXPECT_GT(std::abs(bias_x), 1e-3);
  EXPECT_NEAR(info.measured_x - info.final_x, time * bias_x, 1e-6);  // float observations
  EXPECT_NEAR(info.measured_y - info.final_y, time * bias_y, 1e-6);
  // The walker's fitness reads x (forward speed), its descriptor the feet: tracking changes the
  // fitness only.
  const std::string walker = "{name: walker, episode_length: 60, initial_state_noise: 0";
  const Rollouts w = run(*make(walker + "}"), 1);
  const Rollouts wt = run(*make(walker + ", sensor_noise: {pose_measurement: tracking, tracking_position: 0.001}}"), 2);
  EXPECT_NE(wt.result.fitness[0], w.result.fitness[0]);
  EXPECT_NEAR(wt.result.fitness[0], w.result.fitness[0], 1.0);  // (n_end - n_start) / dt: sd 0.18
  EXPECT_EQ(wt.rollouts[0].final_qpos, w.rollouts[0].final_qpos);
  EXPECT_EQ(std::vector<double>(wt.result.descriptors.begin(), wt.result.descriptors.begin() + 2),
            w.result.descriptors);
}

TEST(LocomotionSensorNoise, ContactFlipsMoveTheFeetContactFractionsAsPredicted) {
  // Each reading flips with probability p: a fraction f becomes f + p (1 - 2 f) on average.
  const std::string walker = "{name: walker, episode_length: 100, initial_state_noise: 0";
  const Rollouts exact = run(*make(walker + "}"), 1);
  const double p = 0.2;
  const Rollouts flipped = run(*make(walker + ", sensor_noise: {contact_flip: 0.2}}"), 200);
  const double steps = static_cast<double>(exact.rollouts[0].control_steps);
  ASSERT_GE(steps, 20.0);
  const double tolerance = 4.5 * std::sqrt(p * (1.0 - p) / steps / 200.0);  // 4.5 standard errors
  for (int foot = 0; foot < 2; ++foot) {
    const double f = exact.result.descriptors[static_cast<std::size_t>(foot)];
    double mean = 0.0;
    for (std::size_t s = 0; s < 200; ++s)
      mean += flipped.result.descriptors[2 * s + static_cast<std::size_t>(foot)] / 200.0;
    EXPECT_NEAR(mean, f + p * (1.0 - 2.0 * f), tolerance) << foot;
    EXPECT_GT(std::abs(mean - f), 3.0 * tolerance) << foot;  // and the shift is there
  }
  for (std::size_t s = 0; s < 200; ++s) {
    EXPECT_EQ(flipped.result.fitness[s], exact.result.fitness[0]);  // the walk and its score are untouched
    EXPECT_EQ(flipped.rollouts[s].final_qpos, exact.rollouts[0].final_qpos);
  }
}

TEST(LocomotionSensorNoise, MotorsAndPhysicsChangeTheRollout) {
  const std::string base = "{name: walker, episode_length: 60, initial_state_noise: 0";
  const auto plain_task = make(base + "}");
  const Rollouts exact = run(*plain_task, 1);
  for (const char* source :
       {"actuator_torque: 2.0", "actuator_gain: 0.05", "friction_scale: [0.8, 1.2]", "mass_scale: [0.9, 1.1]"}) {
    SCOPED_TRACE(source);
    const auto task = make(base + ", sensor_noise: {" + source + "}}");
    LocomotionWorker worker(*task);
    const EvaluationResult a = worker.evaluate(7, fixed_genotype(*task), 2, 11);
    const std::vector<RolloutInfo> info = worker.last_rollouts();
    const EvaluationResult b = worker.evaluate(7, fixed_genotype(*task), 2, 11);  // the model copy restores
    ASSERT_TRUE(a.ok && b.ok) << a.error << b.error;
    EXPECT_EQ(a.fitness, b.fitness);
    EXPECT_EQ(info[1].final_qpos, worker.last_rollouts()[1].final_qpos);
    EXPECT_NE(info[0].final_qpos, exact.rollouts[0].final_qpos);
    EXPECT_NE(info[0].final_qpos, info[1].final_qpos);
    for (const RolloutInfo& i : info) {
      EXPECT_GE(i.friction_scale, 0.8);
      EXPECT_LE(i.friction_scale, 1.2);
      for (double m : i.mass_scales) EXPECT_TRUE(m >= 0.9 && m <= 1.1) << m;
      for (double g : i.gains) EXPECT_TRUE(g >= 0.85 && g <= 1.15) << g;
    }
  }
  // The shared model was never changed: the plain task still gives its bits.
  const Rollouts after = run(*plain_task, 1);
  EXPECT_EQ(after.result.fitness, exact.result.fitness);
  EXPECT_EQ(after.rollouts[0].final_qpos, exact.rollouts[0].final_qpos);
  // Torque noise needs plain joint motors (the noise goes through gear x gain): a filtered
  // actuator is refused at start, naming the key.
  std::ifstream in(resolve_model_path("walker.xml"));
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string motor = "<motor name=\"foot_left\" joint=\"foot_left_joint\"/>";  // stateful ones go last
  ASSERT_NE(xml.find(motor), std::string::npos);
  xml.replace(xml.find(motor), motor.size(),
              "<general name=\"foot_left\" joint=\"foot_left_joint\" dyntype=\"filter\" dynprm=\"0.1\" gear=\"100\"/>");
  const std::string path = (std::filesystem::temp_directory_path() / "eqd_filtered_walker.xml").string();
  std::ofstream(path) << xml;
  EXPECT_NO_THROW(make("{name: walker, model: " + path + "}"));
  try {
    make("{name: walker, model: " + path + ", sensor_noise: {actuator_torque: 1}}");
    ADD_FAILURE() << "a filtered actuator with torque noise was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("task.sensor_noise.actuator_torque"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(LocomotionSensorNoise, SamplesDependOnTheJobSeedAndIndexOnly) {
  for (const char* name : {"walker_sensor_noise", "ant_sensor_noise"}) {
    SCOPED_TRACE(name);
    const auto task = make(std::string("{name: ") + name + ", episode_length: 30}");
    const Vector g = fixed_genotype(*task);
    EvaluationResult in_thread;
    std::thread other([&] { in_thread = LocomotionWorker(*task).evaluate(4, g, 3, 55); });
    LocomotionWorker worker(*task);
    worker.evaluate(5, -g, 2, 56);
    const EvaluationResult here = worker.evaluate(4, g, 3, 55);
    other.join();
    ASSERT_TRUE(here.ok) << here.error;
    EXPECT_EQ(here.fitness, in_thread.fitness);
    EXPECT_EQ(here.descriptors, in_thread.descriptors);
    EXPECT_NE(here.fitness[0], here.fitness[1]);
    const EvaluationResult one = LocomotionWorker(*task).evaluate(4, g, 1, 55);
    EXPECT_EQ(one.fitness[0], here.fitness[0]);
  }
}

TEST(NamedSensorNoiseTasks, RegisteredWithFilesHoldingTheBuiltInDefaults) {
  const std::vector<std::string> names = task_names();
  for (const char* name : {"walker_sensor_noise", "ant_sensor_noise"}) {
    SCOPED_TRACE(name);
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end());
    const YAML::Node file = load_yaml_file(config_directory() + "/tasks/" + name + ".yaml")["task"];
    const LocomotionConfig from_file = LocomotionConfig::from_yaml(file, "task");
    const LocomotionConfig built_in = LocomotionConfig::defaults_for(name);
    EXPECT_EQ(from_file.sensor_noise, built_in.sensor_noise);
    EXPECT_TRUE(built_in.sensor_noise.observation_on());
    EXPECT_TRUE(built_in.sensor_noise.trajectory_on());
    EXPECT_TRUE(built_in.sensor_noise.measurement_on());
    // Everything else is the base task's definition.
    const std::string base = std::string(name).substr(0, std::string(name).find('_'));
    const LocomotionConfig paper = LocomotionConfig::defaults_for(base);
    EXPECT_FALSE(paper.sensor_noise.any());
    EXPECT_EQ(built_in.hidden_layers, paper.hidden_layers);
    EXPECT_EQ(built_in.initial_state_noise, paper.initial_state_noise);
    EXPECT_EQ(built_in.cells_per_dimension, paper.cells_per_dimension);
    EXPECT_EQ(built_in.fitness_offset_per_step, paper.fitness_offset_per_step);
    EXPECT_EQ(from_file.episode_length, paper.episode_length);
    const auto task = make(std::string("{name: ") + name + "}");
    EXPECT_EQ(task->spec().name, name);
    EXPECT_EQ(task->spec().genotype.dimension(), make("{name: " + base + "}")->spec().genotype.dimension());
  }
  EXPECT_EQ(LocomotionConfig::defaults_for("walker_sensor_noise").sensor_noise.pose_measurement,
            PoseMeasurement::kTracking);
  EXPECT_EQ(LocomotionConfig::defaults_for("ant_sensor_noise").sensor_noise.pose_measurement,
            PoseMeasurement::kOdometry);
  // The ant's descriptor reads no contacts, so contact_flip is not one of its keys.
  EXPECT_THROW(make("{name: ant, sensor_noise: {contact_flip: 0.1}}"), std::invalid_argument);
}

}  // namespace
}  // namespace eqd
