// eqd_run: the in-process runner. Same core objects as the ROS nodes, evaluations on a thread pool.
#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/external.hpp"

namespace {

const char* kUsage =
    "usage:\n"
    "  eqd_run --task TASK --algorithm PRESET [--config FILE] [--set KEY=VALUE ...] [--seed N]\n"
    "          [--generations G] [--sampling-size S] [--reevaluations R] [--threads T] [--output DIR]\n"
    "          [--checkpoint-every K] [--resume CHECKPOINT] [--quiet] [--print-config]\n"
    "  eqd_run --task TASK --evaluate G1,G2,... [--samples N] [--seed N] [--config FILE] [--set KEY=VALUE ...]\n"
    "\n"
    "Presets live in config/algorithms/, tasks in config/tasks/ (EXTRACT_QD_CONFIG_DIR overrides the folder);\n"
    "TASK may also be a task file's path (FILE.yaml), e.g. a task plugin's.\n"
    "--set overrides any configuration key, for example --set algorithm.depth=4 --set task.fitness_noise=0.2.\n"
    "Writes DIR/metrics.csv, DIR/summary.json and DIR/corrected_archive.csv.\n"
    "--print-config prints the resolved configuration and its fingerprint, and runs nothing.\n"
    "--evaluate prints the noise-free value (if the task has one) and one noisy sample as JSON; with\n"
    "--samples N also the N samples of one job (sample s depends only on the seed and s).\n"
    "Exit codes: 0 done, 2 bad configuration or arguments, 3 the budget cannot be met (e.g. AS on a\n"
    "container larger than the sampling size), 1 any other error.\n";

struct Arguments {
  eqd::ExperimentRequest request;
  std::vector<std::string> flag_overrides;  // from --seed etc., applied after --set
  std::string evaluate;
  std::string samples = "1";  // --evaluate: samples of the one job
  bool quiet = false;
  bool print_config = false;
};

Arguments parse(int argc, char** argv) {
  Arguments a;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      std::cout << kUsage;
      std::exit(0);
    }
    if (flag == "--quiet") {
      a.quiet = true;
      continue;
    }
    if (flag == "--print-config") {
      a.print_config = true;
      continue;
    }
    if (i + 1 >= argc) throw std::invalid_argument("option " + flag + " needs a value");
    const std::string value = argv[++i];
    if (flag == "--task")
      a.request.task = value;
    else if (flag == "--algorithm")
      a.request.algorithm = value;
    else if (flag == "--config")
      a.request.config_file = value;
    else if (flag == "--set")
      a.request.overrides.push_back(value);
    else if (flag == "--seed")
      a.flag_overrides.push_back("run.seed=" + value);
    else if (flag == "--generations")
      a.flag_overrides.push_back("run.generations=" + value);
    else if (flag == "--sampling-size")
      a.flag_overrides.push_back("algorithm.sampling_size=" + value);
    else if (flag == "--reevaluations")
      a.flag_overrides.push_back("run.reevaluations=" + value);
    else if (flag == "--threads")
      a.flag_overrides.push_back("run.threads=" + value);
    else if (flag == "--output")
      a.flag_overrides.push_back("run.output=" + value);
    else if (flag == "--checkpoint-every")
      a.flag_overrides.push_back("run.checkpoint_every=" + value);
    else if (flag == "--resume")
      a.flag_overrides.push_back("run.resume_from=" + value);
    else if (flag == "--evaluate")
      a.evaluate = value;
    else if (flag == "--samples")
      a.samples = value;
    else
      throw std::invalid_argument("unknown option " + flag + "\n" + kUsage);
  }
  for (const auto& o : a.flag_overrides) a.request.overrides.push_back(o);
  if (a.request.task.empty()) throw std::invalid_argument(std::string("--task is required\n") + kUsage);
  return a;
}

