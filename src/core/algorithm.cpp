#include "extract_qd/core/algorithm.hpp"

#include "extract_qd/core/module_registry.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace eqd {

Vector perturbation_direction(std::size_t dimension, std::uint64_t noise_seed, std::uint32_t sample) {
  constexpr std::uint64_t kPerturbationStream = 0x5045525455524241ULL;  // apart from the task's noise
  NoiseRng rng(derive_seed(noise_seed ^ kPerturbationStream, sample));
  std::normal_distribution<double> normal(0.0, 1.0);
  Vector direction(static_cast<Eigen::Index>(dimension));
  for (Eigen::Index i = 0; i < direction.size(); ++i) direction[i] = normal(rng);
  return direction;
}

const char* to_string(TellStatus status) {
  switch (status) {
    case TellStatus::kAccepted: return "accepted";
    case TellStatus::kEvaluationFailed: return "evaluation_failed";
    case TellStatus::kUnknownId: return "unknown_id";
    case TellStatus::kDuplicate: return "duplicate";
    case TellStatus::kStale: return "stale";
    case TellStatus::kWrongSampleCount: return "wrong_sample_count";
    case TellStatus::kWrongDescriptorDimension: return "wrong_descriptor_dimension";
    case TellStatus::kNonFinite: return "non_finite";
    case TellStatus::kMalformedTransitions: return "malformed_transitions";
  }
  return "unknown";
}

// Modules come from the one registry (module_registry.hpp), where each registers itself.
std::shared_ptr<const DepthOrdering> make_depth_ordering(const AlgorithmConfig& config) {
  return ModuleRegistry<DepthOrdering>::instance().find(config.depth_ordering, "algorithm.depth_ordering").make(config);
}

std::shared_ptr<const Selection> make_selection(const AlgorithmConfig& config) {
  return ModuleRegistry<Selection>::instance().find(config.selection, "algorithm.selection").make(config);
}

std::shared_ptr<const Variation> make_variation(const AlgorithmConfig& config) {
  return ModuleRegistry<Variation>::instance().find(config.variation.type, "algorithm.variation.type").make(config);
}

std::shared_ptr<const Extraction> make_extraction(const AlgorithmConfig& config) {
  return ModuleRegistry<Extraction>::instance().find(config.extraction.type, "algorithm.extraction.type").make(config);
}

Budget plan_budget(const AlgorithmConfig& config, const Extraction& extraction, std::size_t capacity) {
  if (config.samples < 1) throw std::invalid_argument("config key 'algorithm.samples' must be at least 1");
  if (config.sampling_size < 1) throw std::invalid_argument("config key 'algorithm.sampling_size' must be at least 1");
  return extraction.plan(config, capacity);
}

Budget plan_budget(const AlgorithmConfig& config, std::size_t capacity) {
  return plan_budget(config, *make_extraction(config), capacity);
}

namespace {
GridContainer make_container(const AlgorithmConfig& config, const TaskSpec& task) {
  return GridContainer(GridGeometry(task.descriptor, task.cells_per_dimension), config.depth,
                       make_depth_ordering(config));
}

Vector uniform_in(const Bounds& b, Rng& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Vector x(b.lower.size());
  for (Eigen::Index k = 0; k < x.size(); ++k) x[k] = b.lower[k] + unit(rng) * (b.upper[k] - b.lower[k]);
  return x;
}

std::unique_ptr<PolicyGradientLearner> make_learner(const AlgorithmConfig& config, const TaskSpec& task,
                                                    std::uint64_t seed) {
  if (config.variation.type != "pga") return nullptr;
  const PolicySpec& policy = task.policy;
  if (!policy.defined())
    throw std::invalid_argument(
        "config key 'algorithm.variation.type': pga needs a task with a neural-network "
        "controller (walker, ant, qdrl_walker, qdrl_cheetah, qdrl_ant); task '" +
        task.name + "' has none");
  if (config.extraction.type == "adaptive")
    throw std::invalid_argument(
        "config key 'algorithm.extraction.type': adaptive extraction varies the offspring "
        "count, which the pga variation does not support");
  // The greedy actor starts like a random initial genotype, from its own stream (the learner
  // refuses it if the genotype does not match the task's policy).
  Rng init(derive_seed(purpose_seed(seed, SeedPurpose::kPolicyGradient), 0));
  const Vector actor = uniform_in(task.initial_genotype.dimension() > 0 ? task.initial_genotype : task.genotype, init);
  return make_policy_gradient_learner(config.variation.policy_gradient, policy, actor,
                                      derive_seed(purpose_seed(seed, SeedPurpose::kPolicyGradient), 1));
}
}  // namespace

