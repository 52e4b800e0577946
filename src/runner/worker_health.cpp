#include "extract_qd/runner/worker_health.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace eqd {

namespace {
std::string seconds(double s) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), s < 10 ? "%.2f s" : "%.0f s", s);
  return buffer;
}
}  // namespace

void HealthConfig::validate(const std::string& prefix) const {
  const auto bad = [&](const std::string& key, const std::string& rule) {
    return std::invalid_argument("parameter '" + prefix + key + "' " + rule);
  };
  if (max_faults < 1) throw bad("max_faults", "must be >= 1");
  if (!(backoff_s >= 0.0) || !std::isfinite(backoff_s)) throw bad("backoff", "must be >= 0");
  if (!(backoff_max_s >= backoff_s) || !std::isfinite(backoff_max_s)) throw bad("backoff_max", "must be >= backoff");
  if (!(deadline_floor_s > 0.0) || !std::isfinite(deadline_floor_s)) throw bad("deadline_floor", "must be > 0");
  if (!(deadline_factor >= 1.0) || !std::isfinite(deadline_factor)) throw bad("deadline_factor", "must be >= 1");
  if (!(deadline_ceiling_s >= deadline_floor_s)) throw bad("result_timeout", "must be >= deadline_floor");
  if (!(probe_interval_s > 0.0) || !std::isfinite(probe_interval_s)) throw bad("probe_interval", "must be > 0");
  if (!(probe_interval_max_s >= probe_interval_s) || !std::isfinite(probe_interval_max_s))
    throw bad("probe_interval_max", "must be >= probe_interval");
}

const char* to_string(WorkerState state) {
  switch (state) {
    case WorkerState::kActive: return "active";
    case WorkerState::kQuarantined: return "quarantined";
    case WorkerState::kBanned: return "banned";
  }
  return "unknown";
}

WorkerHealth::WorkerHealth(HealthConfig config, Logger log) : config_(std::move(config)), log_(std::move(log)) {
  config_.validate("~");
}

WorkerRecord& WorkerHealth::record(const std::string& worker) {
  auto it = records_.find(worker);
  if (it == records_.end()) {
    it = records_.emplace(worker, WorkerRecord{}).first;
    it->second.name = worker;
  }
  return it->second;
}

const WorkerRecord* WorkerHealth::find(const std::string& worker) const {
  const auto it = records_.find(worker);
  return it == records_.end() ? nullptr : &it->second;
}

bool WorkerHealth::may_receive(const std::string& worker, double now) const {
  const WorkerRecord* r = find(worker);
  if (!r) return true;
  if (r->state == WorkerState::kBanned) return false;
  if (!config_.enabled) return true;
  return r->state == WorkerState::kActive && now >= r->backoff_until;
}

bool WorkerHealth::banned(const std::string& worker) const {
  const WorkerRecord* r = find(worker);
  return r && r->state == WorkerState::kBanned;
}

bool WorkerHealth::quarantined(const std::string& worker) const {
  const WorkerRecord* r = find(worker);
  return r && r->state == WorkerState::kQuarantined;
}

void WorkerHealth::sent(const std::string& worker, std::size_t) { ++record(worker).batches_sent; }

void WorkerHealth::answered(const std::string& worker, double sent, std::size_t jobs, double compute_time_s,
                            double now) {
  WorkerRecord& r = record(worker);
  ++r.answered;
  if (std::isfinite(compute_time_s) && compute_time_s > 0.0) r.compute_time_s += compute_time_s;
  // A worker evaluates its batches one after another: this one started when it was sent, or
  // when the worker finished its previous one, whichever is later.
  const double start = std::max(sent, r.last_answer);
  r.last_answer = std::max(r.last_answer, now);
  if (jobs == 0 || !(now >= start)) return;
  const double per_job = (now - start) / static_cast<double>(jobs);
  r.per_job_s = r.per_job_s < 0.0 ? per_job : 0.7 * r.per_job_s + 0.3 * per_job;
}

