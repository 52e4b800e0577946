#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/runner/experiment.hpp"

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "extract_qd/runner/limits.hpp"

#ifndef EXTRACT_QD_SOURCE_CONFIG_DIR
#define EXTRACT_QD_SOURCE_CONFIG_DIR "config"
#endif

namespace eqd {

std::string config_directory() {
  if (const char* env = std::getenv("EXTRACT_QD_CONFIG_DIR"); env && *env) return env;
  return EXTRACT_QD_SOURCE_CONFIG_DIR;
}

namespace {

std::string named_file(const std::string& kind, const std::string& name) {
  if (name.empty()) throw std::invalid_argument("no " + kind + " given");
  // A task file of another package (a task plugin's), given by its path.
  const std::string suffix = ".yaml";
  if (kind == "task" && name.size() > suffix.size() &&
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
    if (!std::filesystem::exists(name)) throw std::invalid_argument("task file '" + name + "' does not exist");
    return name;
  }
  if (name.find('/') != std::string::npos || name.find("..") != std::string::npos)
    throw std::invalid_argument(kind + " name '" + name + "' must be a plain name");
  const std::string dir = config_directory() + "/" + (kind == "task" ? "tasks" : "algorithms");
  const std::string path = dir + "/" + name + ".yaml";
  if (!std::filesystem::exists(path)) {
    std::string known;
    if (std::filesystem::is_directory(dir)) {
      for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        if (entry.path().extension() == ".yaml") known += (known.empty() ? "" : ", ") + entry.path().stem().string();
      }
    }
    throw std::invalid_argument("unknown " + kind + " '" + name + "': no " + path + " (known: " + known + ")");
  }
  return path;
}

}  // namespace

namespace {
// An overlay's `for_variation: {TYPE: {algorithm: ...}}` applies only when the algorithm's
// variation is TYPE (one reduced-budget file can tune pga_me's TD3 and still serve me). Applied
// and removed here, so the resolved tree (fingerprints, experiment_config, bags) never holds it.
void apply_variation_sections(YAML::Node root) {
  if (!root["for_variation"]) return;
  const YAML::Node sections = root["for_variation"];
  if (!sections.IsMap()) throw std::invalid_argument("config key 'for_variation' must map variation types to overlays");
  const YAML::Node& read_only = root;  // const lookups never insert keys
  const YAML::Node variation = read_only["algorithm"] ? read_only["algorithm"]["variation"] : YAML::Node();
  const std::string type = ConfigReader(variation, "algorithm.variation").string("type", "iso_line_dd");
  YAML::Node chosen;
  for (const auto& entry : sections) {
    const std::string name = entry.first.as<std::string>();
    ConfigReader section(entry.second, "for_variation." + name);
    section.reject_unknown({"algorithm", "task", "run"});
    if (name == type) chosen = entry.second;
  }
  root.remove("for_variation");
  if (chosen) merge_yaml(root, chosen);
}
}  // namespace

Experiment experiment_from_tree(YAML::Node root) {
  apply_variation_sections(root);
  ConfigReader top(root, "");
  top.reject_unknown({"algorithm", "task", "run"});
  Experiment e;
  e.root = root;
  e.algorithm = algorithm_config_from_yaml(root["algorithm"], "algorithm");
  e.run = run_config_from_yaml(root["run"], "run");
  // Refuse what cannot fit before anything is allocated: the task's own sizes first, then what
  // the run would hold (the archive, a generation, the corrected archive).
  const ResourceLimits limits = machine_limits();
  check_raw_limits(root, limits);
  e.task = make_experiment_task(root["task"], "task");
  check_experiment_limits(e, limits);
  // Refuse an impossible budget now, before any work.
  const GridGeometry geometry(e.task->spec().descriptor, e.task->spec().cells_per_dimension);
  plan_budget(e.algorithm, geometry.num_cells() * e.algorithm.depth);
  return e;
}

std::string experiment_fingerprint(const Experiment& experiment) {
  YAML::Node key(YAML::NodeType::Map);
  key["algorithm"] = experiment.root["algorithm"];
  key["task"] = experiment.root["task"];
  key["seed"] = experiment.run.seed;
  return canonical_yaml(key);
}

std::string checkpoint_path(const Experiment& experiment) { return experiment.run.output + "/checkpoint.eqd"; }

Experiment compose_experiment(const ExperimentRequest& request) {
  YAML::Node root(YAML::NodeType::Map);
  const std::string run_defaults = config_directory() + "/run_defaults.yaml";
  if (std::filesystem::exists(run_defaults)) merge_yaml(root, load_yaml_file(run_defaults));
  merge_yaml(root, load_yaml_file(named_file("algorithm", request.algorithm)));
  merge_yaml(root, load_yaml_file(named_file("task", request.task)));
  if (!request.config_file.empty()) merge_yaml(root, load_yaml_file(request.config_file));
  for (const std::string& assignment : request.overrides) apply_override(root, assignment);
  return experiment_from_tree(root);
}

Evaluator::Evaluator(std::shared_ptr<const Task> task, std::size_t threads)
    : task_(std::move(task)), pool_(resolve_thread_count(threads)) {
  for (std::size_t i = 0; i < pool_.size(); ++i) workers_.push_back(task_->make_worker());
}

