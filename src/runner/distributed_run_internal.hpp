#pragma once
// DistributedRun's private bookkeeping, shared by its three source files.
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "extract_qd/runner/distributed_run.hpp"

namespace eqd {

// Correction jobs live in their own id space: top bit set, then a 23-bit request tag.
constexpr std::uint64_t kCorrectionBit = 1ULL << 63;
inline std::uint64_t correction_job_id(std::uint64_t tag, std::size_t index) {
  return kCorrectionBit | (tag << 40) | static_cast<std::uint64_t>(index + 1);
}
inline bool is_correction_job(std::uint64_t id) { return (id & kCorrectionBit) != 0; }

struct DistributedRun::Correction {
  std::uint64_t tag = 0;
  std::uint64_t reevaluations = 0;
  std::vector<CorrectedEntry> entries;  // the top layer when the correction started
  std::vector<Job> jobs;                // aligned with entries
  std::vector<EvaluationResult> results;
  bool finished = false;
  bool noise_free = false;  // one noise-free sample per elite (evaluators' ground truth)
};

struct DistributedRun::Group {
  bool round = true;                       // an algorithm round, else a correction
  std::shared_ptr<Correction> correction;  // corrections only
  std::vector<std::uint64_t> job_ids;      // ascending
  std::size_t unsettled = 0;
};

struct DistributedRun::Entry {
  static constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::uint64_t job_id = 0;
  Group* group = nullptr;
  std::size_t index = 0;  // position in a correction's jobs
  bool audited = false;
  std::vector<Answer> answers;  // valid answers, one per worker, in arrival order
  std::vector<bool> judged;     // aligned: the worker was told off already
  bool settled = false;
  bool failed = false;  // settled as a failure with no answer behind it
  std::string failure;
  std::size_t value = kNone;      // the settling answer
  std::set<std::string> holders;  // workers with an open batch holding the job
  std::set<std::string> asked;    // every worker it was sent to (copies go elsewhere)
  std::size_t queued_copies = 0;
  std::size_t copies_sent = 0;
  bool primary_exhausted = false;
  bool conflict = false;
  double conflict_since = 0.0;  // when its answers first disagreed
  bool answered_by(const std::string& worker) const {
    for (const Answer& a : answers)
      if (a.worker == worker) return true;
    return false;
  }
};

struct DistributedRun::SentBatch {
  std::string worker;
  double sent = 0.0;
  std::vector<std::uint64_t> job_ids;
  BatchPurpose purpose = BatchPurpose::kWork;
  bool late = false;            // missed its deadline (it may still be answered)
  bool answered = false;        // its worker answered it: a second answer is refused
  bool closed = false;          // every job settled: an answer now only tells how fast the worker was
  std::vector<Job> probe_jobs;  // a probe's jobs, to judge its answer after they settled elsewhere
  std::uint64_t samples = 0;    // samples asked in the batch (the task's per-sample deadline)
  std::uint64_t progress = 0;   // the worker's last progress count on it
  double progress_at = -1e300;  // when that count last grew: its deadline runs from then
};

// Two answers are the same value: both failures, or bit-identical samples and transitions.
bool same_value(const EvaluationResult& a, const EvaluationResult& b);

}  // namespace eqd
