#pragma once
// Composing an experiment from YAML and running it in one process.
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/runner/checkpoint.hpp"
#include "extract_qd/core/metrics.hpp"
#include "extract_qd/runner/thread_pool.hpp"
#include "extract_qd/tasks/task.hpp"

namespace eqd {

// Directory holding algorithms/ and tasks/ YAML: $EXTRACT_QD_CONFIG_DIR, else the package's config/.
std::string config_directory();

struct ExperimentRequest {
  std::string task;                    // config/tasks/<task>.yaml
  std::string algorithm;               // config/algorithms/<algorithm>.yaml
  std::string config_file;             // optional overlay
  std::vector<std::string> overrides;  // KEY=VALUE, applied last
};

struct Experiment {
  YAML::Node root;  // the merged tree: algorithm, task, run
  AlgorithmConfig algorithm;
  RunConfig run;
  std::shared_ptr<Task> task;
};

// Loads preset and task files, overlays the config file and overrides, validates every section.
Experiment compose_experiment(const ExperimentRequest& request);
// Identifies what a checkpoint may be resumed into: algorithm and task sections and the seed.
std::string experiment_fingerprint(const Experiment& experiment);
std::string checkpoint_path(const Experiment& experiment);  // OUTPUT/checkpoint.eqd

// Validates an already merged tree (used by the ROS nodes on rosparam contents too). Resource
// limits (limits.hpp) are checked before the task and the optimiser allocate anything.
Experiment experiment_from_tree(YAML::Node root);

// The task of a `task` section, as every process of a run builds it (eqd_run, the nodes,
// eqd_replay): a task plugin's when the section has `plugin` (tasks/plugin.hpp). Besides the
// task's own keys it takes two hooks: `debug_mujoco_error_above: X` makes every evaluation of a
// genotype whose gene 0 exceeds X raise a MuJoCo error (mju_error) inside the rollout, as a
// genotype that breaks the simulator would (MuJoCo tasks only); `debug_delay_per_job: S` makes
// every job take S seconds more (benchmarks).
std::unique_ptr<Task> make_experiment_task(const YAML::Node& section, const std::string& prefix = "task");

// Evaluates jobs in parallel with one task worker per thread.
class Evaluator {
 public:
  Evaluator(std::shared_ptr<const Task> task, std::size_t threads);
  std::vector<EvaluationResult> evaluate(const std::vector<Job>& jobs);
  std::size_t threads() const { return pool_.size(); }

 private:
  std::shared_ptr<const Task> task_;
  ThreadPool pool_;
  std::vector<std::unique_ptr<TaskWorker>> workers_;
};

// One job of R samples per top-layer elite, seeded from (run seed, elite id).
std::vector<Job> corrected_archive_jobs(const GridContainer& container, std::uint64_t reevaluations,
                                        std::uint64_t run_seed);
// Fills each entry's corrected fitness and descriptor: the median over R samples of the result
// aligned with it (a failed re-evaluation drops the entry), or the task's ground truth when
// `reevaluations` is null. Then inserts them into an empty depth-1 grid.
CorrectedArchive correct_entries(std::vector<CorrectedEntry> entries, const GridGeometry& geometry, const Task& task,
                                 const std::vector<EvaluationResult>* reevaluations);
CorrectedArchive correct_archive(const GridContainer& container, const Task& task,
                                 const std::vector<EvaluationResult>* reevaluations);

// The run's corrected archive computed here: ground truth where the task has one, else R
// re-evaluations of each top-layer elite on `evaluator` (eqd_run and eqd_replay).
CorrectedArchive correct_in_process(const Experiment& experiment, const GridContainer& container, Evaluator& evaluator);

struct RunProgress {
  const GenerationMetrics& metrics;
  std::uint64_t generations_total;
  double elapsed_s;
};

struct RunOutput {
  std::vector<GenerationMetrics> history;
  std::vector<double> elapsed_s;  // per generation, since the run first started
  CorrectedArchive corrected;
  double optimisation_s = 0.0;
  double correction_s = 0.0;
  std::uint64_t rejected_results = 0;
  double optimizer_busy_s = -1.0;  // optimizer node: its own work (ask, tell, dispatch), not waiting
  double optimizer_cpu_s = -1.0;   // optimizer node: CPU time of its process, every thread, while optimising
};

// Restores run.resume_from into a fresh `algorithm` when set; returns the history so far.
RunOutput resume_if_requested(const Experiment& experiment, ExtractQD& algorithm);

// Runs up to run.generations generations (checkpointing every run.checkpoint_every), then
// builds the corrected archive. `output` carries the history of a resumed run.
RunOutput run_in_process(const Experiment& experiment, ExtractQD& algorithm, Evaluator& evaluator,
                         const std::function<void(const RunProgress&)>& on_generation = {}, RunOutput output = {});

// Saves a checkpoint of `algorithm` and the history in `output` to checkpoint_path().
void save_run_checkpoint(const Experiment& experiment, const ExtractQD& algorithm, const RunOutput& output);

// How a run ended, written as DIR/status.json beside summary.json (atomically): "running" while
// it runs, then "ok" or "failed" with the exit code and the reason. Returns false if it could not
// be written.
struct RunStatus {
  std::string status;  // running | ok | failed
  int exit_code = 0;   // 0 ok, 2 bad configuration, 1 anything else
  std::string reason;
  std::uint64_t generations_done = 0;
  std::uint64_t generations = 0;
  std::string program;  // who wrote it (optimizer_node)
};
bool write_run_status(const std::string& directory, const RunStatus& status);

// Writes metrics.csv, summary.json, corrected_archive.csv and archive.csv (the illusory archive, full depth) into
// `directory` (created if needed).
void write_archive_csv(const std::string& path, const GridContainer& container);
void write_outputs(const std::string& directory, const Experiment& experiment, const ExtractQD& algorithm,
                   const RunOutput& output);

}  // namespace eqd
