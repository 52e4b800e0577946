#pragma once
// A simulated farm for DistributedRun tests: workers with a behaviour, a clock that only moves
// when the test says so, message delivery with delays. No ROS, no threads.
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "extract_qd/runner/distributed_run.hpp"

namespace eqd::test {

enum class Behaviour {
  kHonest,
  kSilent,     // heartbeats, never answers
  kMalformed,  // answers every batch with a NaN fitness
  kFailing,    // answers STATUS_FAILED for everything
  kLiar,       // well-formed results with fitness 0.5 for everything
  kBadStatus,  // answers with status 7
  kUnsigned,   // a node without the key: unsigned heartbeats and results
};

struct FakeWorker {
  std::string name;
  Behaviour behaviour = Behaviour::kHonest;
  double per_job_s = 0.001;
  MessageKey key;  // what it signs with
  std::unique_ptr<TaskWorker> evaluator;
  double busy_until = 0.0;
  std::uint64_t batches = 0;
  bool alive = true;
  // Disconnected (no heartbeat, requests and answers lost) in [offline_from, offline_until).
  double offline_from = -1.0;
  double offline_until = -1.0;
  double drop_rate = 0.0;    // share of its answers lost on the way
  double hang_until = -1.0;  // heartbeats but answers nothing before this time (a hung simulator)
  bool offline(double now) const { return now >= offline_from && now < offline_until; }
  // Set: answers every job with this instead of `evaluator` (external tasks, noise-free jobs).
  std::function<EvaluationResult(const Job&)> answer_with;
  bool reports_progress = false;  // heartbeats carry its progress on the batch it is evaluating
  struct Busy {
    std::uint64_t batch;
    double start, end;
  };
  std::deque<Busy> schedule;  // the batches it evaluates, one after the other
};

inline std::string archive_text(const GridContainer& container) {
  const std::string path =
      (std::filesystem::temp_directory_path() / ("eqd_farm_archive_" + std::to_string(::getpid()) + ".csv")).string();
  write_archive_csv(path, container);
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  std::filesystem::remove(path);
  return text;
}

class Farm {
 public:
  // Every message of the run, in the order the optimiser handled it (for replays).
  struct Recorded {
    enum Kind { kRequest, kResults, kDecision } kind;
    RequestBatch request;
    ResultBatch results;
    FarmDecision decision;
  };

  Farm(const Experiment& e, FarmConfig config, MessageKey key = {}, double latency = 0.002)
      : experiment_(e), latency_(latency) {
    run = std::make_unique<DistributedRun>(e, config, key, "run-test", DistributedRun::Mode::kLive,
                                           [this](LogLevel level, const std::string& text) {
                                             log.push_back(std::string(level == LogLevel::kWarn    ? "WARN "
                                                                       : level == LogLevel::kError ? "ERROR "
                                                                                                   : "INFO ") +
                                                           text);
                                           });
  }

  FakeWorker& add(const std::string& name, Behaviour b, double per_job_s = 0.001, MessageKey key = {}) {
    auto w = std::make_unique<FakeWorker>();
    w->name = name;
    w->behaviour = b;
    w->per_job_s = per_job_s;
    w->key = key;
    if (!experiment_.task->external()) w->evaluator = experiment_.task->make_worker();
    workers_.push_back(std::move(w));
    return *workers_.back();
  }

  // Runs until the run is done or `limit` simulated seconds pass; returns the time taken.
  double run_to_end(double limit = 600.0, double dt = 0.005) {
    const double start = now;
    while (!run->done() && now - start < limit) tick(dt);
    return now - start;
  }

