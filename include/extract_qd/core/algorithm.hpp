#pragma once
#include <cstdint>
#include <iosfwd>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/core/config.hpp"
#include "extract_qd/core/extraction.hpp"
#include "extract_qd/core/grid.hpp"
#include "extract_qd/core/metrics.hpp"
#include "extract_qd/core/policy_gradient.hpp"
#include "extract_qd/core/selection.hpp"
#include "extract_qd/core/sequential_adaptive.hpp"
#include "extract_qd/core/variation.hpp"

namespace eqd {

// One evaluation request: `samples` independent rollouts of `genotype`, noise from `noise_seed`.
struct Job {
  std::uint64_t id = 0;
  std::uint64_t generation = 0;
  Vector genotype;
  std::uint32_t samples = 1;
  std::uint64_t noise_seed = 0;
  bool reevaluation = false;  // an extracted elite (true) or a new offspring (false)
  // > 0: sample s evaluates genotype + perturbation_sigma * perturbation_direction(noise_seed, s)
  // (ARIA's perturbation sampling); 0: every sample evaluates the genotype itself.
  double perturbation_sigma = 0.0;
  // The worker returns each sample's transitions (the policy-gradient variation learns from them).
  bool record_transitions = false;
  // The worker returns the noise-free value (one sample): ground truth of an external task whose
  // evaluators have one (corrected archives only).
  bool noise_free = false;
};

// The standard-normal direction of sample `sample` of a perturbed job, reproducible from its seed.
Vector perturbation_direction(std::size_t dimension, std::uint64_t noise_seed, std::uint32_t sample);

// What a worker returns for one job.
struct EvaluationResult {
  std::uint64_t job_id = 0;
  bool ok = true;  // false: the evaluation failed (error says why)
  std::string error;
  std::vector<double> fitness;           // one per sample
  std::vector<double> descriptors;       // samples x descriptor dimension, row-major
  std::vector<Trajectory> trajectories;  // one per sample when the job asked for transitions, else none
};

enum class TellStatus {
  kAccepted,
  kEvaluationFailed,  // accepted as a failure: the job closes, its individual gets no sample
  kUnknownId,
  kDuplicate,
  kStale,
  kWrongSampleCount,
  kWrongDescriptorDimension,
  kNonFinite,
  kMalformedTransitions,  // missing, unasked-for or ill-shaped trajectories
};
const char* to_string(TellStatus status);

struct TellOutcome {
  std::uint64_t job_id;
  TellStatus status;
  std::string reason;  // empty when accepted
  bool rejected() const { return status != TellStatus::kAccepted && status != TellStatus::kEvaluationFailed; }
};

// Budget and BudgetError are extraction.hpp's: an extraction plans its own share of S.

// Checks the configuration against the container; throws BudgetError naming the numbers.
Budget plan_budget(const AlgorithmConfig& config, std::size_t capacity);
// The same with the extraction already built (the algorithm's own).
Budget plan_budget(const AlgorithmConfig& config, const Extraction& extraction, std::size_t capacity);

std::shared_ptr<const DepthOrdering> make_depth_ordering(const AlgorithmConfig& config);
std::shared_ptr<const Selection> make_selection(const AlgorithmConfig& config);
std::shared_ptr<const Variation> make_variation(const AlgorithmConfig& config);
std::shared_ptr<const Extraction> make_extraction(const AlgorithmConfig& config);

// The Extract-QD ask/tell loop. Not thread-safe: one owner drives it.
//
// A generation is one or more rounds. ask() opens the next round and returns its jobs; tell()
// takes results in any order and grouping and closes the round once every job is answered. Most
// methods have one round per generation: extracted elites (one sample each) then offspring (N
// samples). The sequential Adapt-ME (extraction `adaptive_sequential`) needs each decision's
// results before the next, so its generation is a series of rounds decided by the algorithm
// alone. Drive it as: while (!done) { ask(); evaluate; tell(); if (!generation_open()) ... }.
class ExtractQD {
 public:
  ExtractQD(AlgorithmConfig config, TaskSpec task, std::uint64_t seed);

  // Opens the next round (the first one opens a generation); throws while a round awaits results.
  const std::vector<Job>& ask();
  // Results in any order and grouping. Closes the round when every job is answered, and the
  // generation when no round follows.
  std::vector<TellOutcome> tell(const std::vector<EvaluationResult>& results);
  // Moves accepted samples in; each accepted result's place in `results` gets the buffers of an
  // earlier answer (empty, with their capacity) for the caller to reuse.
  std::vector<TellOutcome> tell(std::vector<EvaluationResult>&& results);

