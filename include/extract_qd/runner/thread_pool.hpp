#pragma once
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace eqd {

// A fixed pool that runs fn(index, thread_slot) for index in [0, n). Work is handed out in
// chunks from a shared counter; results must be written by index, so order never matters.
class ThreadPool {
 public:
  explicit ThreadPool(std::size_t threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  std::size_t size() const { return workers_.size() + 1; }  // the caller works too
  void parallel_for(std::size_t n, const std::function<void(std::size_t index, std::size_t slot)>& fn);

 private:
  void worker_loop(std::size_t slot);
  void run_share(std::size_t slot);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(std::size_t, std::size_t)>* task_ = nullptr;
  std::size_t total_ = 0;
  std::size_t next_ = 0;
  std::size_t chunk_ = 1;
  std::size_t busy_ = 0;
  std::size_t epoch_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

// 0 means every core.
std::size_t resolve_thread_count(std::size_t requested);

}  // namespace eqd