ExtractQD::ExtractQD(AlgorithmConfig config, TaskSpec task, std::uint64_t seed)
    : config_(std::move(config)),
      task_(std::move(task)),
      seed_(seed),
      rng_(purpose_seed(seed, SeedPurpose::kAlgorithm)),
      selection_(make_selection(config_)),
      variation_(make_variation(config_)),
      extraction_(make_extraction(config_)),
      container_(make_container(config_, task_)),
      budget_(plan_budget(config_, *extraction_, container_.capacity())),
      learner_(make_learner(config_, task_, seed)) {
  if (config_.extraction.type == "adaptive_sequential") {
    if (config_.depth_ordering != "fitness")
      throw std::invalid_argument(
          "config key 'algorithm.depth_ordering': extraction adaptive_sequential (Adapt-ME) "
          "ranks cells by fitness; got '" +
          config_.depth_ordering + "'");
    if (learner_)
      throw std::invalid_argument(
          "config key 'algorithm.variation.type': pga does not run with extraction "
          "adaptive_sequential");
    SequentialAdaptiveOptions o;
    o.first_samples = config_.samples;
    o.estimator = config_.fitness_estimator;
    o.emptied_slots_count_as_full = config_.extraction.emptied_slots_count_as_full;
    o.resample_full_elites = config_.extraction.resample_full_elites;
    o.buffer_capacity = config_.sample_buffer_size;
    sequential_ = std::make_unique<SequentialAdaptiveSampling>(o, container_.geometry().num_cells());
  }
  if (task_.genotype.dimension() == 0) throw std::invalid_argument("task genotype dimension must be at least 1");
  if (task_.initial_genotype.dimension() != 0 && task_.initial_genotype.dimension() != task_.genotype.dimension())
    throw std::invalid_argument("task initial genotype bounds differ in dimension from the genotype bounds");
  if (config_.samples > 0xFFFFFFFFULL) throw std::invalid_argument("config key 'algorithm.samples' is too large");
  if (variation_->perturbation_sigma() > 0.0) {
    // The NES step reads each parent's first-evaluation samples in order: they must all be kept.
    if (config_.sample_buffer_size < config_.samples)
      throw std::invalid_argument("variation '" + variation_->name() + "' needs algorithm.sample_buffer_size (" +
                                  std::to_string(config_.sample_buffer_size) + ") >= algorithm.samples (" +
                                  std::to_string(config_.samples) + ")");
    if (config_.extraction.type != "none")
      throw std::invalid_argument("config key 'algorithm.extraction.type': variation '" + variation_->name() +
                                  "' needs algorithm.extraction.type none: re-evaluations would mix unperturbed "
                                  "samples into the parents' perturbation samples");
  }
}

const std::vector<Job>& ExtractQD::ask() {
  if (round_open_)
    throw std::logic_error("ask(): generation " + std::to_string(generation_) + " still has " +
                           std::to_string(unanswered_) + " unanswered jobs");
  jobs_.clear();
  first_job_of_round_ = next_job_id_;
  if (!open_) {
    open_ = true;
    first_job_of_generation_ = next_job_id_;
    open_generation();
  } else {
    // A sequential round decided when the previous one closed.
    for (const SampleRequest& r : requests_) {
      if (r.first_evaluation) r.who->id = next_job_id_;
      add_job(r.who->genotype, r.samples, !r.first_evaluation);
    }
  }
  // Emptied, not replaced: each answer keeps its buffers, which tell() hands back for reuse.
  answers_.resize(jobs_.size());
  for (EvaluationResult& r : answers_) {
    r.job_id = 0;
    r.ok = true;
    r.error.clear();
    r.fitness.clear();
    r.descriptors.clear();
    r.trajectories.clear();
  }
  answered_.assign(jobs_.size(), false);
  unanswered_ = jobs_.size();
  round_open_ = true;
  return jobs_;
}

