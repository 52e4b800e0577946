#pragma once
// Health of the simulator workers of a distributed run: what each answered and how fast, its
// faults (missed deadlines, malformed batches, failures others did not see), back-off,
// quarantine and return, adaptive deadlines. ROS-free: time is passed in.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace eqd {

enum class LogLevel { kDebug, kInfo, kWarn, kError };
using Logger = std::function<void(LogLevel, const std::string&)>;

struct HealthConfig {
  bool enabled = true;           // false: no faults, back-off, quarantine or failure checks
  std::uint64_t max_faults = 3;  // consecutive faults that quarantine a worker
  double backoff_s = 1.0;        // after fault k (< max_faults): no new batch for backoff_s x 2^(k-1)
  double backoff_max_s = 30.0;
  double deadline_floor_s = 2.0;     // the shortest deadline a batch gets
  double deadline_factor = 5.0;      // deadline = factor x the batch's expected time, within [floor, ceiling]
  double deadline_ceiling_s = 30.0;  // the longest (the optimizer's result_timeout)
  double probe_interval_s = 5.0;     // a quarantined worker gets one probe job this often, doubling
  double probe_interval_max_s = 60.0;
  bool confirm_failures = true;  // a STATUS_FAILED answer is checked by another worker first

  // Throws std::invalid_argument naming `prefix` + the key.
  void validate(const std::string& prefix) const;
};

enum class WorkerState { kActive, kQuarantined, kBanned };
const char* to_string(WorkerState state);

struct WorkerRecord {
  std::string name;
  WorkerState state = WorkerState::kActive;
  std::string reason;  // of the quarantine or ban
  std::uint64_t batches_sent = 0;
  std::uint64_t answered = 0;  // batches answered, in time or not
  std::uint64_t late = 0;      // batches that missed their deadline
  std::uint64_t rejected = 0;  // batches holding malformed results
  std::uint64_t results_accepted = 0;
  std::uint64_t ok_answers = 0;  // accepted answers with status OK (what makes its failures credible)
  std::uint64_t results_rejected = 0;
  std::uint64_t failures = 0;        // STATUS_FAILED results
  std::uint64_t false_failures = 0;  // ... for jobs other workers evaluated fine
  std::uint64_t probes = 0;
  std::uint64_t faults = 0;
  std::uint64_t quarantines = 0;
  std::uint64_t consecutive_faults = 0;
  double compute_time_s = 0.0;  // as the worker reported it
  double per_job_s = -1.0;      // observed seconds per job (moving average); < 0: not known yet
  double last_answer = -1e300;
  double backoff_until = -1e300;
  double next_probe = 0.0;
  double probe_interval = 0.0;
};

class WorkerHealth {
 public:
  WorkerHealth(HealthConfig config, Logger log);

  const HealthConfig& config() const { return config_; }
  WorkerRecord& record(const std::string& worker);  // created on first use
  const WorkerRecord* find(const std::string& worker) const;
  const std::map<std::string, WorkerRecord>& records() const { return records_; }

  // May get new batches now: active and out of back-off.
  bool may_receive(const std::string& worker, double now) const;
  bool banned(const std::string& worker) const;
  bool quarantined(const std::string& worker) const;

  void sent(const std::string& worker, std::size_t jobs);
  // An answer to a batch sent at `sent` holding `jobs` jobs; updates the worker's speed.
  void answered(const std::string& worker, double sent, std::size_t jobs, double compute_time_s, double now);
  // A fault: counts towards quarantine (after max_faults in a row) and starts a back-off.
  void fault(const std::string& worker, const std::string& reason, double now);
  // A batch answered well and in time: the fault streak ends; a quarantined worker returns.
  void good(const std::string& worker, const std::string& how, double now);
  void ban(const std::string& worker, const std::string& reason);

  // The deadline of a batch sent at `sent` to `worker` that finishes after `jobs_ahead` jobs
  // (its own and those of the worker's earlier open batches): factor x the expected time at the
  // worker's observed speed (the farm's median speed while it has none), within [floor, ceiling].
  double deadline(const std::string& worker, double sent, std::size_t jobs_ahead) const;
  double farm_per_job() const;  // median observed seconds per job; < 0 if nobody answered yet

  bool probe_due(const std::string& worker, double now) const;
  void probe_sent(const std::string& worker, double now);
  void probe_failed(const std::string& worker, const std::string& reason, double now);

  std::vector<std::string> in_state(WorkerState state) const;
  void pause(double seconds);

 private:
  void log(LogLevel level, const std::string& text) const {
    if (log_) log_(level, text);
  }

  HealthConfig config_;
  Logger log_;
  std::map<std::string, WorkerRecord> records_;
};

}  // namespace eqd
