// Checkpoint checksums: every damaged byte of a checkpoint is refused as damage, never loaded and
// never mistaken for another configuration; an intact file of another configuration says so.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "extract_qd/runner/checkpoint.hpp"
#include "extract_qd/runner/experiment.hpp"

namespace eqd {
namespace {

namespace fs = std::filesystem;

// A small run (16 cells, S = 16) so that every byte of its checkpoint can be flipped in seconds.
Experiment tiny(const std::string& output, std::uint64_t seed = 5) {
  return compose_experiment(
      {"arm_fitness_noise",
       "eme",
       "",
       {"run.seed=" + std::to_string(seed), "run.generations=3", "run.output=" + output, "task.cells_per_dimension=4",
        "algorithm.sampling_size=16", "algorithm.depth=2", "algorithm.sample_buffer_size=4"}});
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void spit(const std::string& path, const std::string& data) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data.data(), static_cast<std::streamsize>(data.size()));
}

class CheckpointFuzz : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("eqd_ckpt_fuzz_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    experiment_ = tiny((dir_ / "run").string());
    ExtractQD a(experiment_.algorithm, experiment_.task->spec(), experiment_.run.seed);
    Evaluator evaluator(experiment_.task, 1);
    const RunOutput out = run_in_process(experiment_, a, evaluator);
    output_ = out;
    save_run_checkpoint(experiment_, a, out);
    path_ = checkpoint_path(experiment_);
    data_ = slurp(path_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  Experiment experiment_;
  RunOutput output_;
  std::string path_;
  std::string data_;
};

TEST_F(CheckpointFuzz, TheIntactFileLoads) {
  ExtractQD b(experiment_.algorithm, experiment_.task->spec(), experiment_.run.seed);
  CheckpointHistory h;
  load_checkpoint(path_, b, h, experiment_fingerprint(experiment_));
  EXPECT_EQ(b.generation(), 3u);
  EXPECT_EQ(h.rejected_results, 0u);
  EXPECT_EQ(h.metrics.size(), 3u);
}

TEST_F(CheckpointFuzz, EveryFlippedBytePositionIsRefusedAsDamaged) {
  ASSERT_GT(data_.size(), 1000u);
  ASSERT_LT(data_.size(), 200000u) << "the fuzzed checkpoint should stay small";
  const std::string damaged = (dir_ / "damaged.eqd").string();
  const std::string fingerprint = experiment_fingerprint(experiment_);
  std::size_t refused = 0;
  // A refused checkpoint must leave the optimiser untouched, so one fresh optimiser serves all.
  ExtractQD b(experiment_.algorithm, experiment_.task->spec(), experiment_.run.seed);
  for (std::size_t pos = 0; pos < data_.size(); ++pos) {
    std::string copy = data_;
    copy[pos] = static_cast<char>(copy[pos] ^ (1 << (pos % 8)));  // one bit, a different one per position
    spit(damaged, copy);
    CheckpointHistory h;
    try {
      load_checkpoint(damaged, b, h, fingerprint);
      ADD_FAILURE() << "a checkpoint with byte " << pos << " of " << data_.size() << " flipped was accepted";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      if (what.find("is damaged") == std::string::npos) ADD_FAILURE() << "byte " << pos << ": " << what;
      ++refused;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "byte " << pos << " refused, but not as damage: " << e.what();
    }
    EXPECT_EQ(b.generation(), 0u) << "byte " << pos << ": the optimiser was changed by a refused checkpoint";
    if (::testing::Test::HasFailure()) break;  // one readable failure, not thousands
  }
  EXPECT_EQ(refused, data_.size());
  RecordProperty("checkpoint_bytes", static_cast<int>(data_.size()));
}

TEST_F(CheckpointFuzz, TruncatedAndExtendedFilesAreDamaged) {
  const std::string damaged = (dir_ / "damaged.eqd").string();
  for (std::size_t keep : {std::size_t{0}, std::size_t{7}, std::size_t{40}, data_.size() / 2, data_.size() - 1}) {
    spit(damaged, data_.substr(0, keep));
    ExtractQD b(experiment_.algorithm, experiment_.task->spec(), experiment_.run.seed);
    CheckpointHistory h;
    try {
      load_checkpoint(damaged, b, h, experiment_fingerprint(experiment_));
      ADD_FAILURE() << "a checkpoint cut to " << keep << " bytes was accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("is damaged"), std::string::npos) << e.what();
    }
  }
  spit(damaged, data_ + "x");
  ExtractQD b(experiment_.algorithm, experiment_.task->spec(), experiment_.run.seed);
  CheckpointHistory h;
  EXPECT_THROW(load_checkpoint(damaged, b, h, experiment_fingerprint(experiment_)), std::runtime_error);
}

TEST_F(CheckpointFuzz, AnIntactFileOfAnotherConfigurationIsNotCalledDamaged) {
  const Experiment other = tiny((dir_ / "other").string(), 6);
  ExtractQD b(other.algorithm, other.task->spec(), other.run.seed);
  CheckpointHistory h;
  try {
    load_checkpoint(path_, b, h, experiment_fingerprint(other));
    FAIL() << "a checkpoint of another seed was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("different configuration"), std::string::npos) << what;
    EXPECT_EQ(what.find("damaged"), std::string::npos) << what;
  }
}

TEST_F(CheckpointFuzz, AnOlderFormatIsReportedAsAnotherVersion) {
  // A version-5 header on a body whose checksum does not fit version 5's rules either: the
  // message names both possibilities (the byte alone cannot tell an old file from damage).
  std::string old = data_;
  old[7] = '5';
  old[10] = static_cast<char>(old[10] ^ 1);
  const std::string path = (dir_ / "old.eqd").string();
  spit(path, old);
  ExtractQD b(experiment_.algorithm, experiment_.task->spec(), experiment_.run.seed);
  CheckpointHistory h;
  try {
    load_checkpoint(path, b, h, experiment_fingerprint(experiment_));
    FAIL() << "a version-5 checkpoint was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("format version 5"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace eqd