void ExtractQD::add_job(Vector genotype, std::uint32_t samples, bool reevaluation) {
  Job job;
  job.id = next_job_id_++;
  job.generation = generation_;
  job.genotype = std::move(genotype);
  job.samples = samples;
  job.noise_seed = derive_seed(purpose_seed(seed_, SeedPurpose::kEvaluationNoise), job.id);
  job.reevaluation = reevaluation;
  if (!reevaluation) job.perturbation_sigma = variation_->perturbation_sigma();
  // Only offspring feed the replay buffer (the authors' emitter records the emitted offspring's
  // transitions only), so re-evaluations never ask for them.
  job.record_transitions = learner_ != nullptr && !reevaluation;
  jobs_.push_back(std::move(job));
}

std::size_t ExtractQD::position_of(std::uint64_t job_id) const {
  if (job_id < first_job_of_round_) return jobs_.size();
  return static_cast<std::size_t>(std::min<std::uint64_t>(job_id - first_job_of_round_, jobs_.size()));
}

std::unique_ptr<Individual> ExtractQD::new_offspring(const Job& job, std::uint64_t parent_id) {
  const std::size_t dim = task_.descriptor.dimension();
  std::unique_ptr<Individual> who;
  if (spare_.empty()) {
    who = std::make_unique<Individual>(job.id, job.genotype, dim, config_.sample_buffer_size, parent_id, generation_);
  } else {
    who = std::move(spare_.back());
    spare_.pop_back();
    who->reset(job.id, job.genotype, dim, config_.sample_buffer_size, parent_id, generation_);
  }
  who->perturbation_seed = job.noise_seed;
  who->perturbation_sigma = job.perturbation_sigma;
  return who;
}

void ExtractQD::open_generation() {
  offspring_parent_.clear();
  // An empty container starts from random genotypes and spends the whole budget on them (the
  // authors' init_batch_size = sampling_size / samples, set_up_container.py get_batch_size).
  const bool from_scratch = container_.size() == 0 && container_.pending().empty();
  const std::uint64_t n = budget_.samples_per_offspring;
  if (sequential_) {
    const std::vector<Vector> children = make_offspring(budget_.sampling_size / n);
    std::vector<std::unique_ptr<Individual>> candidates;
    candidates.reserve(children.size());
    const std::size_t dim = task_.descriptor.dimension();
    for (std::size_t i = 0; i < children.size(); ++i)
      candidates.push_back(std::make_unique<Individual>(0, children[i], dim, config_.sample_buffer_size,
                                                        offspring_parent_[i], generation_));
    sequential_->begin_generation(std::move(candidates), budget_.sampling_size);
    requests_ = sequential_->next_round(container_, rng_);
    if (requests_.empty()) throw std::logic_error("sequential Adapt-ME opened a generation without work");
    for (const SampleRequest& r : requests_) {
      if (r.first_evaluation) r.who->id = next_job_id_;
      add_job(r.who->genotype, r.samples, !r.first_evaluation);
    }
    return;
  }
  // Parents are chosen before extraction, from the full container (Archive-Sampling empties it).
  std::uint64_t offspring = budget_.offspring;
  if (from_scratch) {
    offspring = budget_.sampling_size / n;
  } else if (extraction_->fills_budget()) {
    offspring = (budget_.sampling_size - extraction_->planned_extracts(container_)) / n;
  }
  std::vector<Vector> children = make_offspring(offspring);
  extracted_ = extraction_->extract(container_, rng_);
  for (const auto& elite : extracted_) add_job(elite->genotype, 1, true);
  for (Vector& child : children) add_job(std::move(child), static_cast<std::uint32_t>(n), false);
}

std::vector<Vector> ExtractQD::make_offspring(std::uint64_t offspring) {
  std::vector<Vector> children;
  children.reserve(offspring);
  if (container_.size() == 0) {
    const Bounds& g = task_.initial_genotype.dimension() > 0 ? task_.initial_genotype : task_.genotype;
    for (std::uint64_t i = 0; i < offspring; ++i) {
      children.push_back(uniform_in(g, rng_));
      offspring_parent_.push_back(kNoParent);
    }
    return children;
  }
  // PGA-ME's split (QDax): floor(proportion_ga x offspring) genetic children, the rest by policy
  // gradient, one of which is the greedy actor itself.
  std::uint64_t genetic = offspring;
  std::uint64_t gradient = 0;
  bool greedy = false;
  if (learner_) {
    const PolicyGradientConfig& pg = config_.variation.policy_gradient;
    genetic = static_cast<std::uint64_t>(std::floor(pg.proportion_ga * static_cast<double>(offspring)));
    gradient = offspring - genetic;
    greedy = pg.inject_greedy_actor && gradient > 0;
    if (greedy) --gradient;
  }
  const std::size_t per_child = variation_->parents_per_offspring();
  const auto parents = selection_->select(container_, genetic * per_child + gradient, rng_);
  std::vector<const Individual*> group(per_child);
  for (std::uint64_t i = 0; i < genetic; ++i) {
    for (std::size_t p = 0; p < per_child; ++p) group[p] = parents[i * per_child + p];
    children.push_back(variation_->vary_individuals(group, container_, task_.genotype, rng_));
    offspring_parent_.push_back(parents[i * per_child]->id);
  }
  for (std::uint64_t i = 0; i < gradient; ++i) {
    const Individual* parent = parents[genetic * per_child + i];
    children.push_back(learner_->improve(parent->genotype, task_.genotype));
    offspring_parent_.push_back(parent->id);
  }
  if (greedy) {
    children.push_back(task_.genotype.clip(learner_->greedy_actor()));
    offspring_parent_.push_back(kNoParent);
  }
  return children;
}