std::vector<EvaluationResult> Evaluator::evaluate(const std::vector<Job>& jobs) {
  std::vector<EvaluationResult> results(jobs.size());
  pool_.parallel_for(jobs.size(), [&](std::size_t i, std::size_t slot) {
    try {
      results[i] = workers_[slot]->evaluate(jobs[i]);
    } catch (const std::exception& e) {
      results[i] = EvaluationResult{};
      results[i].job_id = jobs[i].id;
      results[i].ok = false;
      results[i].error = std::string("worker threw: ") + e.what();
    }
  });
  return results;
}

std::vector<Job> corrected_archive_jobs(const GridContainer& container, std::uint64_t reevaluations,
                                        std::uint64_t run_seed) {
  const std::uint64_t root = purpose_seed(run_seed, SeedPurpose::kReevaluation);
  std::vector<Job> jobs;
  for (std::size_t c = 0; c < container.cells().size(); ++c) {
    const Individual* top = container.top(c);
    if (!top) continue;
    Job job;
    job.id = jobs.size() + 1;
    job.genotype = top->genotype;
    job.samples = static_cast<std::uint32_t>(reevaluations);
    job.noise_seed = derive_seed(root, top->id);
    job.reevaluation = true;
    jobs.push_back(std::move(job));
  }
  return jobs;
}

CorrectedArchive correct_entries(std::vector<CorrectedEntry> entries, const GridGeometry& geometry, const Task& task,
                                 const std::vector<EvaluationResult>* reevaluations) {
  const std::size_t dim = task.spec().descriptor.dimension();
  if (reevaluations && reevaluations->size() != entries.size())
    throw std::invalid_argument("corrected archive: " + std::to_string(reevaluations->size()) +
                                " re-evaluation results for " + std::to_string(entries.size()) + " elites");
  std::vector<CorrectedEntry> kept;
  kept.reserve(entries.size());
  for (std::size_t k = 0; k < entries.size(); ++k) {
    CorrectedEntry& entry = entries[k];
    if (!reevaluations) {
      task.ground_truth(entry.genotype, entry.fitness, entry.descriptor);
    } else {
      const EvaluationResult& r = (*reevaluations)[k];
      if (!r.ok || r.fitness.empty() || r.descriptors.size() != r.fitness.size() * dim) continue;
      median_estimate(r.fitness, r.descriptors, dim, entry.fitness, entry.descriptor);
    }
    kept.push_back(std::move(entry));
  }
  return build_corrected_archive(kept, geometry, task.spec().fitness_offset);
}

CorrectedArchive correct_archive(const GridContainer& container, const Task& task,
                                 const std::vector<EvaluationResult>* reevaluations) {
  return correct_entries(top_layer_entries(container), container.geometry(), task, reevaluations);
}

CorrectedArchive correct_in_process(const Experiment& experiment, const GridContainer& container,
                                    Evaluator& evaluator) {
  if (experiment.task->has_ground_truth()) return correct_archive(container, *experiment.task, nullptr);
  const auto results =
      evaluator.evaluate(corrected_archive_jobs(container, experiment.run.reevaluations, experiment.run.seed));
  return correct_archive(container, *experiment.task, &results);
}

RunOutput resume_if_requested(const Experiment& experiment, ExtractQD& algorithm) {
  RunOutput out;
  if (experiment.run.resume_from.empty()) return out;
  CheckpointHistory history;
  load_checkpoint(experiment.run.resume_from, algorithm, history, experiment_fingerprint(experiment));
  out.history = std::move(history.metrics);
  out.elapsed_s = std::move(history.elapsed_s);
  out.rejected_results = history.rejected_results;
  return out;
}

void save_run_checkpoint(const Experiment& experiment, const ExtractQD& algorithm, const RunOutput& output) {
  std::filesystem::create_directories(experiment.run.output);
  save_checkpoint(checkpoint_path(experiment), algorithm,
                  CheckpointHistory{output.history, output.elapsed_s, output.rejected_results},
                  experiment_fingerprint(experiment));
}

RunOutput run_in_process(const Experiment& experiment, ExtractQD& algorithm, Evaluator& evaluator,
                         const std::function<void(const RunProgress&)>& on_generation, RunOutput output) {
  using Clock = std::chrono::steady_clock;
  RunOutput out = std::move(output);
  const double already = out.elapsed_s.empty() ? 0.0 : out.elapsed_s.back();
  const auto start = Clock::now();
  const auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  const std::uint64_t every = experiment.run.checkpoint_every;
  while (algorithm.generation() < experiment.run.generations) {
    const std::vector<Job>& jobs = algorithm.ask();
    std::vector<EvaluationResult> results = evaluator.evaluate(jobs);
    for (const TellOutcome& o : algorithm.tell(std::move(results))) out.rejected_results += o.rejected() ? 1 : 0;
    if (algorithm.awaiting_results()) throw std::logic_error("round did not close: some results were rejected");
    if (algorithm.generation_open()) continue;  // the sequential Adapt-ME's next round
    out.history.push_back(algorithm.last_metrics());
    out.elapsed_s.push_back(already + seconds_since(start));
    if (every > 0 && algorithm.generation() % every == 0) save_run_checkpoint(experiment, algorithm, out);
    if (on_generation) on_generation({out.history.back(), experiment.run.generations, out.elapsed_s.back()});
  }
  out.optimisation_s = already + seconds_since(start);

  const auto correction_start = Clock::now();
  out.corrected = correct_in_process(experiment, algorithm.container(), evaluator);
  out.correction_s = seconds_since(correction_start);
  return out;
}

}  // namespace eqd
