#pragma once
// Which worker evaluates which jobs, and when to send them again. ROS-free: time is passed in,
// so the policy is tested without a clock or a network.
#include <cstdint>
#include <map>
#include <memory_resource>
#include <set>
#include <unordered_map>
#include <unordered_set>
#include <string>
#include <vector>

namespace eqd {

struct DispatchConfig {
  double worker_timeout_s = 3.0;        // a worker silent this long is dead; its batches go elsewhere
  double result_timeout_s = 30.0;       // a batch unanswered this long is sent again (the longest deadline)
  std::uint64_t chunks_per_worker = 2;  // batches per live worker for each new set of jobs
  std::uint64_t max_attempts = 5;       // sends of one job before it is declared failed
  // 0: every batch goes out at once. K > 0: a worker holds at most K unanswered work batches; the
  // rest wait in the queue and go, re-split, to whichever worker answers first (slow or uneven
  // evaluations: the fast workers take more, and the last batches are the smallest).
  std::uint64_t max_batches_in_flight = 0;
};

struct Assignment {
  std::string worker;
  std::uint64_t batch_id;
  std::vector<std::uint64_t> job_ids;
  bool copy = false;  // extra copies of outstanding jobs (audits, second opinions), see submit_copy
};

// A batch whose deadline passed, or whose worker died, before it was answered.
struct LateBatch {
  std::uint64_t batch_id;
  std::string worker;
  bool worker_dead;  // the worker stopped beating (not a missed deadline)
  bool copy;
  std::vector<std::uint64_t> job_ids;  // its jobs still outstanding then
};

class Dispatcher {
 public:
  explicit Dispatcher(DispatchConfig config);

  void heartbeat(const std::string& worker, double now);
  std::vector<std::string> live_workers(double now) const;  // sorted by name
  // The optimiser was busy computing for `seconds` (a policy-gradient ask, a critic training) and
  // heard nobody meanwhile: that time counts against no worker's heartbeat and no batch's deadline.
  void pause(double seconds);

  // Queues jobs for assignment at the next poll().
  void submit(const std::vector<std::uint64_t>& job_ids);
  // Queues one more copy of an outstanding job, for a worker outside `avoid` only (an audit, a
  // second opinion on a failure). Copies do not count as attempts and are never resent by the
  // dispatcher: a late copy is reported (take_late) for the caller to decide.
  void submit_copy(std::uint64_t job_id, const std::vector<std::string>& avoid);
  // Sends an outstanding job again at the next poll, to another worker than `not_to` when there
  // is one (its answer was malformed). Counts as an attempt.
  void resend(std::uint64_t job_id, const std::string& not_to);
  // Queues an outstanding job for the next poll unless it is queued already (no attempt counted
  // until it is sent).
  void requeue(std::uint64_t job_id);
  // The job has its answer (accepted, or failed by the optimiser); forget it.
  void completed(std::uint64_t job_id);
  // A completed job is open again (its answer was withdrawn): outstanding, not queued.
  void reopen(std::uint64_t job_id);
  // A batch for one named worker outside the queue and eligibility (a probe): a copy batch.
  Assignment send_to(const std::string& worker, const std::vector<std::uint64_t>& job_ids, double now);
  // The batch's worker answered it: no deadline for it any more (its jobs left open are the
  // caller's to resend).
  void answered(std::uint64_t batch_id);
  // Moves a batch's deadline (adaptive deadlines; never beyond result_timeout after it was sent).
  void set_deadline(std::uint64_t batch_id, double deadline);
  // Moves a batch's deadline to `deadline`, beyond result_timeout too (a task's per-sample
  // deadline, a worker's progress report).
  void extend_deadline(std::uint64_t batch_id, double deadline);
  // Every open batch's deadline moves by `seconds` (a pause of dispatching); liveness does not.
  void shift_deadlines(double seconds);
  bool outstanding(std::uint64_t job_id) const { return attempts_.count(job_id) > 0; }

  // New batches to send: queued jobs, plus unanswered jobs of late batches or dead workers. New
  // work goes to `eligible` workers only (live ones outside quarantine; all live ones if omitted).
  // Copies no eligible worker can take go to a `fallback` worker when one is free of their avoid
  // list (quarantined workers: a copy never holds the run up).
  std::vector<Assignment> poll(double now);
  std::vector<Assignment> poll(double now, const std::vector<std::string>& eligible,
                               const std::vector<std::string>& fallback = {});
  // Jobs sent max_attempts times without an answer; each is returned once.
  std::vector<std::uint64_t> take_exhausted();
  // Batches that went late or lost their worker since the last call.
  std::vector<LateBatch> take_late();
  // Copies no eligible worker outside their avoid list could take at the last poll (dropped).
  std::vector<std::uint64_t> take_unplaced_copies();

  const DispatchConfig& config() const { return config_; }
  std::uint64_t resent_jobs() const { return resent_; }
  std::size_t queued() const { return queue_.size() + copies_.size(); }

 private:
  struct Batch {
    std::string worker;
    double sent;
    double deadline;
    bool copy;
    std::vector<std::uint64_t> job_ids;
  };
  struct Copy {
    std::uint64_t job_id;
    std::vector<std::string> avoid;
  };

  DispatchConfig config_;
  std::map<std::string, double> last_seen_;
  std::vector<std::uint64_t> queue_;  // jobs waiting for a worker
  std::vector<Copy> copies_;          // copies waiting for a worker
  // Per-job bookkeeping is hashed: it is touched once per job per generation. Its nodes come from a
  // pool, so a generation's thousand jobs cost no trip through malloc and free.
  std::pmr::unsynchronized_pool_resource pool_;
  std::pmr::unordered_set<std::uint64_t> requeue_{&pool_};                   // subset of queue_ sent before
  std::pmr::unordered_map<std::uint64_t, std::uint64_t> attempts_{&pool_};   // outstanding job -> sends so far
  std::pmr::unordered_map<std::uint64_t, std::string> last_worker_{&pool_};  // outstanding job -> its last worker
  std::map<std::uint64_t, Batch> batches_;
  std::vector<std::uint64_t> exhausted_;
  std::vector<LateBatch> late_;
  std::vector<std::uint64_t> unplaced_;
  std::uint64_t next_batch_id_ = 1;
  std::uint64_t resent_ = 0;
};

}  // namespace eqd