std::vector<const Job*> ExtractQD::pending_jobs() const {
  std::vector<const Job*> out;
  if (!round_open_) return out;
  for (std::size_t i = 0; i < jobs_.size(); ++i)
    if (!answered_[i]) out.push_back(&jobs_[i]);
  return out;
}

const Job* ExtractQD::find_job(std::uint64_t id) const {
  if (!round_open_) return nullptr;
  const std::size_t pos = position_of(id);
  return pos < jobs_.size() ? &jobs_[pos] : nullptr;
}

TellOutcome ExtractQD::validate(const EvaluationResult& r) const {
  auto reject = [&](TellStatus s, std::string reason) { return TellOutcome{r.job_id, s, std::move(reason)}; };
  const std::string id = "job " + std::to_string(r.job_id);
  if (r.job_id == 0 || r.job_id >= next_job_id_) return reject(TellStatus::kUnknownId, id + " was never issued");
  if (!round_open_ || r.job_id < first_job_of_round_)
    return reject(TellStatus::kStale, id + " belongs to a round or generation that is already closed");
  const std::size_t pos = position_of(r.job_id);
  if (answered_[pos]) return reject(TellStatus::kDuplicate, id + " was already answered");
  if (!r.ok)
    return TellOutcome{r.job_id, TellStatus::kEvaluationFailed, r.error.empty() ? "evaluation failed" : r.error};
  const Job& job = jobs_[pos];
  if (r.fitness.size() != job.samples)
    return reject(TellStatus::kWrongSampleCount, id + " asked for " + std::to_string(job.samples) + " samples, got " +
                                                     std::to_string(r.fitness.size()) + " fitness values");
  const std::size_t dim = task_.descriptor.dimension();
  if (r.descriptors.size() != job.samples * dim)
    return reject(TellStatus::kWrongDescriptorDimension, id + " needs " + std::to_string(job.samples) +
                                                             " descriptors of dimension " + std::to_string(dim) + " (" +
                                                             std::to_string(job.samples * dim) + " values), got " +
                                                             std::to_string(r.descriptors.size()));
  for (double f : r.fitness)
    if (!std::isfinite(f)) return reject(TellStatus::kNonFinite, id + " has a non-finite fitness");
  for (double d : r.descriptors)
    if (!std::isfinite(d)) return reject(TellStatus::kNonFinite, id + " has a non-finite descriptor");
  if (!job.record_transitions) {
    if (!r.trajectories.empty())
      return reject(TellStatus::kMalformedTransitions, id + " did not ask for transitions but got " +
                                                           std::to_string(r.trajectories.size()) + " trajectories");
  } else {
    if (r.trajectories.size() != job.samples)
      return reject(TellStatus::kMalformedTransitions, id + " asked for the transitions of its " +
                                                           std::to_string(job.samples) + " samples, got " +
                                                           std::to_string(r.trajectories.size()) + " trajectories");
    for (std::size_t s = 0; s < r.trajectories.size(); ++s) {
      const std::string why = check_trajectory(r.trajectories[s], task_.policy);
      if (!why.empty())
        return reject(TellStatus::kMalformedTransitions, id + " sample " + std::to_string(s) + ": " + why);
    }
  }
  return TellOutcome{r.job_id, TellStatus::kAccepted, {}};
}

std::vector<TellOutcome> ExtractQD::tell(const std::vector<EvaluationResult>& results) {
  return tell(std::vector<EvaluationResult>(results));
}

