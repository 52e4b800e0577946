#pragma once
// Notices a new ROS master (roscore restarted) and registers this node's publications,
// subscriptions and services with it again. roscpp registers only once, at advertise/subscribe
// time: without this, a restarted master knows none of the run's nodes, its services cannot be
// looked up and no new node can connect, while the old peer-to-peer connections carry on.
#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace eqd {

class MasterWatch {
 public:
  struct Subscription {
    std::string topic;  // resolved name
    std::string datatype;
  };
  using Notify = std::function<void(bool warning, const std::string& text)>;

  // Polls the master every `period_s` from its own thread (never the caller's).
  MasterWatch(std::vector<Subscription> subscriptions, std::vector<std::string> services, double period_s,
              Notify notify);
  ~MasterWatch();
  MasterWatch(const MasterWatch&) = delete;
  MasterWatch& operator=(const MasterWatch&) = delete;

  std::uint64_t registrations() const { return registrations_.load(); }  // times it registered again

 private:
  void loop();
  bool check_once();
  std::size_t register_again();

  std::vector<Subscription> subscriptions_;
  std::vector<std::string> services_;
  double period_s_;
  Notify notify_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  bool unreachable_ = false;
  int pid_ = -1;
  int strikes_ = 0;
  std::atomic<std::uint64_t> registrations_{0};
  std::thread thread_;
};

}  // namespace eqd
