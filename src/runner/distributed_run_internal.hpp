#pragma once
// DistributedRun's private bookkeeping, shared by its three source files.
#include <algorithm>
#include <limits>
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

// A worker's name is interned once: the ledger files answers and holders by index, so a job's
// bookkeeping costs no string copies or comparisons.
using WorkerId = std::uint32_t;

struct DistributedRun::Answer {
  WorkerId worker = 0;
  EvaluationResult result;
  bool judged = false;  // the worker was told off already
};

// Worker indices a job is held by or was asked of: a handful at most, so a plain vector.
inline bool contains(const std::vector<WorkerId>& set, WorkerId w) {
  return std::find(set.begin(), set.end(), w) != set.end();
}
inline void add_to(std::vector<WorkerId>& set, WorkerId w) {
  if (!contains(set, w)) set.push_back(w);
}
inline void remove_from(std::vector<WorkerId>& set, WorkerId w) {
  const auto it = std::find(set.begin(), set.end(), w);
  if (it != set.end()) set.erase(it);
}

struct DistributedRun::Entry {
  static constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::uint64_t job_id = 0;
  Group* group = nullptr;
  std::size_t index = 0;  // position in its group (a correction's jobs)
  bool audited = false;
  std::vector<Answer> answers;  // valid answers, one per worker, in arrival order
  bool settled = false;
  bool failed = false;  // settled as a failure with no answer behind it
  std::string failure;
  std::size_t value = kNone;      // the settling answer
  std::vector<WorkerId> holders;  // workers with an open batch holding the job
  std::vector<WorkerId> asked;    // every worker it was sent to (copies go elsewhere)
  std::size_t queued_copies = 0;
  std::size_t copies_sent = 0;
  bool primary_exhausted = false;
  bool conflict = false;
  double conflict_since = 0.0;  // when its answers first disagreed
  std::uint64_t mark = 0;       // a stamp of the batch being sent or received (see next_mark)
  // A fresh ledger line that keeps the buffers of its previous use (a group is recycled).
  void reset(std::uint64_t id, Group* owner, std::size_t position, bool is_audited) {
    job_id = id;
    group = owner;
    index = position;
    audited = is_audited;
    answers.clear();
    settled = failed = primary_exhausted = conflict = false;
    failure.clear();
    value = kNone;
    holders.clear();
    asked.clear();
    queued_copies = copies_sent = 0;
    conflict_since = 0.0;
    mark = 0;
  }
  bool answered_by(WorkerId worker) const {
    for (const Answer& a : answers)
      if (a.worker == worker) return true;
    return false;
  }
};

// An algorithm round or a correction: its jobs have consecutive ids, so the ledger is one vector
// indexed by id (no per-job node, no hash).
struct DistributedRun::Group {
  bool round = true;                       // an algorithm round, else a correction
  std::shared_ptr<Correction> correction;  // corrections only
  std::uint64_t first_id = 0;
  std::vector<Entry> entries;  // job ids first_id, first_id + 1, ... in order
  std::size_t unsettled = 0;
  Entry* find(std::uint64_t id) {
    const std::uint64_t offset = id - first_id;  // wraps for ids below first_id
    return offset < entries.size() ? &entries[offset] : nullptr;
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
