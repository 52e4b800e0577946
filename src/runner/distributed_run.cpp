// DistributedRun: construction, heartbeats, the step (rounds, dispatching, deadlines, late
// batches, probes), corrections and statistics. Receiving and validating results is in
// distributed_receive.cpp, settling jobs in distributed_settle.cpp.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include "distributed_run_internal.hpp"
#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/random.hpp"

namespace eqd {

namespace {
constexpr std::uint64_t kAuditStream = 0x4155444954534545ULL;  // "AUDITSEE": apart from every other stream

std::string secs(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.2f s", s);
  return buffer;
}
}  // namespace

void FarmConfig::validate(const std::string& prefix) const {
  if (!(dispatch.worker_timeout_s > 0) || !std::isfinite(dispatch.worker_timeout_s))
    throw std::invalid_argument("parameter '" + prefix + "worker_timeout' must be > 0");
  if (!(dispatch.result_timeout_s > 0) || !std::isfinite(dispatch.result_timeout_s))
    throw std::invalid_argument("parameter '" + prefix + "result_timeout' must be > 0");
  if (dispatch.chunks_per_worker < 1)
    throw std::invalid_argument("parameter '" + prefix + "chunks_per_worker' must be >= 1");
  if (dispatch.max_attempts < 1) throw std::invalid_argument("parameter '" + prefix + "max_attempts' must be >= 1");
  if (!(audit_fraction >= 0.0 && audit_fraction <= 1.0))
    throw std::invalid_argument("parameter '" + prefix + "audit_fraction' must lie in [0, 1]");
  health.validate(prefix);
}

std::string FarmConfig::to_yaml() const {
  YAML::Node n(YAML::NodeType::Map);
  n["audit_fraction"] = audit_fraction;
  n["health"] = health.enabled;
  n["confirm_failures"] = health.confirm_failures;
  n["max_attempts"] = dispatch.max_attempts;
  return YAML::Dump(n);
}

FarmConfig FarmConfig::from_yaml(const std::string& text) {
  FarmConfig c;
  YAML::Node n;
  try {
    n = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(std::string("farm_config is not YAML: ") + e.what());
  }
  ConfigReader r(n, "farm_config");
  c.audit_fraction = r.real_in("audit_fraction", 0.0, 0.0, 1.0);
  c.health.enabled = r.boolean("health", true);
  c.health.confirm_failures = r.boolean("confirm_failures", true);
  c.dispatch.max_attempts = r.count("max_attempts", c.dispatch.max_attempts, 1);
  return c;
}

DistributedRun::DistributedRun(const Experiment& experiment, FarmConfig config, MessageKey key, std::string run_id,
                               Mode mode, Logger log)
    : experiment_(experiment),
      config_(std::move(config)),
      key_(std::move(key)),
      run_id_(std::move(run_id)),
      mode_(mode),
      log_(std::move(log)),
      algorithm_(std::make_unique<ExtractQD>(experiment.algorithm, experiment.task->spec(), experiment.run.seed)),
      dispatcher_(config_.dispatch),
      health_(config_.health, log_) {
  config_.validate("~");
  if (run_id_.empty()) throw std::invalid_argument("DistributedRun: empty run id");
}

DistributedRun::~DistributedRun() = default;

bool DistributedRun::audited(std::uint64_t job_id) const {
  if (!(config_.audit_fraction > 0.0) || is_correction_job(job_id)) return false;
  const std::uint64_t draw = derive_seed(experiment_.run.seed ^ kAuditStream, job_id);
  return static_cast<double>(draw >> 11) * 0x1.0p-53 < config_.audit_fraction;
}

void DistributedRun::log_throttled(LogLevel level, const std::string& key, double now, double period,
                                   const std::string& text) {
  const auto it = throttle_.find(key);
  if (it != throttle_.end() && now - it->second < period) return;
  throttle_[key] = now;
  log(level, text);
}

void DistributedRun::timed(const std::function<void()>& work) {
  if (!clock_) {
    work();
    return;
  }
  const double begin = clock_();
  work();
  pause(clock_() - begin);
}

void DistributedRun::pause(double seconds) {
  if (!(seconds > 0.0)) return;
  dispatcher_.pause(seconds);
  health_.pause(seconds);
  shift_batch_clocks(seconds);
}

// Only batches an answer may still come to: the thousands of answered closed ones kept for
// duplicate detection would make every pause (one per ask and tell) cost as much as the run is old.
void DistributedRun::shift_batch_clocks(double seconds) {
  for (const std::set<std::uint64_t>* ids : {&open_batches_, &closed_unanswered_}) {
    for (std::uint64_t id : *ids) {
      SentBatch& b = batches_.at(id);
      b.sent += seconds;
      b.progress_at += seconds;
    }
  }
}

void DistributedRun::set_dispatching_paused(bool paused, double now) {
  if (paused == paused_) return;
  paused_ = paused;
  if (paused) {
    paused_since_ = now;
    log(LogLevel::kInfo, "dispatching paused: no new batch until resumed; answers to the " +
                             std::to_string(open_batches_.size()) + " batches out are still taken");
    return;
  }
  // Heartbeats went on while paused, so liveness is current: only the deadlines move.
  const double seconds = std::max(0.0, now - paused_since_);
  dispatcher_.shift_deadlines(seconds);
  health_.pause(seconds);
  shift_batch_clocks(seconds);
  log(LogLevel::kInfo, "dispatching resumed after " + secs(seconds));
}

std::vector<WorkerRefusal> DistributedRun::take_refusals() {
  std::vector<WorkerRefusal> out;
  out.swap(refusals_);
  return out;
}

void DistributedRun::refuse_worker(const std::string& worker, const std::string& what, double now,
                                   const std::string& reason) {
  const std::string key = "refuse " + what + " " + worker;
  const auto it = throttle_.find(key);
  if (it != throttle_.end() && now - it->second < 10.0) return;
  throttle_[key] = now;
  log(LogLevel::kWarn, "ignoring worker " + worker + ": " + reason);
  refusals_.push_back({worker, reason});
}

void DistributedRun::heartbeat(const Heartbeat& hb, double now) {
  const TaskSpec& spec = experiment_.task->spec();
  const std::string& task = spec.name;
  if (hb.protocol_version != kProtocolVersion) {
    refuse_worker(hb.worker, "protocol", now,
                  "it speaks protocol version " + std::to_string(hb.protocol_version) +
                      (hb.protocol_version == 0 ? " (none announced)" : "") + ", this optimiser speaks version " +
                      std::to_string(kProtocolVersion) + " (docs/protocol.md): it gets no work");
    return;
  }
  if (hb.task.empty()) return;  // a worker still waiting for experiment_config
  if (hb.task != task) {
    refuse_worker(hb.worker, "task", now, "it serves task '" + hb.task + "', this run needs '" + task + "'");
    return;
  }
  if (hb.genotype_size != spec.genotype.dimension()) {
    refuse_worker(hb.worker, "genotype", now,
                  "it announces genotype_size " + std::to_string(hb.genotype_size) + ", task '" + task + "' has " +
                      std::to_string(spec.genotype.dimension()) + " genes");
    return;
  }
  if (hb.descriptor_size != spec.descriptor.dimension()) {
    refuse_worker(hb.worker, "descriptor", now,
                  "it announces descriptor_size " + std::to_string(hb.descriptor_size) + ", task '" + task + "' has " +
                      std::to_string(spec.descriptor.dimension()) + " descriptor dimensions");
    return;
  }
  if (key_.enabled()) {
    if (!key_.verify(hb)) {
      ++counters_.unsigned_rejected;
      refuse_worker(hb.worker, "unsigned", now,
                    std::string("its heartbeat ") +
                        (hb.signature.empty() ? "is unsigned" : "has a tag that does not verify") +
                        " and this run requires the shared key (~key_file): it gets no work");
      return;
    }
    auto [it, fresh] = heartbeat_stamps_.emplace(hb.worker, hb.stamp);
    if (!fresh) {
      if (hb.stamp < it->second) return;  // an old heartbeat sent again
      it->second = hb.stamp;
    }
  }
  if (reachable_ && !reachable_(hb.worker)) {
    note_unreachable(hb.worker, now);
    return;
  }
  unreachable_since_.erase(hb.worker);
  if (!health_.find(hb.worker))
    log(LogLevel::kInfo, "worker " + hb.worker + " joined (" + std::to_string(hb.threads) + " evaluation threads)");
  health_.record(hb.worker);
  dispatcher_.heartbeat(hb.worker, now);
  note_progress(hb, now);
}

void DistributedRun::note_unreachable(const std::string& worker, double now) {
  const double since = unreachable_since_.emplace(worker, now).first->second;
  // A moment is normal (the connection is being made); longer, the worker listens elsewhere.
  if (now - since < config_.dispatch.worker_timeout_s) return;
  log_throttled(LogLevel::kWarn, "unreachable " + worker, now, 10.0,
                "worker " + worker + " heartbeats but has not been reachable for " + secs(now - since) +
                    " (it does not subscribe to its own request topic, docs/protocol.md): it gets no work");
}

void DistributedRun::note_progress(const Heartbeat& hb, double now) {
  if (hb.progress_batch == 0 || paused_) return;
  const auto it = batches_.find(hb.progress_batch);
  if (it == batches_.end()) return;
  SentBatch& b = it->second;
  // Only the batch's own worker, while the batch is out and on time, and only real progress.
  if (b.worker != hb.worker || b.answered || b.late || b.closed || hb.progress <= b.progress) return;
  b.progress = hb.progress;
  b.progress_at = now;
}

std::vector<std::string> DistributedRun::eligible_workers(double now) const {
  std::vector<std::string> out;
  for (const std::string& w : dispatcher_.live_workers(now))
    if (health_.may_receive(w, now)) out.push_back(w);
  return out;
}

FarmStats DistributedRun::stats(double now) const {
  FarmStats s = counters_;
  s.resent_jobs = dispatcher_.resent_jobs();
  s.live_workers = 0;
  s.quarantined_workers = 0;
  for (const std::string& w : dispatcher_.live_workers(now)) {
    if (health_.banned(w)) continue;
    if (health_.quarantined(w)) {
      ++s.quarantined_workers;
    } else {
      ++s.live_workers;
    }
  }
  s.banned_workers = health_.in_state(WorkerState::kBanned).size();
  return s;
}

bool DistributedRun::round_open() const {
  for (const auto& g : groups_)
    if (g->round) return true;
  return false;
}

void DistributedRun::open_round() {
  const std::vector<Job>* jobs = nullptr;
  timed([&] { jobs = &algorithm_->ask(); });
  const std::uint64_t first = jobs->empty() ? 0 : jobs->front().id;
  std::vector<std::uint64_t> ids;
  ids.reserve(jobs->size());
  for (std::size_t i = 0; i < jobs->size(); ++i) {
    if ((*jobs)[i].id != first + i)
      throw std::logic_error("the algorithm asked for jobs with non-consecutive ids (job " +
                             std::to_string((*jobs)[i].id) + " after " + std::to_string(first + i - 1) + ")");
    ids.push_back(first + i);
  }
  groups_.push_back(new_group(true, first, jobs->size()));
  if (mode_ == Mode::kLive) dispatcher_.submit(ids);
}

std::shared_ptr<const DistributedRun::Correction> DistributedRun::start_correction(std::uint64_t reevaluations,
                                                                                   bool noise_free) {
  auto c = std::make_shared<Correction>();
  c->tag = next_correction_tag_++;
  c->reevaluations = noise_free ? 1 : reevaluations;
  c->noise_free = noise_free;
  c->entries = top_layer_entries(algorithm_->container());
  c->jobs = corrected_archive_jobs(algorithm_->container(), c->reevaluations, experiment_.run.seed);
  for (Job& job : c->jobs) job.noise_free = noise_free;
  std::vector<std::uint64_t> ids;
  for (std::size_t i = 0; i < c->jobs.size(); ++i) {
    c->jobs[i].id = correction_job_id(c->tag, i);
    ids.push_back(c->jobs[i].id);
  }
  std::unique_ptr<Group> group = new_group(false, correction_job_id(c->tag, 0), ids.size());
  group->correction = c;
  c->results.resize(c->jobs.size());
  c->finished = ids.empty();
  corrections_.push_back(c);
  if (!ids.empty()) {
    groups_.push_back(std::move(group));
    if (mode_ == Mode::kLive) dispatcher_.submit(ids);
  }
  return c;
}

bool DistributedRun::finished(const Correction& c) const { return c.finished; }

CorrectedArchive DistributedRun::corrected(const Correction& c) const {
  return correct_entries(c.entries, algorithm_->container().geometry(), *experiment_.task, &c.results);
}

const Job* DistributedRun::job_of(std::uint64_t id) const {
  if (!is_correction_job(id)) return algorithm_->find_job(id);
  const std::uint64_t tag = (id & ~kCorrectionBit) >> 40;
  const std::size_t index = static_cast<std::size_t>((id & ((1ULL << 40) - 1)) - 1);
  for (const auto& c : corrections_)
    if (c->tag == tag && index < c->jobs.size()) return &c->jobs[index];
  return nullptr;
}

std::vector<FarmDecision> DistributedRun::take_decisions() {
  std::vector<FarmDecision> out;
  out.swap(decisions_);
  return out;
}

void DistributedRun::recycle(std::vector<RequestBatch>&& published) {
  for (RequestBatch& r : published)
    if (spare_requests_.size() < 64) spare_requests_.push_back(std::move(r));
  published.clear();
}

std::vector<RequestBatch> DistributedRun::publish(const std::vector<Assignment>& assignments, double now,
                                                  BatchPurpose purpose) {
  std::vector<RequestBatch> out;
  for (const Assignment& a : assignments) {
    const BatchPurpose p =
        purpose == BatchPurpose::kProbe ? purpose : (a.copy ? BatchPurpose::kCopy : BatchPurpose::kWork);
    RequestBatch r;
    if (!spare_requests_.empty()) {
      r = std::move(spare_requests_.back());
      spare_requests_.pop_back();
    }
    std::size_t jobs = 0;  // jobs filled in r (its earlier ones are overwritten in place)
    r.signature.clear();
    r.run_id = run_id_;
    r.worker = a.worker;
    r.batch_id = a.batch_id;
    r.generation = algorithm_->generation();
    r.task = experiment_.task->spec().name;
    r.purpose = p;
    SentBatch sb;
    sb.worker = a.worker;
    sb.sent = now;
    sb.purpose = p;
    const std::uint32_t worker = worker_id(a.worker);
    const std::uint64_t mark = next_mark();
    for (std::uint64_t id : a.job_ids) {
      Entry* e = entry_of(id);
      if (!e || e->mark == mark) continue;  // never the same job twice in one batch
      e->mark = mark;
      const Job* job = job_of(id);
      if (p == BatchPurpose::kCopy && e->queued_copies > 0) {
        --e->queued_copies;
        ++e->copies_sent;
      }
      if (!job) continue;
      if (p != BatchPurpose::kProbe) {
        add_to(e->holders, worker);
        add_to(e->asked, worker);
      }
      if (p != BatchPurpose::kWork) counters_.copy_evaluations += job->samples;
      if (jobs < r.jobs.size()) {
        r.jobs[jobs] = *job;
      } else {
        r.jobs.push_back(*job);
      }
      ++jobs;
      sb.job_ids.push_back(id);
      sb.samples += job->samples;
      if (p == BatchPurpose::kProbe) sb.probe_jobs.push_back(*job);
    }
    r.jobs.resize(jobs);
    highest_batch_ = std::max(highest_batch_, a.batch_id);
    if (r.jobs.empty()) {
      dispatcher_.answered(a.batch_id);
      continue;
    }
    health_.sent(a.worker, r.jobs.size());
    batches_[a.batch_id] = std::move(sb);
    open_batches_.insert(a.batch_id);
    key_.sign(r);
    out.push_back(std::move(r));
  }
  return out;
}

void DistributedRun::update_deadlines() {
  const double per_sample = experiment_.task->evaluation_deadline();
  std::map<std::string, std::size_t> jobs_ahead;
  std::map<std::string, std::uint64_t> samples_ahead;
  std::map<std::string, double> progress_at;  // latest progress on the worker's batches so far
  for (std::uint64_t id : open_batches_) {
    const SentBatch& b = batches_.at(id);
    if (b.late) continue;
    // Progress restarts the clock, of this batch and of the later ones waiting behind it: a slow
    // evaluation that reports is not resent early.
    double& progressed = progress_at.emplace(b.worker, -1e300).first->second;
    progressed = std::max(progressed, b.progress_at);
    if (b.answered) continue;
    const std::size_t jobs = jobs_ahead[b.worker] += b.job_ids.size();
    const std::uint64_t samples = samples_ahead[b.worker] += b.samples;
    const double start = std::max(b.sent, progressed);
    const bool beyond_timeout = per_sample > 0.0 || start > b.sent;
    if (!config_.health.enabled && !beyond_timeout) continue;  // the dispatcher's result_timeout
    double deadline =
        config_.health.enabled ? health_.deadline(b.worker, start, jobs) : start + config_.dispatch.result_timeout_s;
    // The task's own deadline per sample, for every sample the worker has before this batch ends.
    if (per_sample > 0.0) deadline = std::max(deadline, start + per_sample * static_cast<double>(samples));
    if (beyond_timeout) {
      dispatcher_.extend_deadline(id, deadline);
    } else {
      dispatcher_.set_deadline(id, deadline);
    }
  }
}

void DistributedRun::handle_late(double now) {
  for (const LateBatch& lb : dispatcher_.take_late()) {
    const auto it = batches_.find(lb.batch_id);
    if (it == batches_.end() || it->second.answered) continue;
    SentBatch& b = it->second;
    b.late = true;
    const std::uint32_t worker = worker_id(b.worker);
    for (std::uint64_t id : b.job_ids)
      if (Entry* e = entry_of(id)) remove_from(e->holders, worker);
    if (!lb.worker_dead) {
      ++health_.record(b.worker).late;
      ++counters_.late_batches;
      const std::string why = "batch " + std::to_string(lb.batch_id) + " (" + std::to_string(b.job_ids.size()) +
                              " jobs) unanswered after " + secs(now - b.sent);
      if (b.purpose == BatchPurpose::kProbe) {
        health_.probe_failed(b.worker, why, now);
      } else {
        health_.fault(b.worker, "missed a deadline: " + why, now);
      }
    }
    // A job that has answers already needs copies, not the primary resend the dispatcher makes.
    for (std::uint64_t id : lb.job_ids) {
      Entry* e = entry_of(id);
      if (e && (b.purpose == BatchPurpose::kCopy || !e->answers.empty())) evaluate(*e, now);
    }
  }
}

void DistributedRun::handle_exhausted(double) {
  for (std::uint64_t id : dispatcher_.take_exhausted()) {
    Entry* found = entry_of(id);
    if (!found || found->settled) continue;
    Entry& e = *found;
    e.primary_exhausted = true;
    if (!e.holders.empty()) {  // a copy is still out: its answer decides
      dispatcher_.reopen(id);
      continue;
    }
    const std::string why =
        "no valid answer from any worker after " + std::to_string(config_.dispatch.max_attempts) + " attempts";
    log(LogLevel::kError, "job " + std::to_string(id) + " got " + why + "; counted as a failed evaluation");
    decisions_.push_back({FarmDecision::Kind::kGiveUp, id, why});
    settle_failed(e, why);
  }
}

std::vector<RequestBatch> DistributedRun::send_probes(double now) {
  std::vector<RequestBatch> out;
  const std::vector<std::string> live = dispatcher_.live_workers(now);
  for (const std::string& w : health_.in_state(WorkerState::kQuarantined)) {
    if (!std::binary_search(live.begin(), live.end(), w) || !health_.probe_due(w, now)) continue;
    // One job other workers hold: the probe costs the run nothing, its answer counts for nothing.
    const std::uint32_t id = worker_id(w);
    const Entry* pick = nullptr;
    for (const auto& g : groups_) {
      for (const Entry& e : g->entries) {
        if (!e.settled && !e.holders.empty() && !contains(e.holders, id)) {
          pick = &e;
          break;
        }
      }
      if (pick) break;
    }
    if (!pick) continue;
    health_.probe_sent(w, now);
    auto batch = publish({dispatcher_.send_to(w, {pick->job_id}, now)}, now, BatchPurpose::kProbe);
    for (auto& r : batch) out.push_back(std::move(r));
  }
  return out;
}

bool DistributedRun::step_wanted() const {
  if (mode_ != Mode::kLive || paused_ || done_) return false;
  const std::uint64_t total = experiment_.run.generations;
  // The conditions under which step() opens a round or starts the final correction.
  const bool round_due = !round_open() && (algorithm_->generation_open() || algorithm_->generation() < total);
  const bool correction_due = algorithm_->generation() >= total && !final_run_correction_;
  return round_due || correction_due || dispatcher_.queued() > 0 || !copy_retry_.empty() || !pending_bans_.empty();
}

std::vector<RequestBatch> DistributedRun::step(double now) {
  std::vector<RequestBatch> out;
  if (mode_ != Mode::kLive || paused_) return out;
  const std::uint64_t total = experiment_.run.generations;
  if (!round_open() && (algorithm_->generation_open() || algorithm_->generation() < total)) open_round();
  if (algorithm_->generation() >= total && !final_run_correction_ && !done_) {
    if (experiment_.task->has_ground_truth()) {
      final_ = correct_archive(algorithm_->container(), *experiment_.task, nullptr);
      done_ = true;
    } else {
      final_run_correction_ = std::const_pointer_cast<Correction>(
          start_correction(experiment_.run.reevaluations, experiment_.task->evaluators_have_ground_truth()));
      if (final_run_correction_->finished) {
        final_ = corrected(*final_run_correction_);
        done_ = true;
      }
    }
  }
  // Deadlines first (late batches and dead workers), so a worker that just faulted is not
  // handed new work in this same step.
  update_deadlines();
  dispatcher_.poll(now, {});
  handle_late(now);
  handle_exhausted(now);
  std::vector<std::string> eligible = eligible_workers(now);
  std::vector<std::string> fallback;  // quarantined workers take copies nobody else can
  for (const std::string& w : dispatcher_.live_workers(now))
    if (health_.quarantined(w)) fallback.push_back(w);
  if (eligible.empty()) {
    // Everyone live is quarantined: use them anyway rather than stall (never a banned one).
    for (const std::string& w : dispatcher_.live_workers(now))
      if (!health_.banned(w)) eligible.push_back(w);
    if (!eligible.empty() && (dispatcher_.queued() > 0))
      log_throttled(LogLevel::kWarn, "all quarantined", now, 30.0,
                    "every live worker is quarantined; sending work to them anyway");
  }
  std::vector<RequestBatch> sent = publish(dispatcher_.poll(now, eligible, fallback), now, BatchPurpose::kWork);
  // Audited jobs just sent once: their second copy goes to another worker now.
  bool copies = false;
  for (const RequestBatch& r : sent) {
    if (r.purpose != BatchPurpose::kWork) continue;
    for (const Job& j : r.jobs) {
      Entry* e = entry_of(j.id);
      if (!e || !e->audited) continue;
      request_copies(*e, now);
      copies = copies || e->queued_copies > 0;
    }
  }
  for (std::uint64_t id : copy_retry_)
    if (Entry* e = entry_of(id)) evaluate(*e, now);
  copy_retry_.clear();
  // A sweep twice a second: every unsettled job with answers but nothing out for it gets the copy
  // it needs (a safety net under the event-driven requests above).
  if (now - last_sweep_ >= 0.5) {
    last_sweep_ = now;
    for (const auto& g : groups_)
      for (Entry& e : g->entries)
        if (!e.settled && e.holders.empty() && e.queued_copies == 0) evaluate(e, now);
  }
  if (copies || dispatcher_.queued() > 0) {
    std::vector<RequestBatch> more = publish(dispatcher_.poll(now, eligible, fallback), now, BatchPurpose::kWork);
    for (auto& r : more) sent.push_back(std::move(r));
  }
  handle_unplaced(now);
  for (auto& r : sent) out.push_back(std::move(r));
  for (auto& r : send_probes(now)) out.push_back(std::move(r));
  flush(now);
  return out;
}

}  // namespace eqd
