// DistributedRun: the one validation path of every result (live, corrections, replay) and the
// replay's view of what the live run sent.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "distributed_run_internal.hpp"

namespace eqd {

namespace {
constexpr std::size_t kShownPerBatch = 5;  // per-result warnings of one message; the rest are summed up
}

std::string DistributedRun::check_contents(const Entry& e, const EvaluationResult& r) const {
  if (e.group->round) {
    const TellOutcome o = algorithm_->check(r);
    if (!o.rejected()) return {};
    return std::string(to_string(o.status)) + ": " + o.reason;
  }
  if (!r.ok) return {};
  const Correction& c = *e.group->correction;
  const std::size_t dim = experiment_.task->spec().descriptor.dimension();
  const std::string id = "re-evaluation job " + std::to_string(r.job_id);
  if (r.fitness.size() != c.reevaluations)
    return "wrong_sample_count: " + id + " asked for " + std::to_string(c.reevaluations) + " samples, got " +
           std::to_string(r.fitness.size());
  if (r.descriptors.size() != c.reevaluations * dim)
    return "wrong_descriptor_dimension: " + id + " needs " + std::to_string(c.reevaluations * dim) +
           " descriptor values, got " + std::to_string(r.descriptors.size());
  for (double v : r.fitness)
    if (!std::isfinite(v)) return "non_finite: " + id + " has a non-finite fitness";
  for (double v : r.descriptors)
    if (!std::isfinite(v)) return "non_finite: " + id + " has a non-finite descriptor";
  if (!r.trajectories.empty()) return "malformed_transitions: " + id + " did not ask for transitions";
  return {};
}

void DistributedRun::reject(ReceiveReport& report, const std::string& worker, const std::string& reason,
                            const std::string& detail, std::map<std::string, std::size_t>& by_reason,
                            std::size_t& shown) {
  ++report.rejected;
  ++counters_.rejected_results;
  ++by_reason[reason];
  if (shown < kShownPerBatch) {
    log(LogLevel::kWarn, "rejected result from " + worker + " (" + reason + "): " + detail);
    ++shown;
  }
}

std::vector<ReceivedResult> DistributedRun::result_buffers(std::size_t count) {
  std::vector<ReceivedResult> out(count);
  for (std::size_t i = 0; i < count && !spare_results_.empty(); ++i) {
    out[i].result = std::move(spare_results_.back());
    spare_results_.pop_back();
  }
  return out;
}

ReceiveReport DistributedRun::receive(ResultBatch b, double now) {
  ReceiveReport report;
  const std::size_t n = b.results.size();
  const std::string batch_name = "batch " + std::to_string(b.batch_id);
  auto refuse = [&](const std::string& reason, const std::string& why, bool warn = true) {
    report.rejected = n;
    report.message_rejection = reason + ": " + why;
    counters_.rejected_results += n;
    if (warn)
      log_throttled(LogLevel::kWarn, reason + " " + b.worker, now, 5.0,
                    "rejected " + std::to_string(n) + " results from '" + b.worker + "' (" + reason + "): " + why);
    return report;
  };
  if (b.run_id != run_id_)
    return refuse("foreign_run", "they are for run '" + b.run_id + "', this run is '" + run_id_ + "'");
  if (key_.enabled() && !key_.verify(b)) {
    ++counters_.unsigned_rejected;
    return refuse(b.signature.empty() ? "unsigned" : "bad_signature",
                  b.signature.empty() ? "no tag, and this run requires the shared key (~key_file)"
                                      : "the tag does not match the contents (forged, altered, or another key)");
  }
  if (mode_ == Mode::kReplay && replay_ignored_.count(b.batch_id)) return report;  // corrections: not replayed
  const auto it = batches_.find(b.batch_id);
  if (it == batches_.end())
    return refuse("unknown_batch", b.batch_id > 0 && b.batch_id <= highest_batch_
                                       ? batch_name + " is no longer open (its jobs settled long ago)"
                                       : batch_name + " was never sent");
  SentBatch& sb = it->second;
  if (sb.worker != b.worker)
    return refuse("wrong_worker", batch_name + " was sent to '" + sb.worker + "', not to '" + b.worker + "'");
  if (health_.banned(b.worker))
    return refuse("banned_worker", "worker '" + b.worker + "' is banned: " + health_.find(b.worker)->reason);
  if (sb.answered) return refuse("batch_answered", batch_name + " was answered already");
  sb.answered = true;
  closed_unanswered_.erase(b.batch_id);
  if (mode_ == Mode::kLive) dispatcher_.answered(b.batch_id);
  health_.answered(b.worker, sb.sent, sb.job_ids.size(), b.compute_time_s, now);
  if (sb.purpose == BatchPurpose::kProbe) return receive_probe(sb, b, now);
  if (sb.closed) {
    // Every job of it settled meanwhile (from other workers): only its speed is of use.
    log(LogLevel::kDebug, "late answer from " + b.worker + " to " + batch_name + ": its jobs were settled elsewhere");
    return refuse("late", batch_name + "'s jobs were settled elsewhere", false);
  }
  const bool on_time = !sb.late;
  WorkerRecord& worker = health_.record(b.worker);
  const std::uint32_t worker_index = worker_id(b.worker);
  // The batch's jobs carry `mark` until answered in this message, then `mark + 1`; jobs no longer
  // in the ledger (rare) are looked up in the batch and remembered in `stale_seen`.
  const std::uint64_t mark = next_mark();
  std::vector<std::uint64_t> stale_seen;
  std::map<std::string, std::size_t> by_reason;
  std::size_t shown = 0;
  bool malformed = false;
  bool any_failed = false;
  for (std::uint64_t id : sb.job_ids) {
    if (Entry* e = entry_of(id)) {
      remove_from(e->holders, worker_index);
      e->mark = mark;
    }
  }
  for (ReceivedResult& rr : b.results) {
    const std::uint64_t id = rr.result.job_id;
    Entry* found = entry_of(id);
    const bool in_batch = found ? (found->mark == mark || found->mark == mark + 1)
                                : std::find(sb.job_ids.begin(), sb.job_ids.end(), id) != sb.job_ids.end();
    if (!in_batch) {
      reject(report, b.worker, "not_in_batch", "job " + std::to_string(id) + " was not sent in " + batch_name,
             by_reason, shown);
      malformed = true;
      continue;
    }
    const bool repeated =
        found ? found->mark == mark + 1 : std::find(stale_seen.begin(), stale_seen.end(), id) != stale_seen.end();
    if (repeated) {
      reject(report, b.worker, "duplicate", "job " + std::to_string(id) + " is answered twice in " + batch_name,
             by_reason, shown);
      malformed = true;
      continue;
    }
    if (found) {
      found->mark = mark + 1;
    } else {
      stale_seen.push_back(id);
    }
    if (rr.status != kResultOk && rr.status != kResultFailed) {
      reject(report, b.worker, "bad_status",
             "job " + std::to_string(id) + " has unknown status " + std::to_string(rr.status), by_reason, shown);
      malformed = true;
      continue;
    }
    rr.result.ok = rr.status == kResultOk;
    if (!found) {
      reject(report, b.worker, "stale", "job " + std::to_string(id) + " has settled and its round closed", by_reason,
             shown);
      continue;
    }
    Entry& e = *found;
    if (e.answered_by(worker_index)) {
      reject(report, b.worker, "duplicate", "job " + std::to_string(id) + " was answered by " + b.worker + " already",
             by_reason, shown);
      continue;
    }
    const std::string why = check_contents(e, rr.result);
    if (!why.empty()) {
      const std::string reason = why.substr(0, why.find(':'));
      reject(report, b.worker, reason, why.substr(std::min(why.size(), reason.size() + 2)), by_reason, shown);
      malformed = true;
      continue;
    }
    if (!rr.result.ok) {
      ++worker.failures;
      any_failed = true;
    }
    ++worker.results_accepted;
    if (rr.result.ok) ++worker.ok_answers;
    ++report.accepted;
    add_answer(e, Answer{worker_index, std::move(rr.result)}, now);
  }
  worker.results_rejected += report.rejected;
  if (report.rejected > shown) {
    std::string summary;
    for (const auto& [reason, count] : by_reason)
      summary += (summary.empty() ? "" : ", ") + reason + " x" + std::to_string(count);
    log(LogLevel::kWarn, "rejected " + std::to_string(report.rejected) + " results from " + b.worker + " in " +
                             batch_name + ": " + summary);
  }
  if (malformed) {
    ++worker.rejected;
    std::string summary;
    for (const auto& [reason, count] : by_reason)
      summary += (summary.empty() ? "" : ", ") + reason + " x" + std::to_string(count);
    health_.fault(b.worker, "malformed results in " + batch_name + " (" + summary + ")", now);
  } else if (on_time && !any_failed) {
    // A batch with failures is neutral: honest failures are no fault, but a worker that fails
    // jobs others evaluate must not clear its record with them (the ledger judges those).
    health_.good(b.worker, batch_name + " answered in time", now);
  }
  // Jobs of the batch this worker left without a valid answer: send them again now (to another
  // worker when there is one); copies are re-decided by the ledger.
  for (std::uint64_t id : sb.job_ids) {
    Entry* e = entry_of(id);
    if (!e || e->settled) continue;
    if (sb.purpose == BatchPurpose::kWork && e->answers.empty() && e->holders.empty()) {
      if (mode_ == Mode::kLive) dispatcher_.resend(id, b.worker);
    } else {
      evaluate(*e, now);
    }
  }
  flush(now);
  return report;
}

ReceiveReport DistributedRun::receive_probe(const SentBatch& sb, const ResultBatch& b, double now) {
  // A probe's answer only tells whether a quarantined worker is sound again; it never counts.
  // Judged on its own (its job may have settled elsewhere meanwhile): in time, well-formed, OK.
  ReceiveReport report;
  std::string why;
  const std::size_t dim = experiment_.task->spec().descriptor.dimension();
  for (const Job& job : sb.probe_jobs) {
    const auto it = std::find_if(b.results.begin(), b.results.end(),
                                 [&](const ReceivedResult& rr) { return rr.result.job_id == job.id; });
    if (it == b.results.end()) {
      why = "no answer for its job";
    } else if (it->status != kResultOk) {
      why = it->status == kResultFailed ? "reported its job as failed" : "an unknown status";
    } else if (it->result.fitness.size() != job.samples || it->result.descriptors.size() != job.samples * dim ||
               !std::all_of(it->result.fitness.begin(), it->result.fitness.end(),
                            [](double v) { return std::isfinite(v); }) ||
               !std::all_of(it->result.descriptors.begin(), it->result.descriptors.end(),
                            [](double v) { return std::isfinite(v); }) ||
               it->result.trajectories.size() != (job.record_transitions ? job.samples : 0u)) {
      why = "a malformed answer";
    }
  }
  if (why.empty() && b.results.size() != sb.probe_jobs.size()) why = "answers for jobs it was not sent";
  if (why.empty() && sb.late) why = "late";
  report.accepted = why.empty() ? b.results.size() : 0;
  report.rejected = b.results.size() - report.accepted;
  if (why.empty()) {
    health_.good(b.worker,
                 "probe batch " + std::to_string(b.batch_id) + " answered well in " +
                     std::to_string(now - sb.sent).substr(0, 5) + " s",
                 now);
  } else {
    health_.probe_failed(b.worker, why, now);
  }
  return report;
}

void DistributedRun::record_sent(const RequestBatch& r) {
  if (mode_ != Mode::kReplay) throw std::logic_error("record_sent() is for replays");
  if (r.run_id != run_id_) return;  // another run's traffic
  if (key_.enabled() && !key_.verify(r))
    throw std::runtime_error("request batch " + std::to_string(r.batch_id) +
                             "'s tag does not verify with this key "
                             "(another --key-file than the run's, or the bag is damaged)");
  highest_batch_ = std::max(highest_batch_, r.batch_id);
  std::vector<const Job*> jobs;
  for (const Job& j : r.jobs)
    if (!is_correction_job(j.id)) jobs.push_back(&j);
  if (jobs.empty()) {
    replay_ignored_.insert(r.batch_id);
    return;
  }
  if (!round_open()) {
    if (!algorithm_->generation_open() && algorithm_->generation() >= experiment_.run.generations)
      throw std::runtime_error("batch " + std::to_string(r.batch_id) +
                               " asks for jobs after the run's last generation");
    open_round();
  }
  SentBatch sb;
  sb.worker = r.worker;
  sb.purpose = r.purpose;
  const std::uint32_t worker = worker_id(r.worker);
  for (const Job* j : jobs) {
    const Job* mine = algorithm_->find_job(j->id);
    Entry* e = entry_of(j->id);
    if (!mine || !e)
      throw std::runtime_error(
          "batch " + std::to_string(r.batch_id) + " sends job " + std::to_string(j->id) +
          ", which the replayed run does not have open (the bag does not match its configuration)");
    const bool same =
        mine->samples == j->samples && mine->noise_seed == j->noise_seed &&
        mine->genotype.size() == j->genotype.size() &&
        std::equal(mine->genotype.data(), mine->genotype.data() + mine->genotype.size(), j->genotype.data()) &&
        mine->perturbation_sigma == j->perturbation_sigma && mine->record_transitions == j->record_transitions;
    if (!same)
      throw std::runtime_error("job " + std::to_string(j->id) +
                               " differs from the recorded request: the bag does not match its configuration");
    if (r.purpose != BatchPurpose::kProbe) {
      add_to(e->holders, worker);
      add_to(e->asked, worker);
    }
    sb.job_ids.push_back(j->id);
  }
  batches_[r.batch_id] = std::move(sb);
  open_batches_.insert(r.batch_id);
}

}  // namespace eqd