  // What tell() would decide about this result now, without telling it (the distributed run
  // checks each answer on arrival and tells a round's results once they are all settled).
  TellOutcome check(const EvaluationResult& result) const { return validate(result); }

  bool generation_open() const { return open_; }         // a generation is under way
  bool awaiting_results() const { return round_open_; }  // the open round has unanswered jobs
  std::vector<const Job*> pending_jobs() const;
  // The open generation's job with this id, or nullptr.
  const Job* find_job(std::uint64_t id) const;
  std::uint64_t generation() const { return generation_; }  // generations closed so far
  std::uint64_t evaluations() const { return evaluations_; }
  std::uint64_t next_job_id() const { return next_job_id_; }  // id the next issued job will get
  const GridContainer& container() const { return container_; }
  const Budget& budget() const { return budget_; }
  const AlgorithmConfig& config() const { return config_; }
  const TaskSpec& task() const { return task_; }
  const GenerationMetrics& last_metrics() const { return last_metrics_; }
  const std::map<TellStatus, std::uint64_t>& rejection_counts() const { return rejections_; }
  // The TD3 learner of the `pga` variation, else nullptr; and what its last training did.
  const PolicyGradientLearner* learner() const { return learner_.get(); }
  const TrainingStats& last_training() const { return last_training_; }
  // The sequential Adapt-ME's engine (extraction adaptive_sequential), else nullptr.
  const SequentialAdaptiveSampling* sequential() const { return sequential_.get(); }

  // Whole optimiser state between generations (see checkpoint.hpp); throws if a generation is open.
  void write_state(std::ostream& out) const;
  void read_state(std::istream& in);

 private:
  TellOutcome validate(const EvaluationResult& result) const;
  std::unique_ptr<Individual> read_individual(std::istream& in, std::size_t descriptor_dimension) const;
  void open_generation();
  void add_job(Vector genotype, std::uint32_t samples, bool reevaluation);
  // Position in jobs_ of a job of the open round, or jobs_.size() if the id is not one of them.
  std::size_t position_of(std::uint64_t job_id) const;
  std::unique_ptr<Individual> new_offspring(const Job& job, std::uint64_t parent_id);
  void close_round();
  void close_generation();
  void close_sequential_generation();
  void write_sequential_state(std::ostream& out) const;
  void read_sequential_state(std::istream& in, std::size_t descriptor_dimension);
  std::vector<Vector> make_offspring(std::uint64_t offspring);

  AlgorithmConfig config_;
  TaskSpec task_;
  std::uint64_t seed_;
  Rng rng_;
  std::shared_ptr<const Selection> selection_;
  std::shared_ptr<const Variation> variation_;
  std::shared_ptr<const Extraction> extraction_;
  GridContainer container_;
  Budget budget_;
  std::unique_ptr<PolicyGradientLearner> learner_;
  TrainingStats last_training_;

  std::unique_ptr<SequentialAdaptiveSampling> sequential_;  // extraction adaptive_sequential only
  std::vector<SampleRequest> requests_;                     // sequential: the next (or open) round, aligned with jobs_

  bool open_ = false;
  bool round_open_ = false;
  std::uint64_t generation_ = 0;
  std::uint64_t next_job_id_ = 1;
  std::uint64_t first_job_of_generation_ = 1;
  std::uint64_t first_job_of_round_ = 1;
  std::uint64_t evaluations_ = 0;
  std::vector<Job> jobs_;  // the open round's jobs; ids first_job_of_round_, first_job_of_round_ + 1, ...
  std::vector<EvaluationResult> answers_;  // by position in jobs_
  std::vector<bool> answered_;
  std::size_t unanswered_ = 0;
  std::vector<std::unique_ptr<Individual>> extracted_;  // aligned with the first jobs_
  std::vector<std::uint64_t> offspring_parent_;         // aligned with the remaining jobs_
  // Members the container dropped, reused for the next offspring (no allocation per offspring).
  // Not state: reuse gives exactly the individuals construction would.
  std::vector<std::unique_ptr<Individual>> spare_;
  GenerationMetrics last_metrics_;
  std::map<TellStatus, std::uint64_t> rejections_;
};

}  // namespace eqd
