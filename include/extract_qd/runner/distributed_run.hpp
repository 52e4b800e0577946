#pragma once
// A distributed run, ROS-free: the algorithm (ExtractQD), the dispatcher, worker health, audits,
// signing, corrections through the workers, and the one validation path every result takes,
// live and in bag replay. Time is passed in, so every policy is tested without roscore.
//
// A result counts only if its run, batch and worker match a batch sent to that worker and still
// open, its tag is valid (when a key is set), its status is OK or FAILED and its contents fit the
// job. Valid answers are filed per job; a job settles when one answer value has the support it
// needs (bit-identical samples from distinct workers): 1, or 2 when the job is audited, when its
// answers disagree in a strict farm (audits on), or for a failure while failures are confirmed.
// The algorithm is told a round's results when every job of the round has settled, in job-id
// order, so a liar caught during the round leaves no trace in it. See README "Farm".
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

#include "extract_qd/core/dispatcher.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/runner/farm_messages.hpp"
#include "extract_qd/runner/worker_health.hpp"

namespace eqd {

struct FarmConfig {
  DispatchConfig dispatch;
  HealthConfig health;
  double audit_fraction = 0.0;  // share of the algorithm's jobs also sent to a second worker
  // Throws std::invalid_argument naming `prefix` + the key.
  void validate(const std::string& prefix) const;
  // The settings a replay needs to decide as the live run did, as YAML text, and back.
  std::string to_yaml() const;
  static FarmConfig from_yaml(const std::string& text);
};

// A decision the live run took from the clock rather than from a message; recorded so that a
// replay takes it at the same point.
struct FarmDecision {
  enum class Kind : std::uint8_t { kGiveUp = 0, kWaive = 1 };
  Kind kind = Kind::kGiveUp;
  std::uint64_t job_id = 0;
  std::string reason;
};

// Why a worker gets no work (wrong protocol version, task, genotype or descriptor size, bad tag),
// for the worker to read on the `worker_refusals` topic.
struct WorkerRefusal {
  std::string worker;
  std::string reason;
};

// What receive() did with one message.
struct ReceiveReport {
  std::size_t accepted = 0;  // answers filed (they count once their job settles)
  std::size_t rejected = 0;
  std::string message_rejection;  // non-empty when the whole message was refused, with the reason
};

struct FarmStats {
  std::uint64_t rejected_results = 0;
  std::uint64_t resent_jobs = 0;
  std::uint64_t late_batches = 0;
  std::uint64_t live_workers = 0;         // live and neither quarantined nor banned
  std::uint64_t quarantined_workers = 0;  // live, quarantined
  std::uint64_t banned_workers = 0;
  std::uint64_t audited_jobs = 0;       // audited jobs settled
  std::uint64_t audit_mismatches = 0;   // jobs whose answers disagreed
  std::uint64_t copy_evaluations = 0;   // samples sent as copies (audits, second opinions, probes)
  std::uint64_t unsigned_rejected = 0;  // messages refused for a missing or bad tag
  std::uint64_t waived_jobs = 0;        // jobs no other worker could audit or confirm
};

class DistributedRun {
 public:
  enum class Mode { kLive, kReplay };
  struct Correction;
  struct Answer;  // distributed_run_internal.hpp

  // `experiment` must outlive the run. Throws std::invalid_argument for bad settings.
  DistributedRun(const Experiment& experiment, FarmConfig config, MessageKey key, std::string run_id,
                 Mode mode = Mode::kLive, Logger log = {});
  ~DistributedRun();

  // Optional: a clock to measure the optimiser's own long computations (asking a round, telling
  // one: policy-gradient training) so that they count against no worker's deadline.
  void set_clock(std::function<double()> clock) { clock_ = std::move(clock); }
  // Optional: whether the transport can deliver a batch to `worker` now (the ROS node: its own
  // request topic has a subscriber; it opens the topic on the first call). Called for each
  // heartbeat that passed every check; until it answers true the heartbeat makes no live worker,
  // so no batch goes out before the worker can hear it, and a worker that lost its connection
  // loses its batches as a silent one does. Unset: every accepted heartbeat counts.
  using Reachability = std::function<bool(const std::string& worker)>;
  void set_reachability(Reachability reachable) { reachable_ = std::move(reachable); }

  const ExtractQD& algorithm() const { return *algorithm_; }
  ExtractQD& mutable_algorithm() { return *algorithm_; }
  const std::string& run_id() const { return run_id_; }
  const FarmConfig& config() const { return config_; }
  const WorkerHealth& health() const { return health_; }