std::vector<TellOutcome> ExtractQD::tell(std::vector<EvaluationResult>&& results) {
  std::vector<TellOutcome> outcomes;
  outcomes.reserve(results.size());
  for (EvaluationResult& r : results) {
    TellOutcome o = validate(r);
    if (o.rejected()) {
      ++rejections_[o.status];
    } else {
      const std::size_t pos = position_of(r.job_id);
      // ask() emptied answers_[pos] but left its buffers: they go back to the caller.
      std::swap(answers_[pos], r);
      answered_[pos] = true;
      --unanswered_;
    }
    outcomes.push_back(std::move(o));
  }
  if (round_open_ && unanswered_ == 0) close_round();
  return outcomes;
}

void ExtractQD::close_round() {
  round_open_ = false;
  if (!sequential_) {
    close_generation();
    return;
  }
  const std::size_t dim = task_.descriptor.dimension();
  // Samples join their individuals in job-id order; the engine then takes its next decisions.
  for (std::size_t pos = 0; pos < jobs_.size(); ++pos) {
    const EvaluationResult& r = answers_[pos];
    Individual& who = *requests_[pos].who;
    evaluations_ += jobs_[pos].samples;
    if (!r.ok) continue;
    for (std::size_t s = 0; s < jobs_[pos].samples; ++s) who.samples.add(r.fitness[s], &r.descriptors[s * dim]);
    who.recompute_estimates(config_.fitness_estimator);
  }
  sequential_->round_done(container_, rng_);
  requests_ = sequential_->next_round(container_, rng_);
  if (requests_.empty()) close_sequential_generation();
}

void ExtractQD::close_sequential_generation() {
  last_metrics_ = illusory_metrics(container_, task_.fitness_offset);
  last_metrics_.generation = generation_;
  last_metrics_.evaluations = evaluations_;
  last_metrics_.extracted = sequential_->resamples();
  last_metrics_.offspring = sequential_->first_evaluations();
  last_metrics_.new_cells = sequential_->new_cells();
  last_metrics_.new_tops = sequential_->new_tops();
  jobs_.clear();
  answers_.clear();
  ++generation_;
  open_ = false;
}

void ExtractQD::close_generation() {
  const std::size_t dim = task_.descriptor.dimension();
  std::vector<std::unique_ptr<Individual>> batch;
  batch.reserve(jobs_.size());
  std::uint64_t extracted = 0;
  std::uint64_t offspring = 0;
  // jobs_ is in ascending id order, so arrival order never matters.
  for (std::size_t pos = 0; pos < jobs_.size(); ++pos) {
    const Job& job = jobs_[pos];
    const EvaluationResult& r = answers_[pos];
    evaluations_ += job.samples;
    std::unique_ptr<Individual> who;
    if (pos < extracted_.size()) {
      who = std::move(extracted_[pos]);  // a failed re-evaluation returns the elite unchanged
      ++extracted;
    } else {
      if (!r.ok) continue;  // a failed offspring is dropped
      who = new_offspring(job, offspring_parent_[pos - extracted_.size()]);
      ++offspring;
    }
    if (r.ok) {
      for (std::size_t s = 0; s < job.samples; ++s) who->samples.add(r.fitness[s], &r.descriptors[s * dim]);
      who->recompute_estimates(config_.fitness_estimator);
    }
    batch.push_back(std::move(who));
  }
  extracted_.clear();
  const InsertSummary summary = container_.insert(std::move(batch), rng_, &spare_);
  // Enough for the next generation's offspring; the rest (e.g. dropped re-evaluated elites) go.
  if (spare_.size() > jobs_.size()) spare_.resize(jobs_.size());
  if (learner_) {
    // The offspring's transitions (re-evaluations never record any), in job-id order, then this
    // generation's critic training.
    for (EvaluationResult& r : answers_) {
      for (const Trajectory& t : r.trajectories) learner_->add(t);
      r.trajectories.clear();
      r.trajectories.shrink_to_fit();
    }
    last_training_ = learner_->train();
  }

  last_metrics_ = illusory_metrics(container_, task_.fitness_offset);
  last_metrics_.generation = generation_;
  last_metrics_.evaluations = evaluations_;
  last_metrics_.extracted = extracted;
  last_metrics_.offspring = offspring;
  last_metrics_.new_cells = summary.count(InsertStatus::kNewCell);
  last_metrics_.new_tops = summary.count(InsertStatus::kNewTop);
  ++generation_;
  open_ = false;
}

}  // namespace eqd
