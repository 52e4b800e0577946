// The `pga` variation inside Extract-QD (PGA-ME, EPGA): transitions recorded by the MuJoCo
// workers, their validation, the offspring split, determinism, checkpoints, configuration.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/mujoco/locomotion.hpp"

namespace eqd {
namespace {

// A walker small enough for unit tests: 4 hidden units, 30 control steps, 4 x 4 cells.
YAML::Node small_walker() {
  return YAML::Load(
      "{name: walker, hidden_layers: [4], episode_length: 30, cells_per_dimension: [4, 4], initial_state_noise: 0.05}");
}

// PGA-ME with a TD3 small enough to train in milliseconds.
YAML::Node small_pga(const std::string& extraction = "none") {
  YAML::Node a = YAML::Load(
      "{name: pga_test, sampling_size: 16, samples: 1, depth: 2, variation: {type: pga, sigma_iso: 0.005, "
      "sigma_line: 0.05, policy_gradient: {batch_size: 32, replay_buffer_size: 5000, critic_hidden_layers: [16], "
      "critic_training_steps: 6, pg_training_steps: 3}}}");
  a["extraction"]["type"] = extraction;
  if (extraction == "random_exponential") a["extraction"]["proportion"] = 0.25;
  return a;
}

Experiment small_experiment(const YAML::Node& algorithm, std::uint64_t seed = 3) {
  YAML::Node root(YAML::NodeType::Map);
  root["algorithm"] = YAML::Clone(algorithm);
  root["task"] = small_walker();
  root["run"] = YAML::Load("{generations: 3, reevaluations: 2, threads: 1}");
  root["run"]["seed"] = seed;
  return experiment_from_tree(root);
}

// Runs `generations` generations of `algorithm` on `evaluator`.
void run_generations(ExtractQD& algorithm, Evaluator& evaluator, int generations) {
  for (int g = 0; g < generations; ++g) {
    const std::vector<Job> jobs = algorithm.ask();
    std::vector<EvaluationResult> results = evaluator.evaluate(jobs);
    for (const TellOutcome& o : algorithm.tell(std::move(results))) ASSERT_FALSE(o.rejected()) << o.reason;
  }
}

// The archive at full depth (17 digits) and the greedy actor's bits: equal exactly when two runs
// agree. (The checkpoint bytes would not do: torch's archive format orders its records freely.)
std::string archive_bytes(const ExtractQD& algorithm) {
  const std::string path = ::testing::TempDir() + "pga_archive.csv";
  write_archive_csv(path, algorithm.container());
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  if (algorithm.learner()) {
    const Vector greedy = algorithm.learner()->greedy_actor();
    text.write(reinterpret_cast<const char*>(greedy.data()),
               static_cast<std::streamsize>(greedy.size() * sizeof(double)));
  }
  return text.str();
}

std::string checkpoint_bytes(const ExtractQD& algorithm) {
  std::ostringstream out;
  algorithm.write_state(out);
  return out.str();
}

TEST(PgaAlgorithm, JobsAskForTransitionsAndTheLearnerReceivesEveryStep) {
  const Experiment e = small_experiment(small_pga());
  ExtractQD algorithm(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator evaluator(e.task, 1);
  const std::vector<Job> jobs = algorithm.ask();
  ASSERT_EQ(jobs.size(), 16u);
  for (const Job& j : jobs) EXPECT_TRUE(j.record_transitions);
  std::vector<EvaluationResult> results = evaluator.evaluate(jobs);
  std::size_t steps = 0;
  for (const EvaluationResult& r : results) {
    ASSERT_TRUE(r.ok) << r.error;
    ASSERT_EQ(r.trajectories.size(), 1u);
    steps += r.trajectories[0].steps;
  }
  EXPECT_GT(steps, 16u);
  algorithm.tell(std::move(results));
  ASSERT_NE(algorithm.learner(), nullptr);
  EXPECT_EQ(algorithm.learner()->buffer_size(), steps);
  EXPECT_EQ(algorithm.last_training().critic_steps, 6u);  // steps >= batch_size 32
}

TEST(PgaAlgorithm, OffspringSplitIntoGeneticGradientAndTheGreedyActor) {
  const Experiment e = small_experiment(small_pga());
  ExtractQD algorithm(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator evaluator(e.task, 1);
  run_generations(algorithm, evaluator, 1);
  const Vector greedy = e.task->spec().genotype.clip(algorithm.learner()->greedy_actor());
  const std::vector<Job> jobs = algorithm.ask();
  ASSERT_EQ(jobs.size(), 16u);
  // floor(0.5 x 16) = 8 iso+line-DD children, 7 policy-gradient children, then the greedy actor.
  EXPECT_EQ(jobs.back().genotype, greedy);
  std::size_t equal_to_greedy = 0;
  for (const Job& j : jobs) equal_to_greedy += j.genotype == greedy ? 1 : 0;
  EXPECT_EQ(equal_to_greedy, 1u);
  // Policy-gradient children are not copies of an archived parent: the gradient steps moved them.
  for (std::size_t i = 8; i < 15; ++i) {
    double nearest = 1e300;
    for (const auto& cell : algorithm.container().cells())
      for (const auto& who : cell) nearest = std::min(nearest, (who->genotype - jobs[i].genotype).norm());
    EXPECT_GT(nearest, 0.0) << i;
  }
}

TEST(PgaAlgorithm, MalformedTransitionsAreRejectedWithAReason) {
  const Experiment e = small_experiment(small_pga());
  ExtractQD algorithm(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator evaluator(e.task, 1);
  const std::vector<Job> jobs = algorithm.ask();
  const std::vector<EvaluationResult> good = evaluator.evaluate(jobs);
  auto with = [&](std::size_t k, auto change) {
    EvaluationResult r = good[k];
    change(r);
    return r;
  };
  struct Case {
    EvaluationResult result;
    const char* reason_part;
  };
  const std::vector<Case> cases = {
      {with(0, [](EvaluationResult& r) { r.trajectories.clear(); }), "got 0 trajectories"},
      {with(1, [](EvaluationResult& r) { r.trajectories.push_back(r.trajectories[0]); }), "got 2 trajectories"},
      {with(2, [](EvaluationResult& r) { r.trajectories[0].observations.pop_back(); }), "observation values"},
      {with(3, [](EvaluationResult& r) { r.trajectories[0].actions.push_back(0.f); }), "action values"},
      {with(4, [](EvaluationResult& r) { r.trajectories[0].rewards[0] = std::nanf(""); }), "non-finite reward"},
      {with(5, [](EvaluationResult& r) { r.trajectories[0].steps = 0; }), "no steps"},
  };
  for (const Case& c : cases) {
    const auto out = algorithm.tell({c.result});
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].status, TellStatus::kMalformedTransitions) << c.reason_part;
    EXPECT_NE(out[0].reason.find(c.reason_part), std::string::npos) << out[0].reason;
  }
  EXPECT_EQ(algorithm.rejection_counts().at(TellStatus::kMalformedTransitions), cases.size());
  // Nothing was lost: the good results still close the generation.
  std::vector<EvaluationResult> all = good;
  for (const TellOutcome& o : algorithm.tell(std::move(all))) EXPECT_FALSE(o.rejected()) << o.reason;
  EXPECT_FALSE(algorithm.generation_open());
}

TEST(PgaAlgorithm, TransitionsOnAJobThatDidNotAskForThemAreRejected) {
  YAML::Node plain = small_pga();
  plain["variation"] = YAML::Load("{type: iso_line_dd}");
  const Experiment e = small_experiment(plain);
  ExtractQD algorithm(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator evaluator(e.task, 1);
  const std::vector<Job> jobs = algorithm.ask();
  EXPECT_FALSE(jobs[0].record_transitions);
  EvaluationResult r = evaluator.evaluate({jobs[0]})[0];
  EXPECT_TRUE(r.trajectories.empty());
  r.trajectories.resize(1);
  const auto out = algorithm.tell({r});
  EXPECT_EQ(out[0].status, TellStatus::kMalformedTransitions);
  EXPECT_NE(out[0].reason.find("did not ask"), std::string::npos) << out[0].reason;
}

TEST(PgaAlgorithm, SameSeedSameArchiveWhateverTheThreadCount) {
  const Experiment e = small_experiment(small_pga("random_exponential"));
  ExtractQD one(e.algorithm, e.task->spec(), e.run.seed);
  ExtractQD two(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator evaluator_one(e.task, 1);
  Evaluator evaluator_two(e.task, 2);
  run_generations(one, evaluator_one, 3);
  run_generations(two, evaluator_two, 3);
  EXPECT_GT(one.last_metrics().extracted, 0u);
  EXPECT_EQ(archive_bytes(one), archive_bytes(two));
  const Experiment other = small_experiment(small_pga("random_exponential"), 4);
  ExtractQD different(other.algorithm, other.task->spec(), other.run.seed);
  run_generations(different, evaluator_one, 3);
  EXPECT_NE(archive_bytes(one), archive_bytes(different));
}

TEST(PgaAlgorithm, ACheckpointCarriesTheLearner) {
  const Experiment e = small_experiment(small_pga("random_exponential"));
  Evaluator evaluator(e.task, 1);
  ExtractQD straight(e.algorithm, e.task->spec(), e.run.seed);
  run_generations(straight, evaluator, 2);
  const std::string state = checkpoint_bytes(straight);
  ExtractQD resumed(e.algorithm, e.task->spec(), e.run.seed);
  std::istringstream in(state);
  resumed.read_state(in);
  EXPECT_EQ(resumed.learner()->buffer_size(), straight.learner()->buffer_size());
  run_generations(straight, evaluator, 2);
  run_generations(resumed, evaluator, 2);
  EXPECT_EQ(archive_bytes(straight), archive_bytes(resumed));
  // A checkpoint without the learner does not load into a pga run.
  YAML::Node plain = small_pga();
  plain["variation"] = YAML::Load("{type: iso_line_dd}");
  const Experiment p = small_experiment(plain);
  ExtractQD without(p.algorithm, p.task->spec(), p.run.seed);
  std::istringstream plain_state(checkpoint_bytes(without));
  ExtractQD fresh(e.algorithm, e.task->spec(), e.run.seed);
  EXPECT_THROW(fresh.read_state(plain_state), std::runtime_error);
}

TEST(PgaAlgorithm, TaskWithoutANeuralControllerIsRefused) {
  YAML::Node root(YAML::NodeType::Map);
  root["algorithm"] = small_pga();
  root["task"] = YAML::Load("{name: arm_fitness_noise}");
  try {
    const Experiment e = experiment_from_tree(root);
    ExtractQD algorithm(e.algorithm, e.task->spec(), 1);
    FAIL() << "pga on the arm was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("neural-network controller"), std::string::npos) << error.what();
  }
}

TEST(PgaAlgorithm, ConfigurationErrorsNameTheKey) {
  auto message = [](const std::string& variation) {
    try {
      algorithm_config_from_yaml(YAML::Load("{variation: " + variation + "}"));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(
      message("{type: pga, policy_gradient: {batch_sise: 3}}").find("algorithm.variation.policy_gradient.batch_sise"),
      std::string::npos);
  EXPECT_NE(message("{type: pga, policy_gradient: {inject_greedy_actor: maybe}}").find("true or false"),
            std::string::npos);
  EXPECT_NE(
      message("{type: pga, policy_gradient: {critic_hidden_layers: [256, x]}}").find("critic_hidden_layers' entry 1"),
      std::string::npos);
  EXPECT_NE(
      message("{type: pga, policy_gradient: {batch_size: 512, replay_buffer_size: 100}}").find("replay_buffer_size"),
      std::string::npos);
  EXPECT_NE(message("{type: pga, policy_gradient: {discount: 1.5}}").find("discount"), std::string::npos);
  EXPECT_NE(message("{type: iso_line_dd, policy_gradient: {}}").find("unknown config key"), std::string::npos);
  const AlgorithmConfig c = algorithm_config_from_yaml(YAML::Load(
      "{variation: {type: pga, policy_gradient: {critic_hidden_layers: [32, 16], inject_greedy_actor: false}}}"));
  EXPECT_EQ(c.variation.policy_gradient.critic_hidden_layers, (std::vector<int>{32, 16}));
  EXPECT_FALSE(c.variation.policy_gradient.inject_greedy_actor);
}

TEST(PgaAlgorithm, ForVariationSectionsApplyOnlyToTheirVariation) {
  const char* overlay =
      "{algorithm: {sampling_size: 16}, for_variation: {pga: {algorithm: {variation: {policy_gradient: "
      "{pg_training_steps: 7}}}}}}";
  for (const std::string variation : {"pga", "iso_line_dd"}) {
    YAML::Node root = YAML::Load(overlay);
    root["algorithm"]["variation"]["type"] = variation;
    root["task"] = small_walker();
    const Experiment e = experiment_from_tree(root);
    EXPECT_FALSE(e.root["for_variation"]) << "the resolved tree keeps no for_variation";
    EXPECT_EQ(e.algorithm.variation.policy_gradient.pg_training_steps, variation == "pga" ? 7u : 100u);
  }
  YAML::Node bad = YAML::Load("{for_variation: {pga: {algorithm: {}, sampling: 3}}}");
  EXPECT_THROW(experiment_from_tree(bad), std::invalid_argument);
}

TEST(PgaAlgorithm, WalkerTrajectoryMatchesItsRollout) {
  const auto task = make_task(small_walker(), "task");
  ASSERT_TRUE(task->spec().policy.defined());
  EXPECT_EQ(task->spec().policy.observation_size, 17);
  EXPECT_EQ(task->spec().policy.action_size, 6);
  auto worker = task->make_worker();
  Rng rng(5);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  Job job;
  job.id = 1;
  job.genotype = Vector(static_cast<Eigen::Index>(task->spec().genotype.dimension()));
  for (Eigen::Index i = 0; i < job.genotype.size(); ++i) job.genotype[i] = u(rng);
  job.samples = 2;
  job.noise_seed = 77;
  const EvaluationResult plain = worker->evaluate(job);
  job.record_transitions = true;
  const EvaluationResult recorded = worker->evaluate(job);
  ASSERT_TRUE(recorded.ok) << recorded.error;
  EXPECT_TRUE(plain.trajectories.empty());
  EXPECT_EQ(plain.fitness, recorded.fitness);  // recording never changes the rollout
  ASSERT_EQ(recorded.trajectories.size(), 2u);
  const auto& rollouts = dynamic_cast<const LocomotionWorker&>(*worker).last_rollouts();
  for (std::size_t s = 0; s < 2; ++s) {
    const Trajectory& t = recorded.trajectories[s];
    EXPECT_EQ(check_trajectory(t, task->spec().policy), "");
    EXPECT_EQ(t.steps, rollouts[s].control_steps);
    EXPECT_EQ(t.terminated, rollouts[s].terminated);
    double total = 0.0;
    for (float r : t.rewards) total += r;
    EXPECT_NEAR(total, recorded.fitness[s], 1e-4 * std::max(1.0, std::abs(total)));
    for (float a : t.actions) EXPECT_LE(std::abs(a), 1.0f);  // tanh outputs
  }
  // The request held for that job only.
  EXPECT_TRUE(worker->evaluate(job.id, job.genotype, job.samples, job.noise_seed).trajectories.empty());
  // The two samples start from different perturbed joint states (observation 2: the right thigh
  // angle) on the same unperturbed root (observation 0: the torso height), as Brax resets.
  EXPECT_EQ(recorded.trajectories[0].observations[0], recorded.trajectories[1].observations[0]);
  EXPECT_NE(recorded.trajectories[0].observations[2], recorded.trajectories[1].observations[2]);
}

TEST(PgaAlgorithm, TasksWithoutTransitionsFailTheJobInsteadOfCrashing) {
  const auto arm = make_task(YAML::Load("{name: arm_fitness_noise}"), "task");
  auto worker = arm->make_worker();
  Job job;
  job.id = 9;
  job.genotype = Vector::Zero(static_cast<Eigen::Index>(arm->spec().genotype.dimension()));
  job.record_transitions = true;
  const EvaluationResult r = worker->evaluate(job);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error.find("cannot record transitions"), std::string::npos) << r.error;
}

}  // namespace
}  // namespace eqd