  // Accepts a worker's heartbeat when it speaks kProtocolVersion and announces the run's task,
  // genotype size and descriptor size (else the worker is refused, see take_refusals); a progress
  // report on one of its open batches restarts that batch's deadline.
  void heartbeat(const Heartbeat& heartbeat, double now);
  // Refusals since the last call, at most one per worker and reason every 10 s.
  std::vector<WorkerRefusal> take_refusals();
  ReceiveReport receive(ResultBatch batch, double now);
  // Optional: `count` empty results whose sample buffers come from results told earlier, for the
  // transport to fill before receive(): in a long run, results then cost no allocation.
  std::vector<ReceivedResult> result_buffers(std::size_t count);
  // Live: opens rounds when due, starts the final correction, sends, resends, audits, probes, gives
  // up on hopeless jobs. Returns the batches to publish (signed when a key is set).
  std::vector<RequestBatch> step(double now);
  // Optional: batches step() returned, once published. The next batches are built in them, reusing
  // their buffers (the jobs, each genotype's storage), so sending costs no allocation per job.
  void recycle(std::vector<RequestBatch>&& published);
  // Live: whether step() has work it should do at once: a round to open, jobs or copies queued
  // (resends, audits, corrections), the run to finish. What the clock decides (deadlines, dead
  // workers, probes, sweeps) is not included: step at least every few milliseconds as well. Lets
  // the node skip the step after an answer that changed nothing, a cost that would otherwise grow
  // with the number of workers (each answers its own batches).
  bool step_wanted() const;
  // The optimiser was busy for `seconds` outside the run's own calls.
  void pause(double seconds);
  // An operator's pause (a robot to reset or recharge): while paused, step() sends nothing (no new
  // round, batch, resend or correction) and no deadline runs; answers to batches already out are
  // still taken. Resuming shifts every open batch's deadline by the time paused.
  void set_dispatching_paused(bool paused, double now);
  bool dispatching_paused() const { return paused_; }

  // Workers that may get work now (live, not quarantined or banned, out of back-off).
  std::vector<std::string> eligible_workers(double now) const;
  std::vector<std::string> live_workers(double now) const { return dispatcher_.live_workers(now); }
  FarmStats stats(double now) const;

  // Re-evaluations of the current top layer through the workers (R samples each), or, with
  // `noise_free`, one noise-free evaluation each (external tasks whose evaluators have a ground truth).
  std::shared_ptr<const Correction> start_correction(std::uint64_t reevaluations, bool noise_free = false);
  bool finished(const Correction& correction) const;
  CorrectedArchive corrected(const Correction& correction) const;

  // The run is over: every generation closed and the final correction (ground truth, or R
  // re-evaluations through the workers) done.
  bool done() const { return done_; }
  const CorrectedArchive& final_correction() const { return final_; }

  // The unsettled jobs of open rounds and corrections, what each waits for (diagnostics).
  std::string describe_unsettled(std::size_t limit = 20) const;

  // Decisions taken from the clock since the last call, to record for a replay.
  std::vector<FarmDecision> take_decisions();

  // Replay: a request the live run sent (checked against the replayed algorithm's jobs; a
  // round is opened when its first request arrives), and a decision it took.
  void record_sent(const RequestBatch& request);
  void apply(const FarmDecision& decision);
  // Replay: generations the bag may still close (stops before asking beyond the run).
  bool round_open() const;

 private:
  struct Entry;
  struct Group;
  struct SentBatch;
  // The ledger line of an unsettled or held job of an open group, or null.
  Entry* entry_of(std::uint64_t job_id);
  const Entry* entry_of(std::uint64_t job_id) const;
  // A group with room for `jobs` ledger lines from `first_id` on (a recycled one when there is one).
  std::unique_ptr<Group> new_group(bool round, std::uint64_t first_id, std::size_t jobs);
  void close_batches();                                // batches left with no open job (after a group finished)
  std::uint32_t worker_id(const std::string& worker);  // interned: the same index for the same name
  const std::string& worker_name(std::uint32_t id) const { return worker_names_[id]; }
  bool is_credible(const Answer& answer) const;  // may confirm a value (an OK answer, or from a proven worker)
  // A stamp no ledger line carries yet: marks the jobs of one batch while it is sent or received.
  std::uint64_t next_mark() { return mark_ += 2; }
  void shift_batch_clocks(double seconds);  // of the batches an answer may still come to

