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
  for (auto& [id, batch] : batches_) batch.deadline += seconds;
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

void Dispatcher::completed(std::uint64_t job_id) {
  attempts_.erase(job_id);
  last_worker_.erase(job_id);
}

std::vector<Assignment> Dispatcher::poll(double now) {
  const std::vector<std::string> live = live_workers(now);
  // Late batches and batches of dead workers give their unanswered jobs back to the queue.
  for (auto it = batches_.begin(); it != batches_.end();) {
    Batch& b = it->second;
    b.job_ids.erase(std::remove_if(b.job_ids.begin(), b.job_ids.end(),
                                   [&](std::uint64_t id) { return !attempts_.count(id); }),
                    b.job_ids.end());
    const bool dead = !std::binary_search(live.begin(), live.end(), b.worker);
    if (b.job_ids.empty()) {
      it = batches_.erase(it);
    } else if (dead || now >= b.deadline) {
      for (std::uint64_t id : b.job_ids) {
        if (attempts_[id] >= config_.max_attempts) {
          exhausted_.push_back(id);
          completed(id);
        } else {
          queue_.push_back(id);
          requeue_.insert(id);
        }
      }
      it = batches_.erase(it);
    } else {
      ++it;
    }
  }
  std::vector<Assignment> out;
  if (queue_.empty() || live.empty()) return out;
  std::sort(queue_.begin(), queue_.end());
  queue_.erase(std::unique(queue_.begin(), queue_.end()), queue_.end());

  const std::size_t batches = std::min(queue_.size(), live.size() * config_.chunks_per_worker);
  const std::size_t per_batch = (queue_.size() + batches - 1) / batches;
  std::size_t worker_index = 0;
  for (std::size_t begin = 0; begin < queue_.size(); begin += per_batch) {
    const std::size_t end = std::min(queue_.size(), begin + per_batch);
    std::string worker = live[worker_index++ % live.size()];
    // A resent chunk goes to another worker than last time when there is one.
    if (live.size() > 1 && requeue_.count(queue_[begin]) && last_worker_[queue_[begin]] == worker)
      worker = live[worker_index++ % live.size()];
    Assignment a{worker, next_batch_id_++, {queue_.begin() + static_cast<long>(begin), queue_.begin() + static_cast<long>(end)}};
    for (std::uint64_t id : a.job_ids) {
      if (requeue_.erase(id)) ++resent_;
      ++attempts_[id];
      last_worker_[id] = worker;
    }
    batches_[a.batch_id] = Batch{worker, now + config_.result_timeout_s, a.job_ids};
    out.push_back(std::move(a));
  }
  queue_.clear();
  return out;
}

std::vector<std::uint64_t> Dispatcher::take_exhausted() {
  std::vector<std::uint64_t> out;
  out.swap(exhausted_);
  return out;
}

}  // namespace eqd