  void tick(double dt) {
    now += dt;
    if (now - last_beat_ >= 0.25) {
      last_beat_ = now;
      for (auto& w : workers_) {
        if (!w->alive || w->offline(now)) continue;
        Heartbeat hb;
        hb.worker = w->name;
        hb.task = experiment_.task->spec().name;
        hb.stamp = now;
        hb.threads = 1;
        hb.protocol_version = kProtocolVersion;
        hb.genotype_size = static_cast<std::uint32_t>(experiment_.task->spec().genotype.dimension());
        hb.descriptor_size = static_cast<std::uint32_t>(experiment_.task->spec().descriptor.dimension());
        while (!w->schedule.empty() && w->schedule.front().end <= now) w->schedule.pop_front();
        if (w->reports_progress && !w->schedule.empty() && now >= w->schedule.front().start) {
          const FakeWorker::Busy& b = w->schedule.front();
          hb.progress_batch = b.batch;
          hb.progress = 1 + static_cast<std::uint64_t>((now - b.start) / w->per_job_s);  // jobs begun
        }
        if (w->behaviour != Behaviour::kUnsigned) w->key.sign(hb);
        run->heartbeat(hb, now);
      }
    }
    for (RequestBatch& r : run->step(now)) {
      requests_to[r.worker] += 1;
      recorded.push_back({Recorded::kRequest, r, {}, {}});
      for (auto& w : workers_)
        if (w->alive && !w->offline(now) && w->name == r.worker) answer(*w, r);
    }
    for (const FarmDecision& d : run->take_decisions()) recorded.push_back({Recorded::kDecision, {}, {}, d});
    while (!inbox_.empty() && inbox_.begin()->first <= now) {
      ResultBatch b = std::move(inbox_.begin()->second);
      inbox_.erase(inbox_.begin());
      recorded.push_back({Recorded::kResults, {}, b, {}});
      run->receive(std::move(b), now);
      for (const FarmDecision& d : run->take_decisions()) recorded.push_back({Recorded::kDecision, {}, {}, d});
    }
  }

  // Delivers a message to the optimiser `delay` seconds from now.
  void inject(ResultBatch b, double delay = 0.0) { inbox_.emplace(now + delay, std::move(b)); }

  bool logged(const std::string& fragment) const {
    for (const auto& l : log)
      if (l.find(fragment) != std::string::npos) return true;
    return false;
  }

  std::unique_ptr<DistributedRun> run;
  double now = 0.0;
  std::vector<std::string> log;
  std::map<std::string, std::size_t> requests_to;
  std::vector<Recorded> recorded;
  std::vector<std::unique_ptr<FakeWorker>> workers_;

 private:
  void answer(FakeWorker& w, const RequestBatch& r) {
    ++w.batches;
    if (w.behaviour == Behaviour::kSilent || now < w.hang_until) return;
    ResultBatch b;
    b.run_id = r.run_id;
    b.worker = w.name;
    b.batch_id = r.batch_id;
    for (const Job& job : r.jobs) {
      ReceivedResult rr;
      rr.result = w.answer_with ? w.answer_with(job) : w.evaluator->evaluate(job);
      rr.status = rr.result.ok ? kResultOk : kResultFailed;
      switch (w.behaviour) {
        case Behaviour::kMalformed: rr.result.fitness[0] = std::nan(""); break;
        case Behaviour::kFailing:
          rr.result = EvaluationResult{};
          rr.result.job_id = job.id;
          rr.result.ok = false;
          rr.result.error = "simulator crashed";
          rr.status = kResultFailed;
          break;
        case Behaviour::kLiar:
          for (double& f : rr.result.fitness) f = 0.5;
          break;
        case Behaviour::kBadStatus: rr.status = 7; break;
        default: break;
      }
      b.results.push_back(std::move(rr));
    }
    b.compute_time_s = w.per_job_s * static_cast<double>(r.jobs.size());
    if (w.behaviour != Behaviour::kUnsigned) w.key.sign(b);
    const double start = std::max(w.busy_until, now);
    w.busy_until = start + b.compute_time_s;
    w.schedule.push_back({r.batch_id, start, w.busy_until});
    const double arrival = w.busy_until + latency_;
    if (w.offline(arrival)) return;
    if (w.drop_rate > 0.0 && std::uniform_real_distribution<double>(0.0, 1.0)(loss_) < w.drop_rate) return;
    inbox_.emplace(arrival, std::move(b));
  }

  const Experiment& experiment_;
  double latency_;
  double last_beat_ = -1.0;
  std::multimap<double, ResultBatch> inbox_;
  Rng loss_{77};
};

}  // namespace eqd::test
