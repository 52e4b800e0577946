#include "extract_qd/core/dispatcher.hpp"

#include <algorithm>
#include <stdexcept>

namespace eqd {

Dispatcher::Dispatcher(DispatchConfig config) : config_(config) {
  if (!(config_.worker_timeout_s > 0.0)) throw std::invalid_argument("worker_timeout must be > 0");
  if (!(config_.result_timeout_s > 0.0)) throw std::invalid_argument("result_timeout must be > 0");
  if (config_.chunks_per_worker < 1) throw std::invalid_argument("chunks_per_worker must be >= 1");
  if (config_.max_attempts < 1) throw std::invalid_argument("max_attempts must be >= 1");
}

void Dispatcher::heartbeat(const std::string& worker, double now) { last_seen_[worker] = now; }

void Dispatcher::pause(double seconds) {
  if (!(seconds > 0.0)) return;
  for (auto& [worker, seen] : last_seen_) seen += seconds;
  for (auto& [id, batch] : batches_) {
    batch.deadline += seconds;
    batch.sent += seconds;
  }
}

std::vector<std::string> Dispatcher::live_workers(double now) const {
  std::vector<std::string> out;
  for (const auto& [worker, seen] : last_seen_)
    if (now - seen <= config_.worker_timeout_s) out.push_back(worker);
  return out;
}

void Dispatcher::submit(const std::vector<std::uint64_t>& job_ids) {
  for (std::uint64_t id : job_ids) {
    if (attempts_.count(id)) throw std::logic_error("job " + std::to_string(id) + " submitted twice");
    attempts_[id] = 0;
    queue_.push_back(id);
  }
}

void Dispatcher::submit_copy(std::uint64_t job_id, const std::vector<std::string>& avoid) {
  if (!attempts_.count(job_id))
    throw std::logic_error("copy of job " + std::to_string(job_id) + ", which is not outstanding");
  copies_.push_back(Copy{job_id, avoid});
}

void Dispatcher::resend(std::uint64_t job_id, const std::string& not_to) {
  if (!attempts_.count(job_id)) return;
  queue_.push_back(job_id);
  requeue_.insert(job_id);
  last_worker_[job_id] = not_to;
}

void Dispatcher::requeue(std::uint64_t job_id) {
  if (attempts_.count(job_id) && std::find(queue_.begin(), queue_.end(), job_id) == queue_.end())
    queue_.push_back(job_id);
}

void Dispatcher::completed(std::uint64_t job_id) {
  attempts_.erase(job_id);
  last_worker_.erase(job_id);
}

void Dispatcher::reopen(std::uint64_t job_id) { attempts_.emplace(job_id, 0); }

Assignment Dispatcher::send_to(const std::string& worker, const std::vector<std::uint64_t>& job_ids, double now) {
  Assignment a{worker, next_batch_id_++, job_ids, true};
  batches_[a.batch_id] = Batch{worker, now, now + config_.result_timeout_s, true, a.job_ids};
  return a;
}

void Dispatcher::answered(std::uint64_t batch_id) { batches_.erase(batch_id); }

void Dispatcher::set_deadline(std::uint64_t batch_id, double deadline) {
  const auto it = batches_.find(batch_id);
  if (it == batches_.end()) return;
  it->second.deadline = std::min(deadline, it->second.sent + config_.result_timeout_s);
}

void Dispatcher::extend_deadline(std::uint64_t batch_id, double deadline) {
  const auto it = batches_.find(batch_id);
  if (it != batches_.end()) it->second.deadline = deadline;
}

void Dispatcher::shift_deadlines(double seconds) {
  if (!(seconds > 0.0)) return;
  for (auto& [id, batch] : batches_) {
    batch.deadline += seconds;
    batch.sent += seconds;
  }
}

std::vector<Assignment> Dispatcher::poll(double now) { return poll(now, live_workers(now)); }

std::vector<Assignment> Dispatcher::poll(double now, const std::vector<std::string>& eligible,
                                         const std::vector<std::string>& fallback) {
  const std::vector<std::string> live = live_workers(now);
  // Late batches and batches of dead workers give their unanswered jobs back to the queue;
  // copies are reported only.
  for (auto it = batches_.begin(); it != batches_.end();) {
    Batch& b = it->second;
    b.job_ids.erase(
        std::remove_if(b.job_ids.begin(), b.job_ids.end(), [&](std::uint64_t id) { return !attempts_.count(id); }),
        b.job_ids.end());
    const bool dead = !std::binary_search(live.begin(), live.end(), b.worker);
    if (b.job_ids.empty()) {
      it = batches_.erase(it);
    } else if (dead || now >= b.deadline) {
      late_.push_back(LateBatch{it->first, b.worker, dead, b.copy, b.job_ids});
      if (!b.copy) {
        for (std::uint64_t id : b.job_ids) {
          if (attempts_[id] >= config_.max_attempts) {
            exhausted_.push_back(id);
            completed(id);
          } else {
            queue_.push_back(id);
            requeue_.insert(id);
          }
        }
      }
      it = batches_.erase(it);
    } else {
      ++it;
    }
  }
  // New work only for eligible workers that are alive.
  std::vector<std::string> targets;
  for (const std::string& w : eligible)
    if (std::binary_search(live.begin(), live.end(), w)) targets.push_back(w);
  std::sort(targets.begin(), targets.end());
  targets.erase(std::unique(targets.begin(), targets.end()), targets.end());

  std::vector<std::string> spare;
  for (const std::string& w : fallback)
    if (std::binary_search(live.begin(), live.end(), w) && !std::binary_search(targets.begin(), targets.end(), w))
      spare.push_back(w);
  std::vector<Assignment> out;
  if (targets.empty() && spare.empty()) return out;
  std::map<std::string, std::size_t> load;  // jobs given to each target by this poll
  queue_.erase(std::remove_if(queue_.begin(), queue_.end(), [&](std::uint64_t id) { return !attempts_.count(id); }),
               queue_.end());
  // With a limit on batches in flight, only workers with room take work now, as many batches as
  // they have room for; the rest waits for the next poll. The chunk size counts every target, so
  // the batches shrink as the queue does.
  std::vector<std::string> work = targets;
  std::vector<std::size_t> room;
  if (config_.max_batches_in_flight > 0) {
    std::map<std::string, std::size_t> in_flight;
    for (const auto& [id, b] : batches_)
      if (!b.copy) ++in_flight[b.worker];
    work.clear();
    for (const std::string& w : targets) {
      const std::size_t used = in_flight[w];
      if (used >= config_.max_batches_in_flight) continue;
      work.push_back(w);
      room.push_back(config_.max_batches_in_flight - used);
    }
  }
  const auto has_room = [&](std::size_t k) { return room.empty() || room[k] > 0; };
  if (!queue_.empty() && !work.empty()) {
    std::sort(queue_.begin(), queue_.end());
    queue_.erase(std::unique(queue_.begin(), queue_.end()), queue_.end());
    const std::size_t batches = std::min(queue_.size(), targets.size() * config_.chunks_per_worker);
    const std::size_t per_batch = (queue_.size() + batches - 1) / batches;
    std::size_t worker_index = 0;
    std::size_t begin = 0;
    for (; begin < queue_.size(); begin += per_batch) {
      std::size_t pick = work.size();  // the next worker in turn with room
      for (std::size_t t = 0; t < work.size() && pick == work.size(); ++t)
        if (has_room((worker_index + t) % work.size())) pick = (worker_index + t) % work.size();
      if (pick == work.size()) break;
      // A resent chunk goes to another worker than last time when there is one (with room).
      if (work.size() > 1 && requeue_.count(queue_[begin]) && last_worker_[queue_[begin]] == work[pick]) {
        for (std::size_t t = 1; t < work.size(); ++t)
          if (has_room((pick + t) % work.size())) {
            pick = (pick + t) % work.size();
            break;
          }
      }
      worker_index = pick + 1;
      if (!room.empty()) --room[pick];
      const std::size_t end = std::min(queue_.size(), begin + per_batch);
      const std::string worker = work[pick];
      Assignment a{worker,
                   next_batch_id_++,
                   {queue_.begin() + static_cast<long>(begin), queue_.begin() + static_cast<long>(end)},
                   false};
      for (std::uint64_t id : a.job_ids) {
        if (requeue_.erase(id)) ++resent_;
        ++attempts_[id];
        last_worker_[id] = worker;
      }
      load[worker] += a.job_ids.size();
      batches_[a.batch_id] = Batch{worker, now, now + config_.result_timeout_s, false, a.job_ids};
      out.push_back(std::move(a));
    }
    // What no worker had room for waits for the next poll.
    queue_.erase(queue_.begin(), queue_.begin() + static_cast<long>(std::min(begin, queue_.size())));
  }
  if (!copies_.empty()) {
    std::sort(copies_.begin(), copies_.end(), [](const Copy& a, const Copy& b) { return a.job_id < b.job_id; });
    std::map<std::string, std::vector<std::uint64_t>> by_worker;
    std::map<std::uint64_t, std::set<std::string>> placed;  // two copies of a job never share a worker
    for (const Copy& c : copies_) {
      if (!attempts_.count(c.job_id)) continue;
      const std::string* best = nullptr;
      std::set<std::string>& taken = placed[c.job_id];
      for (const std::vector<std::string>* pool : {&targets, &spare}) {
        for (const std::string& w : *pool) {
          if (taken.count(w) || std::find(c.avoid.begin(), c.avoid.end(), w) != c.avoid.end()) continue;
          if (!best || load[w] < load[*best]) best = &w;
        }
        if (best) break;
      }
      if (best) taken.insert(*best);
      if (!best) {
        unplaced_.push_back(c.job_id);
        continue;
      }
      ++load[*best];
      by_worker[*best].push_back(c.job_id);
    }
    copies_.clear();
    for (auto& [worker, ids] : by_worker) {
      Assignment a{worker, next_batch_id_++, std::move(ids), true};
      batches_[a.batch_id] = Batch{worker, now, now + config_.result_timeout_s, true, a.job_ids};
      out.push_back(std::move(a));
    }
  }
  return out;
}

std::vector<std::uint64_t> Dispatcher::take_exhausted() {
  std::vector<std::uint64_t> out;
  out.swap(exhausted_);
  return out;
}

std::vector<LateBatch> Dispatcher::take_late() {
  std::vector<LateBatch> out;
  out.swap(late_);
  return out;
}

std::vector<std::uint64_t> Dispatcher::take_unplaced_copies() {
  std::vector<std::uint64_t> out;
  out.swap(unplaced_);
  return out;
}

}  // namespace eqd