void WorkerHealth::fault(const std::string& worker, const std::string& reason, double now) {
  WorkerRecord& r = record(worker);
  ++r.faults;
  if (!config_.enabled || r.state == WorkerState::kBanned) return;
  ++r.consecutive_faults;
  if (r.state == WorkerState::kQuarantined) return;  // its probes decide when it returns
  if (r.consecutive_faults >= config_.max_faults) {
    r.state = WorkerState::kQuarantined;
    r.reason = reason;
    ++r.quarantines;
    r.probe_interval = config_.probe_interval_s;
    r.next_probe = now + r.probe_interval;
    log(LogLevel::kWarn, "quarantined worker " + worker + " after " + std::to_string(r.consecutive_faults) +
                             " faults in a row (last: " + reason +
                             "): it gets no new batches until it answers a "
                             "probe well (first probe in " +
                             seconds(r.probe_interval) + ")");
    return;
  }
  const double wait =
      std::min(config_.backoff_max_s, config_.backoff_s * std::pow(2.0, static_cast<double>(r.consecutive_faults - 1)));
  r.backoff_until = now + wait;
  log(LogLevel::kWarn, "worker " + worker + ": " + reason + " (fault " + std::to_string(r.consecutive_faults) + " of " +
                           std::to_string(config_.max_faults) + " before quarantine); no new batch for " +
                           seconds(wait));
}

void WorkerHealth::good(const std::string& worker, const std::string& how, double now) {
  WorkerRecord& r = record(worker);
  r.consecutive_faults = 0;
  r.backoff_until = std::min(r.backoff_until, now);
  if (r.state == WorkerState::kQuarantined) {
    r.state = WorkerState::kActive;
    log(LogLevel::kInfo,
        "worker " + worker + " answers well again (" + how + "): back in service after quarantine for " + r.reason);
    r.reason.clear();
  }
}

void WorkerHealth::ban(const std::string& worker, const std::string& reason) {
  WorkerRecord& r = record(worker);
  if (r.state == WorkerState::kBanned) return;
  r.state = WorkerState::kBanned;
  r.reason = reason;
}

double WorkerHealth::farm_per_job() const {
  std::vector<double> speeds;
  for (const auto& [name, r] : records_)
    if (r.per_job_s >= 0.0 && r.state != WorkerState::kBanned) speeds.push_back(r.per_job_s);
  if (speeds.empty()) return -1.0;
  std::sort(speeds.begin(), speeds.end());
  return speeds[speeds.size() / 2];
}

double WorkerHealth::deadline(const std::string& worker, double sent, std::size_t jobs_ahead) const {
  const WorkerRecord* r = find(worker);
  double per_job = r && r->per_job_s >= 0.0 ? r->per_job_s : farm_per_job();
  if (per_job < 0.0) return sent + config_.deadline_ceiling_s;  // nothing observed yet
  const double expected = per_job * static_cast<double>(std::max<std::size_t>(jobs_ahead, 1));
  return sent + std::clamp(config_.deadline_factor * expected, config_.deadline_floor_s, config_.deadline_ceiling_s);
}

bool WorkerHealth::probe_due(const std::string& worker, double now) const {
  const WorkerRecord* r = find(worker);
  return r && config_.enabled && r->state == WorkerState::kQuarantined && now >= r->next_probe;
}

void WorkerHealth::probe_sent(const std::string& worker, double now) {
  WorkerRecord& r = record(worker);
  ++r.probes;
  r.next_probe = now + r.probe_interval;
  r.probe_interval = std::min(config_.probe_interval_max_s, 2.0 * r.probe_interval);
}

void WorkerHealth::probe_failed(const std::string& worker, const std::string& reason, double) {
  WorkerRecord& r = record(worker);
  ++r.faults;
  log(LogLevel::kDebug, "worker " + worker + " failed its probe: " + reason + "; next in " + seconds(r.probe_interval));
}

std::vector<std::string> WorkerHealth::in_state(WorkerState state) const {
  std::vector<std::string> out;
  for (const auto& [name, r] : records_)
    if (r.state == state) out.push_back(name);
  return out;
}

void WorkerHealth::pause(double s) {
  if (!(s > 0.0)) return;
  for (auto& [name, r] : records_) {
    r.last_answer += s;
    r.backoff_until += s;
    r.next_probe += s;
  }
}

}  // namespace eqd
