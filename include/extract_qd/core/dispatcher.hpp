#pragma once
// Which worker evaluates which jobs, and when to send them again. ROS-free: time is passed in,
// so the policy is tested without a clock or a network.
#include <cstdint>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>
#include <string>
#include <vector>

namespace eqd {

struct DispatchConfig {
  double worker_timeout_s = 3.0;    // a worker silent this long is dead; its batches go elsewhere
  double result_timeout_s = 30.0;   // a batch unanswered this long is sent again
  std::uint64_t chunks_per_worker = 2;  // batches per live worker for each new set of jobs
  std::uint64_t max_attempts = 5;   // sends of one job before it is declared failed
};

struct Assignment {
  std::string worker;
  std::uint64_t batch_id;
  std::vector<std::uint64_t> job_ids;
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
  // The job has its answer (accepted, or failed by the optimiser); forget it.
  void completed(std::uint64_t job_id);
  bool outstanding(std::uint64_t job_id) const { return attempts_.count(job_id) > 0; }
  bool issued_batch(std::uint64_t batch_id) const { return batch_id > 0 && batch_id < next_batch_id_; }

  // New batches to send: queued jobs, plus unanswered jobs of late batches or dead workers.
  std::vector<Assignment> poll(double now);
  // Jobs sent max_attempts times without an answer; each is returned once.
  std::vector<std::uint64_t> take_exhausted();

  const DispatchConfig& config() const { return config_; }
  std::uint64_t resent_jobs() const { return resent_; }
  std::size_t queued() const { return queue_.size(); }
  std::size_t batches_in_flight() const { return batches_.size(); }

 private:
  struct Batch {
    std::string worker;
    double deadline;
    std::vector<std::uint64_t> job_ids;
  };

  DispatchConfig config_;
  std::map<std::string, double> last_seen_;
  std::vector<std::uint64_t> queue_;                      // jobs waiting for a worker
  // Per-job bookkeeping is hashed: it is touched once per job per generation.
  std::unordered_set<std::uint64_t> requeue_;                      // subset of queue_ sent before
  std::unordered_map<std::uint64_t, std::uint64_t> attempts_;      // outstanding job -> sends so far
  std::unordered_map<std::uint64_t, std::string> last_worker_;     // outstanding job -> worker it was sent to
  std::map<std::uint64_t, Batch> batches_;
  std::vector<std::uint64_t> exhausted_;
  std::uint64_t next_batch_id_ = 1;
  std::uint64_t resent_ = 0;
};

}  // namespace eqd