std::string json_vector(const eqd::Vector& v) {
  std::ostringstream s;
  s.precision(12);
  s << '[';
  for (Eigen::Index i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
  return s.str() + "]";
}

int evaluate_one(const Arguments& a) {
  eqd::ExperimentRequest request = a.request;
  request.algorithm = "me";  // only the task section matters here
  const eqd::Experiment e = eqd::compose_experiment(request);
  if (e.task->external()) throw std::invalid_argument(eqd::external_task_refusal(e.task->spec().name, "eqd_run"));
  std::vector<double> genes;
  std::stringstream ss(a.evaluate);
  for (std::string item; std::getline(ss, item, ',');) {
    std::size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size()) throw std::invalid_argument("--evaluate: '" + item + "' is not a number");
    genes.push_back(v);
  }
  const eqd::Vector genotype = Eigen::Map<eqd::Vector>(genes.data(), static_cast<Eigen::Index>(genes.size()));
  const auto& spec = e.task->spec();
  if (genotype.size() != spec.genotype.lower.size())
    throw std::invalid_argument("--evaluate: task " + spec.name + " needs " +
                                std::to_string(spec.genotype.lower.size()) + " genes, got " +
                                std::to_string(genotype.size()));
  std::size_t used = 0;
  unsigned long samples = 0;
  try {
    samples = std::stoul(a.samples, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != a.samples.size() || samples < 1 || samples > 1000000)
    throw std::invalid_argument("--samples: '" + a.samples + "' is not a whole number in [1, 1000000]");
  auto worker = e.task->make_worker();
  const std::uint64_t noise_seed = eqd::purpose_seed(e.run.seed, eqd::SeedPurpose::kNoisyProbe);
  const eqd::EvaluationResult noisy = worker->evaluate(1, genotype, static_cast<std::uint32_t>(samples), noise_seed);
  if (!noisy.ok) throw std::runtime_error("evaluation failed: " + noisy.error);
  const eqd::Vector noisy_d =
      Eigen::Map<const eqd::Vector>(noisy.descriptors.data(), static_cast<Eigen::Index>(noisy.descriptors.size()));
  std::cout.precision(12);
  std::cout << "{\"noise_free\": ";
  if (e.task->has_ground_truth()) {
    double f = 0.0;
    eqd::Vector d;
    e.task->ground_truth(genotype, f, d);
    std::cout << "{\"fitness\": " << (f == 0.0 ? 0.0 : f) << ", \"descriptor\": " << json_vector(d) << "}";  // no -0
  } else {
    // Simulated tasks have no ground truth (their noise is part of the physics): null, as in JSON.
    std::cout << "null";
  }
  const auto dims = static_cast<Eigen::Index>(noisy.descriptors.size() / noisy.fitness.size());
  std::cout << ", \"noisy\": {\"fitness\": " << noisy.fitness[0]
            << ", \"descriptor\": " << json_vector(noisy_d.head(dims)) << "}";
  if (samples > 1) {
    std::cout << ", \"samples\": {\"fitness\": "
              << json_vector(Eigen::Map<const eqd::Vector>(noisy.fitness.data(), static_cast<Eigen::Index>(samples)))
              << ", \"descriptors\": [";
    for (Eigen::Index s = 0; s < static_cast<Eigen::Index>(samples); ++s)
      std::cout << (s ? ", " : "") << json_vector(noisy_d.segment(s * dims, dims));
    std::cout << "]}";
  }
  std::cout << "}\n";
  return 0;
}

// FNV-1a, 64 bits: a short, stable name for a configuration (identity, not security).
std::string short_hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ULL;
  char out[17];
  std::snprintf(out, sizeof(out), "%016llx", static_cast<unsigned long long>(h));
  return out;
}

// The resolved configuration (every file, --set and flag merged, validated) as YAML, headed by the
// fingerprint that checkpoints and the campaign tool use to recognise a run.
int print_config(const eqd::Experiment& e) {
  std::cout << "# eqd_run --print-config: the resolved configuration; fingerprint = hash of the algorithm\n"
               "# and task sections and the seed (what a checkpoint must match)\n"
            << "fingerprint: " << short_hash(eqd::experiment_fingerprint(e)) << "\n"
            << eqd::canonical_yaml(e.root) << "\n";
  return 0;
}

