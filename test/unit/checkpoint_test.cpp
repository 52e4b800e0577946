// Checkpoints: a resumed run reaches the uninterrupted run's archive; bad files are refused.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/runner/checkpoint.hpp"
#include "extract_qd/runner/experiment.hpp"

namespace eqd {
namespace {

namespace fs = std::filesystem;

Experiment arm_eme(std::uint64_t generations, const std::string& output) {
  return compose_experiment(
      {"arm_descriptor_noise",
       "eme",
       "",
       {"run.seed=11", "run.generations=" + std::to_string(generations), "run.output=" + output}});
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() / ("eqd_ckpt_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                                     "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(CheckpointTest, ResumedRunEqualsUninterruptedRun) {
  const Experiment full = arm_eme(40, (dir_ / "full").string());
  ExtractQD a(full.algorithm, full.task->spec(), full.run.seed);
  Evaluator ea(full.task, 2);
  const RunOutput full_out = run_in_process(full, a, ea);
  write_outputs(full.run.output, full, a, full_out);

  Experiment half = arm_eme(15, (dir_ / "half").string());
  half.run.checkpoint_every = 15;
  ExtractQD b(half.algorithm, half.task->spec(), half.run.seed);
  Evaluator eb(half.task, 1);
  run_in_process(half, b, eb);
  ASSERT_TRUE(fs::exists(checkpoint_path(half)));

  Experiment rest = arm_eme(40, (dir_ / "rest").string());
  rest.run.resume_from = checkpoint_path(half);
  ExtractQD c(rest.algorithm, rest.task->spec(), rest.run.seed);
  RunOutput resumed = resume_if_requested(rest, c);
  EXPECT_EQ(c.generation(), 15u);
  EXPECT_EQ(resumed.history.size(), 15u);
  Evaluator ec(rest.task, 2);
  const RunOutput rest_out = run_in_process(rest, c, ec, {}, std::move(resumed));
  write_outputs(rest.run.output, rest, c, rest_out);

  EXPECT_EQ(c.evaluations(), a.evaluations());
  EXPECT_EQ(read(full.run.output + "/archive.csv"), read(rest.run.output + "/archive.csv"));
  EXPECT_DOUBLE_EQ(rest_out.corrected.qd_score, full_out.corrected.qd_score);
  ASSERT_EQ(rest_out.history.size(), 40u);
  for (std::size_t g = 0; g < 40; ++g) {
    EXPECT_EQ(rest_out.history[g].evaluations, full_out.history[g].evaluations) << g;
    EXPECT_DOUBLE_EQ(rest_out.history[g].illusory_qd_score, full_out.history[g].illusory_qd_score) << g;
  }
}

TEST_F(CheckpointTest, RefusesAnotherConfigurationADamagedFileAndAnOpenGeneration) {
  Experiment e = arm_eme(5, (dir_ / "run").string());
  ExtractQD a(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator ev(e.task, 1);
  const RunOutput out = run_in_process(e, a, ev);
  save_run_checkpoint(e, a, out);
  const std::string path = checkpoint_path(e);

  // Another seed: refused, naming the mismatch.
  Experiment other = compose_experiment({"arm_descriptor_noise", "eme", "", {"run.seed=12", "run.output=x"}});
  ExtractQD b(other.algorithm, other.task->spec(), other.run.seed);
  CheckpointHistory h;
  try {
    load_checkpoint(path, b, h, experiment_fingerprint(other));
    FAIL() << "a checkpoint of another seed was accepted";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("different configuration"), std::string::npos);
  }

  // Truncated: a clear error, not a crash.
  const std::string data = read(path);
  const std::string cut = (dir_ / "cut.eqd").string();
  std::ofstream(cut, std::ios::binary) << data.substr(0, data.size() / 2);
  ExtractQD c(e.algorithm, e.task->spec(), e.run.seed);
  try {
    load_checkpoint(cut, c, h, experiment_fingerprint(e));
    FAIL() << "a truncated checkpoint was accepted";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("damaged"), std::string::npos);
  }

  // Not a checkpoint at all, and a missing file.
  const std::string junk = (dir_ / "junk.eqd").string();
  std::ofstream(junk) << "hello";
  ExtractQD d(e.algorithm, e.task->spec(), e.run.seed);
  EXPECT_THROW(load_checkpoint(junk, d, h, experiment_fingerprint(e)), std::runtime_error);
  EXPECT_THROW(load_checkpoint((dir_ / "missing.eqd").string(), d, h, experiment_fingerprint(e)), std::runtime_error);

  // Mid-generation: refused.
  ExtractQD f(e.algorithm, e.task->spec(), e.run.seed);
  f.ask();
  EXPECT_THROW(save_checkpoint((dir_ / "open.eqd").string(), f, {}, experiment_fingerprint(e)), std::logic_error);
}

TEST(Fingerprint, IgnoresKeyOrderAndNumberSpellingButNotValues) {
  YAML::Node a = YAML::Load("{b: 0.50, a: {y: 1, x: [1, 2]}}");
  YAML::Node b = YAML::Load("{a: {x: [1, 2], y: 1.0}, b: 0.5}");
  YAML::Node c = YAML::Load("{a: {x: [1, 2], y: 1}, b: 0.6}");
  EXPECT_EQ(canonical_yaml(a), canonical_yaml(b));
  EXPECT_NE(canonical_yaml(a), canonical_yaml(c));
  // canonical_yaml must not reorder the tree it reads.
  EXPECT_EQ(a.begin()->first.as<std::string>(), "b");
}

}  // namespace
}  // namespace eqd
