// DistributedRun's ledger: its lines per group and worker indices, answers per job, agreement,
// copies, liars, failures nobody else saw, and telling the algorithm a round's results once every
// job of it has settled.
#include <algorithm>
#include <cstring>

#include "distributed_run_internal.hpp"

namespace eqd {

namespace {

template <typename T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// Classes of equal answers: rep[c] is the first answer of class c, klass[i] the class of answer i.
void classify(const std::vector<DistributedRun::Answer>& answers, std::vector<std::size_t>& rep,
              std::vector<std::size_t>& klass, std::vector<std::size_t>& support) {
  rep.clear();
  support.clear();
  klass.assign(answers.size(), 0);
  for (std::size_t i = 0; i < answers.size(); ++i) {
    std::size_t c = 0;
    while (c < rep.size() && !same_value(answers[rep[c]].result, answers[i].result)) ++c;
    if (c == rep.size()) {
      rep.push_back(i);
      support.push_back(0);
    }
    klass[i] = c;
    ++support[c];
  }
}

}  // namespace

bool same_value(const EvaluationResult& a, const EvaluationResult& b) {
  if (a.ok != b.ok) return false;
  if (!a.ok) return true;
  if (!same_bits(a.fitness, b.fitness) || !same_bits(a.descriptors, b.descriptors)) return false;
  if (a.trajectories.size() != b.trajectories.size()) return false;
  for (std::size_t i = 0; i < a.trajectories.size(); ++i) {
    const Trajectory& x = a.trajectories[i];
    const Trajectory& y = b.trajectories[i];
    if (x.steps != y.steps || x.terminated != y.terminated || !same_bits(x.observations, y.observations) ||
        !same_bits(x.actions, y.actions) || !same_bits(x.rewards, y.rewards))
      return false;
  }
  return true;
}

DistributedRun::Entry* DistributedRun::entry_of(std::uint64_t job_id) {
  for (const auto& g : groups_)
    if (Entry* e = g->find(job_id)) return e;
  return nullptr;
}

const DistributedRun::Entry* DistributedRun::entry_of(std::uint64_t job_id) const {
  return const_cast<DistributedRun*>(this)->entry_of(job_id);
}

std::unique_ptr<DistributedRun::Group> DistributedRun::new_group(bool round, std::uint64_t first_id, std::size_t jobs) {
  std::unique_ptr<Group> g;
  if (spare_groups_.empty()) {
    g = std::make_unique<Group>();
  } else {
    g = std::move(spare_groups_.back());
    spare_groups_.pop_back();
  }
  g->round = round;
  g->correction.reset();
  g->first_id = first_id;
  g->entries.resize(jobs);
  g->unsettled = jobs;
  for (std::size_t i = 0; i < jobs; ++i) g->entries[i].reset(first_id + i, g.get(), i, audited(first_id + i));
  return g;
}

std::uint32_t DistributedRun::worker_id(const std::string& worker) {
  const auto [it, fresh] = worker_ids_.emplace(worker, static_cast<std::uint32_t>(worker_names_.size()));
  if (fresh) {
    worker_names_.push_back(worker);
    applied_unverified_.push_back(0);
  }
  return it->second;
}

// A failure is confirmed only by workers that have shown they can evaluate (an OK answer): two
// broken workers that fail everything must not confirm each other.
bool DistributedRun::is_credible(const Answer& a) const {
  if (a.result.ok) return true;
  const WorkerRecord* r = health_.find(worker_names_[a.worker]);
  return r && r->ok_answers > 0;
}

std::size_t DistributedRun::need(const Entry& e, bool value_ok, std::size_t classes) const {
  const bool strict = config_.audit_fraction > 0.0;
  if (e.audited) return 2;
  if (classes > 1 && strict) return 2;  // disagreement in an audited farm: a majority decides
  if (!value_ok && config_.health.enabled && config_.health.confirm_failures) return 2;
  return 1;
}

void DistributedRun::add_answer(Entry& e, Answer answer, double now) {
  e.answers.push_back(std::move(answer));
  evaluate(e, now);
}

void DistributedRun::settle(Entry& e, std::size_t index) {
  if (!e.settled) {
    e.settled = true;
    --e.group->unsettled;
  }
  e.value = index;
  e.failed = false;
  if (mode_ == Mode::kLive) dispatcher_.completed(e.job_id);
}

void DistributedRun::settle_failed(Entry& e, const std::string& why) {
  if (!e.settled) {
    e.settled = true;
    --e.group->unsettled;
  }
  e.value = Entry::kNone;
  e.failed = true;
  e.failure = why;
  if (mode_ == Mode::kLive) dispatcher_.completed(e.job_id);
}

void DistributedRun::unsettle(Entry& e) {
  if (!e.settled) return;
  e.settled = false;
  ++e.group->unsettled;
  e.value = Entry::kNone;
  e.failed = false;
  if (mode_ == Mode::kLive) dispatcher_.reopen(e.job_id);
}

void DistributedRun::waive(Entry& e, const std::string& why) {
  decisions_.push_back({FarmDecision::Kind::kWaive, e.job_id, why});
  ++counters_.waived_jobs;
  apply(decisions_.back());
  log_throttled(LogLevel::kWarn, "waive", last_sweep_, 30.0,
                "job " + std::to_string(e.job_id) + ": " + why + "; its answers decide (" +
                    std::to_string(counters_.waived_jobs) + " jobs so far went unchecked this way)");
}

void DistributedRun::apply(const FarmDecision& d) {
  Entry* found = entry_of(d.job_id);
  if (!found || found->settled) return;
  Entry& e = *found;
  if (d.kind == FarmDecision::Kind::kGiveUp || e.answers.empty()) {
    settle_failed(e, d.reason);
  } else {
    // The value with the most credible support wins; a tie between disagreeing answers fails.
    std::vector<std::size_t> rep, klass, support;
    classify(e.answers, rep, klass, support);
    const std::vector<std::size_t> credible = credible_support(e, klass, rep.size());
    std::size_t best = 0;
    bool tie = false;
    for (std::size_t c = 1; c < rep.size(); ++c) {
      if (credible[c] > credible[best]) {
        best = c;
        tie = false;
      } else if (credible[c] == credible[best]) {
        tie = true;
      }
    }
    if (!tie) {
      settle(e, rep[best]);
    } else {
      settle_failed(e, "its answers disagree and " + d.reason);
    }
  }
  if (mode_ == Mode::kReplay) flush(0.0);
}

void DistributedRun::evaluate(Entry& e, double now) {
  if (e.answers.size() == 1) {
    // One answer, one class (the common case, without the classification's buffers): it settles
    // when it alone is support enough and credible.
    const Answer& a = e.answers.front();
    if (is_credible(a) && need(e, a.result.ok, 1) <= 1) {
      if (!e.settled || e.failed || e.value != 0) settle(e, 0);
    } else {
      if (e.settled && !e.failed) unsettle(e);
      request_copies(e, now);
    }
    return;
  }
  std::vector<std::size_t> rep, klass, support;
  classify(e.answers, rep, klass, support);
  const std::size_t k = rep.size();
  if (k > 1 && !e.conflict) {
    e.conflict = true;
    e.conflict_since = now;
    ++counters_.audit_mismatches;
    std::string who;
    for (std::size_t c = 0; c < k; ++c) who += (c ? " vs " : "") + worker_name(e.answers[rep[c]].worker);
    log(LogLevel::kWarn, "answers for job " + std::to_string(e.job_id) + " disagree (" + who + ")" +
                             (mode_ == Mode::kLive ? "; another worker settles it" : ""));
  }
  const std::vector<std::size_t> credible = credible_support(e, klass, k);
  std::size_t chosen = Entry::kNone;
  for (std::size_t c = 0; c < k && chosen == Entry::kNone; ++c)
    if (credible[c] >= need(e, e.answers[rep[c]].result.ok, k)) chosen = c;
  if (chosen == Entry::kNone) {
    if (e.settled && !e.failed) unsettle(e);
    request_copies(e, now);
    return;
  }
  if (!e.settled || e.failed || klass[e.value] != chosen) settle(e, rep[chosen]);
  const bool value_ok = e.answers[rep[chosen]].result.ok;
  for (std::size_t i = 0; i < e.answers.size(); ++i) {
    if (klass[i] == chosen || e.answers[i].judged) continue;
    e.answers[i].judged = true;
    const std::string& w = worker_name(e.answers[i].worker);
    const std::string job = "job " + std::to_string(e.job_id);
    if (value_ok && !e.answers[i].result.ok) {
      ++health_.record(w).false_failures;
      health_.fault(w,
                    "reported " + job + " as failed (" + e.answers[i].result.error + ") but " +
                        worker_name(e.answers[rep[chosen]].worker) + " evaluated it",
                    now);
    } else if (support[chosen] >= 2) {
      std::string majority;
      for (std::size_t j = 0; j < e.answers.size(); ++j)
        if (klass[j] == chosen) majority += (majority.empty() ? "" : " and ") + worker_name(e.answers[j].worker);
      pending_bans_.push_back(
          {w, std::string("its answer to ") + job +
                  (value_ok ? " differs from the bit-identical samples of " : " contradicts the failure seen by ") +
                  majority});
    }
  }
}

std::vector<std::size_t> DistributedRun::credible_support(const Entry& e, const std::vector<std::size_t>& klass,
                                                          std::size_t classes) const {
  std::vector<std::size_t> support(classes, 0);
  for (std::size_t i = 0; i < e.answers.size(); ++i)
    if (is_credible(e.answers[i])) ++support[klass[i]];
  return support;
}

bool DistributedRun::disagreement_pending(const Entry& e, double now) const {
  if (!e.conflict || now - e.conflict_since >= config_.health.deadline_ceiling_s) return false;
  std::vector<std::size_t> rep, klass, support;
  classify(e.answers, rep, klass, support);
  std::vector<std::size_t> credible = credible_support(e, klass, rep.size());
  std::sort(credible.rbegin(), credible.rend());
  return credible.size() > 1 && credible[0] == credible[1];  // no majority yet: a third opinion is due
}

void DistributedRun::request_copies(Entry& e, double now) {
  if (mode_ != Mode::kLive || e.settled) return;
  std::size_t wanted = 0;
  if (e.answers.empty()) {
    // Nothing out and nothing answered (its workers were lost, banned or answered badly): send it
    // again. Else the primary is out; an audited job adds its copy once the primary is out.
    if (e.holders.empty() && e.queued_copies == 0) {
      dispatcher_.requeue(e.job_id);
      return;
    }
    if (!e.audited || e.holders.empty()) return;
    wanted = e.holders.size() + e.queued_copies >= 2 ? 0 : 1;
  } else if (e.answers.size() == 1) {  // one class, as in evaluate()
    const Answer& a = e.answers.front();
    const std::size_t support = is_credible(a) ? 1 : 0;
    wanted = need(e, a.result.ok, 1) > support + e.holders.size() + e.queued_copies ? 1 : 0;
  } else {
    std::vector<std::size_t> rep, klass, support;
    classify(e.answers, rep, klass, support);
    const std::vector<std::size_t> credible = credible_support(e, klass, rep.size());
    std::size_t best = 0;
    for (std::size_t c = 1; c < rep.size(); ++c)
      if (credible[c] > credible[best]) best = c;
    const std::size_t n = need(e, e.answers[rep[best]].result.ok, rep.size());
    const std::size_t have = credible[best] + e.holders.size() + e.queued_copies;
    wanted = n > have ? 1 : 0;
  }
  if (wanted == 0) return;
  // Copies are bounded, except for a disagreement still young enough to wait out (a third
  // worker may return within result_timeout).
  if (e.copies_sent + e.queued_copies >= config_.dispatch.max_attempts && !disagreement_pending(e, now)) {
    if (e.answers.empty() || !e.holders.empty()) return;  // answers still out come first
    waive(e, "no agreement after " + std::to_string(e.copies_sent) + " extra copies");
    return;
  }
  // Distinct answers matter, not distinct sends: a worker whose answer was lost may be asked again.
  std::vector<std::string> avoid;
  for (std::uint32_t w : e.holders) avoid.push_back(worker_name(w));
  for (const Answer& a : e.answers) avoid.push_back(worker_name(a.worker));
  for (const std::string& w : health_.in_state(WorkerState::kBanned)) avoid.push_back(w);
  if (!dispatcher_.outstanding(e.job_id)) dispatcher_.reopen(e.job_id);  // e.g. its primary sends ran out
  dispatcher_.submit_copy(e.job_id, avoid);
  ++e.queued_copies;
}

void DistributedRun::handle_unplaced(double now) {
  const std::vector<std::string> live = dispatcher_.live_workers(now);
  for (std::uint64_t id : dispatcher_.take_unplaced_copies()) {
    Entry* found = entry_of(id);
    if (!found) continue;
    Entry& e = *found;
    if (e.queued_copies > 0) --e.queued_copies;
    // Not answered yet, or still out with a worker: those answers decide first (a copy is asked
    // for again after them).
    if (e.settled || e.answers.empty() || !e.holders.empty()) continue;
    // Wait for any live worker that has not seen the job (backing off, or quarantined: it takes
    // copies); with none at all, decide now.
    bool worth_waiting = false;
    for (const std::string& w : live) {
      const std::uint32_t id = worker_id(w);
      if (!health_.banned(w) && !contains(e.holders, id) && !e.answered_by(id)) worth_waiting = true;
    }
    if (worth_waiting) {
      copy_retry_.insert(id);
    } else if (disagreement_pending(e, now)) {
      copy_retry_.insert(id);
      log_throttled(LogLevel::kWarn, "tie", now, 10.0,
                    "answers for job " + std::to_string(id) +
                        " disagree and no third worker is there to settle it; "
                        "waiting up to result_timeout for one");
    } else {
      waive(e, std::string("no other worker can ") + (e.conflict  ? "settle its disagreement"
                                                      : e.audited ? "audit it"
                                                                  : "confirm it"));
    }
  }
}

void DistributedRun::ban(const std::string& worker, const std::string& why, double now) {
  if (health_.banned(worker)) return;
  health_.ban(worker, why);
  std::size_t discarded = 0, resent = 0;
  std::vector<Entry*> touched;
  const std::uint32_t banned = worker_id(worker);
  for (const auto& g : groups_) {
    for (Entry& e : g->entries) {
      remove_from(e.holders, banned);
      for (std::size_t i = 0; i < e.answers.size(); ++i) {
        if (e.answers[i].worker != banned) continue;
        e.answers.erase(e.answers.begin() + static_cast<long>(i));
        ++discarded;
        if (!e.failed) unsettle(e);
        touched.push_back(&e);
        break;
      }
    }
  }
  for (Entry* e : touched) {
    if (e->answers.empty() && e->holders.empty()) {
      if (mode_ == Mode::kLive) dispatcher_.resend(e->job_id, worker);
      ++resent;
    } else {
      evaluate(*e, now);
    }
  }
  const std::uint64_t earlier = applied_unverified_[banned];
  log(LogLevel::kWarn,
      "banned worker " + worker + ": " + why + ". Its " + std::to_string(discarded) +
          " answers in open rounds are discarded (" + std::to_string(resent) + " jobs sent again); " +
          (earlier == 0 ? std::string("none of its answers was applied unchecked before")
                        : std::to_string(earlier) + " of its unaudited answers were applied in earlier "
                                                    "rounds before it was caught"));
}

std::string DistributedRun::describe_unsettled(std::size_t limit) const {
  std::string out;
  std::size_t n = 0;
  for (const auto& g : groups_) {
    for (const Entry& e : g->entries) {
      if (e.settled) continue;
      if (++n > limit) continue;
      const std::uint64_t id = e.job_id;
      out += "job " + std::to_string(id) + (e.audited ? " (audited)" : "") + ": answers";
      for (const Answer& a : e.answers) out += " " + worker_name(a.worker) + (a.result.ok ? "=ok" : "=failed");
      out += "; held by";
      for (std::uint32_t w : e.holders) out += " " + worker_name(w);
      out += "; asked";
      for (std::uint32_t w : e.asked) out += " " + worker_name(w);
      out += "; copies queued " + std::to_string(e.queued_copies) + ", sent " + std::to_string(e.copies_sent) +
             (dispatcher_.outstanding(id) ? "; outstanding" : "; NOT outstanding") + "\n";
    }
  }
  if (n > limit) out += "... " + std::to_string(n - limit) + " more\n";
  return out;
}

void DistributedRun::flush(double now) {
  while (!pending_bans_.empty()) {
    const PendingBan b = pending_bans_.front();
    pending_bans_.erase(pending_bans_.begin());
    ban(b.worker, b.why, now);
  }
  for (std::size_t g = 0; g < groups_.size();) {
    if (groups_[g]->unsettled == 0) {
      finish_group(*groups_[g], now);
      std::unique_ptr<Group> finished = std::move(groups_[g]);
      groups_.erase(groups_.begin() + static_cast<long>(g));
      close_batches();
      if (spare_groups_.size() < 2) spare_groups_.push_back(std::move(finished));
    } else {
      ++g;
    }
  }
}

void DistributedRun::finish_group(Group& g, double) {
  std::vector<EvaluationResult> results;
  results.reserve(g.entries.size());
  for (Entry& e : g.entries) {
    EvaluationResult r;
    if (e.failed) {
      r.job_id = e.job_id;
      r.ok = false;
      r.error = e.failure;
    } else {
      r = std::move(e.answers[e.value].result);
      if (e.answers.size() == 1 && !e.audited) ++applied_unverified_[e.answers[e.value].worker];
    }
    if (e.audited) ++counters_.audited_jobs;
    results.push_back(std::move(r));
  }
  if (g.round) {
    std::vector<TellOutcome> outcomes;
    timed([&] { outcomes = algorithm_->tell(std::move(results)); });
    for (const TellOutcome& o : outcomes)
      if (o.rejected())
        throw std::logic_error("the algorithm rejected a result the distributed run had checked: job " +
                               std::to_string(o.job_id) + ": " + o.reason);
    // tell() handed back earlier answers' buffers: kept for result_buffers(), a round's worth.
    for (EvaluationResult& r : results)
      if (spare_results_.size() < g.entries.size() && r.trajectories.empty()) spare_results_.push_back(std::move(r));
  } else {
    Correction& c = *g.correction;
    for (std::size_t k = 0; k < g.entries.size(); ++k) c.results[g.entries[k].index] = std::move(results[k]);
    c.finished = true;
    if (final_run_correction_.get() == &c) {
      final_ = corrected(c);
      done_ = true;
    }
  }
}

// Batches left with no open job close: an answer to them now only tells how fast the worker was.
void DistributedRun::close_batches() {
  for (auto it = open_batches_.begin(); it != open_batches_.end();) {
    SentBatch& b = batches_.at(*it);
    if (std::any_of(b.job_ids.begin(), b.job_ids.end(), [&](std::uint64_t id) { return entry_of(id) != nullptr; })) {
      ++it;
      continue;
    }
    b.closed = true;
    if (mode_ == Mode::kLive && !b.answered) dispatcher_.answered(*it);
    if (!b.answered) closed_unanswered_.insert(*it);
    closed_batches_.push_back(*it);
    it = open_batches_.erase(it);
  }
  // Keep the most recent closed batches only (older ones answer "no longer open").
  while (closed_batches_.size() > 4096) {
    closed_unanswered_.erase(closed_batches_.front());
    batches_.erase(closed_batches_.front());
    closed_batches_.pop_front();
  }
}

}  // namespace eqd