int run(const Arguments& a) {
  if (a.request.algorithm.empty()) throw std::invalid_argument(std::string("--algorithm is required\n") + kUsage);
  const eqd::Experiment e = eqd::compose_experiment(a.request);
  if (a.print_config) return print_config(e);
  if (e.task->external()) throw std::invalid_argument(eqd::external_task_refusal(e.task->spec().name, "eqd_run"));
  eqd::ExtractQD algorithm(e.algorithm, e.task->spec(), e.run.seed);
  eqd::Evaluator evaluator(e.task, e.run.threads);
  const eqd::Budget& b = algorithm.budget();
  std::fprintf(stderr,
               "eqd_run: %s on %s, seed %llu, %llu generations; per generation %llu offspring x %llu samples "
               "+ up to %llu extracted elites (sampling size %llu); %zu threads\n",
               e.algorithm.name.c_str(), e.task->spec().name.c_str(), static_cast<unsigned long long>(e.run.seed),
               static_cast<unsigned long long>(e.run.generations), static_cast<unsigned long long>(b.offspring),
               static_cast<unsigned long long>(b.samples_per_offspring),
               static_cast<unsigned long long>(b.max_extracts), static_cast<unsigned long long>(b.sampling_size),
               evaluator.threads());
  const bool tty = isatty(STDERR_FILENO);
  double last_print = -1.0;
  const auto progress = [&](const eqd::RunProgress& p) {
    const bool last = p.metrics.generation + 1 == p.generations_total;
    if (a.quiet || (!last && p.elapsed_s - last_print < (tty ? 0.2 : 2.0))) return;
    last_print = p.elapsed_s;
    const double done = static_cast<double>(p.metrics.generation + 1);
    const double rate = p.elapsed_s > 0 ? static_cast<double>(p.metrics.evaluations) / p.elapsed_s : 0.0;
    const double left = p.elapsed_s / done * (static_cast<double>(p.generations_total) - done);
    char learner[96] = "";
    if (const eqd::PolicyGradientLearner* l = algorithm.learner())
      std::snprintf(learner, sizeof(learner), "  critic loss %.3g (%zu transitions)",
                    algorithm.last_training().last_critic_loss, l->buffer_size());
    std::fprintf(
        stderr, "%sgen %llu/%llu  evals %llu  QD %.2f  cov %.1f%%  max %.4f  samples %.1f  %.0f evals/s  ETA %.0fs%s%s",
        tty ? "\r" : "", static_cast<unsigned long long>(p.metrics.generation + 1),
        static_cast<unsigned long long>(p.generations_total), static_cast<unsigned long long>(p.metrics.evaluations),
        p.metrics.illusory_qd_score, 100.0 * p.metrics.coverage, p.metrics.max_fitness, p.metrics.average_samples, rate,
        left, learner, tty ? (last ? "\n" : "  ") : "\n");
  };
  eqd::RunOutput resumed = eqd::resume_if_requested(e, algorithm);
  if (!e.run.resume_from.empty())
    std::fprintf(stderr, "eqd_run: resumed from %s at generation %llu\n", e.run.resume_from.c_str(),
                 static_cast<unsigned long long>(algorithm.generation()));
  const eqd::RunOutput out = eqd::run_in_process(e, algorithm, evaluator, progress, std::move(resumed));
  eqd::write_outputs(e.run.output, e, algorithm, out);
  std::printf(
      "corrected QD-score %.4f (coverage %.1f%%, max fitness %.4f; illusory QD-score %.4f, average samples %.1f)"
      " in %.1f s; wrote %s/summary.json\n",
      out.corrected.qd_score, 100.0 * out.corrected.coverage, out.corrected.max_fitness,
      out.history.back().illusory_qd_score, out.history.back().average_samples, out.optimisation_s + out.correction_s,
      e.run.output.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Arguments a = parse(argc, argv);
    return a.evaluate.empty() ? run(a) : evaluate_one(a);
  } catch (const eqd::BudgetError& e) {
    std::fprintf(stderr, "eqd_run: %s\n", e.what());
    return 3;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "eqd_run: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "eqd_run: error: %s\n", e.what());
    return 1;
  }
}