  // validation (distributed_receive.cpp)
  ReceiveReport receive_probe(const SentBatch& batch, const ResultBatch& results, double now);
  std::string check_contents(const Entry& entry, const EvaluationResult& result) const;
  void reject(ReceiveReport& report, const std::string& worker, const std::string& reason, const std::string& detail,
              std::map<std::string, std::size_t>& by_reason, std::size_t& shown);

  // the ledger (distributed_settle.cpp)
  void open_round();
  void add_answer(Entry& entry, Answer answer, double now);
  void evaluate(Entry& entry, double now);
  void settle(Entry& entry, std::size_t answer_index);
  void settle_failed(Entry& entry, const std::string& why);
  void unsettle(Entry& entry);
  void waive(Entry& entry, const std::string& why);
  void flush(double now);  // pending bans, then finished groups
  void finish_group(Group& group, double now);
  void request_copies(Entry& entry, double now);
  bool disagreement_pending(const Entry& entry, double now) const;  // a tie still worth waiting out
  void ban(const std::string& worker, const std::string& why, double now);
  std::size_t need(const Entry& entry, bool value_ok, std::size_t classes) const;
  std::vector<std::size_t> credible_support(const Entry& entry, const std::vector<std::size_t>& klass,
                                            std::size_t classes) const;

  // dispatching (distributed_run.cpp)
  std::vector<RequestBatch> publish(const std::vector<Assignment>& assignments, double now, BatchPurpose purpose);
  const Job* job_of(std::uint64_t id) const;
  void update_deadlines();
  void handle_late(double now);
  void handle_unplaced(double now);
  void handle_exhausted(double now);
  std::vector<RequestBatch> send_probes(double now);
  void timed(const std::function<void()>& work);
  bool audited(std::uint64_t job_id) const;
  void log(LogLevel level, const std::string& text) const {
    if (log_) log_(level, text);
  }
  void log_throttled(LogLevel level, const std::string& key, double now, double period, const std::string& text);
  void refuse_worker(const std::string& worker, const std::string& what, double now, const std::string& reason);
  void note_progress(const Heartbeat& heartbeat, double now);
  void note_unreachable(const std::string& worker, double now);

  const Experiment& experiment_;
  FarmConfig config_;
  MessageKey key_;
  std::string run_id_;
  Mode mode_;
  Logger log_;
  std::function<double()> clock_;
  Reachability reachable_;
  std::map<std::string, double> unreachable_since_;  // accepted heartbeats, no way to reach the worker yet
  std::unique_ptr<ExtractQD> algorithm_;
  Dispatcher dispatcher_;
  WorkerHealth health_;

  std::vector<std::unique_ptr<Group>> groups_;        // open rounds and corrections, with their ledgers
  std::vector<std::unique_ptr<Group>> spare_groups_;  // finished ones, for their buffers
  std::vector<RequestBatch> spare_requests_;          // published ones handed back (recycle)
  std::vector<EvaluationResult> spare_results_;       // emptied told results, with their buffers
  std::vector<std::string> worker_names_;             // by worker index
  std::unordered_map<std::string, std::uint32_t> worker_ids_;
  std::uint64_t mark_ = 0;
  std::map<std::uint64_t, SentBatch> batches_;  // sent batches, recent closed ones too
  std::set<std::uint64_t> open_batches_;        // ... not closed yet
  std::deque<std::uint64_t> closed_batches_;    // ... closed, oldest first
  std::set<std::uint64_t> closed_unanswered_;   // ... closed before their answer came (its time still counts)
  std::uint64_t highest_batch_ = 0;
  std::vector<std::shared_ptr<Correction>> corrections_;
  std::shared_ptr<Correction> final_run_correction_;
  std::uint64_t next_correction_tag_ = 1;
  bool done_ = false;
  double last_sweep_ = -1e300;
  CorrectedArchive final_;
  std::vector<FarmDecision> decisions_;
  struct PendingBan {
    std::string worker;
    std::string why;
  };
  std::vector<PendingBan> pending_bans_;
  std::set<std::uint64_t> copy_retry_;      // copies to ask for again (no worker could take them)
  std::set<std::uint64_t> replay_ignored_;  // replay: batches of correction jobs only
  std::map<std::string, double> heartbeat_stamps_;
  std::map<std::string, double> throttle_;
  std::vector<std::uint64_t> applied_unverified_;  // by worker index: its answers applied alone in closed rounds
  FarmStats counters_;
  std::vector<WorkerRefusal> refusals_;
  bool paused_ = false;
  double paused_since_ = 0.0;
};

}  // namespace eqd
