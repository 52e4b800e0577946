// Simulator worker: evaluates the batches addressed to it, announces itself by heartbeat.
// The task comes from the optimiser's latched `experiment_config`, so a worker on another
// machine needs nothing but the master's address.
#include <ros/ros.h>
#include <std_msgs/String.h>

#include <extract_qd/EvaluationRequest.h>
#include <extract_qd/EvaluationResults.h>
#include <extract_qd/WorkerStatus.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include "extract_qd/ros/conversions.hpp"
#include "extract_qd/runner/experiment.hpp"

namespace {

class SimulatorNode {
 public:
  SimulatorNode(ros::NodeHandle nh, ros::NodeHandle private_nh) : nh_(nh), name_(ros::this_node::getName()) {
    int threads = 1;
    private_nh.param("threads", threads, 1);
    if (threads < 0) throw std::invalid_argument("parameter '" + private_nh.resolveName("threads") + "' must be >= 0");
    threads_ = eqd::resolve_thread_count(static_cast<std::size_t>(threads));
    double rate = 2.0;
    private_nh.param("heartbeat_rate", rate, 2.0);
    if (!(rate > 0)) throw std::invalid_argument("parameter '" + private_nh.resolveName("heartbeat_rate") + "' must be > 0");
    private_nh.param<std::string>("task", expected_task_, "");
    int subscribers = 1;
    private_nh.param("min_result_subscribers", subscribers, 1);
    if (subscribers < 0)
      throw std::invalid_argument("parameter '" + private_nh.resolveName("min_result_subscribers") + "' must be >= 0");
    min_result_subscribers_ = static_cast<std::uint32_t>(subscribers);
    results_pub_ = nh_.advertise<extract_qd::EvaluationResults>("evaluation_results", 4096);
    status_pub_ = nh_.advertise<extract_qd::WorkerStatus>("worker_status", 10);
    config_sub_ = nh_.subscribe("experiment_config", 1, &SimulatorNode::on_config, this);
    requests_sub_ = nh_.subscribe("evaluation_requests", 256, &SimulatorNode::on_request, this,
                                  ros::TransportHints().tcpNoDelay());
    heartbeat_ = nh_.createWallTimer(ros::WallDuration(1.0 / rate), [this](const ros::WallTimerEvent&) { beat(); });
    worker_ = std::thread([this] { work(); });
    ROS_INFO("simulator %s: %zu evaluation threads, waiting for experiment_config", name_.c_str(), threads_);
  }

  ~SimulatorNode() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    worker_.join();
  }

 private:
  void on_config(const std_msgs::String::ConstPtr& msg) {
    try {
      const YAML::Node root = YAML::Load(msg->data);
      std::shared_ptr<eqd::Task> task = eqd::make_task(root["task"], "task");
      if (!expected_task_.empty() && task->spec().name != expected_task_) {
        ROS_ERROR("simulator %s: the optimiser runs task '%s' but this worker was started for '%s'; not joining",
                  name_.c_str(), task->spec().name.c_str(), expected_task_.c_str());
        return;
      }
      auto evaluator = std::make_shared<eqd::Evaluator>(task, threads_);
      std::lock_guard<std::mutex> lock(mutex_);
      task_ = task;
      evaluator_ = evaluator;
      ROS_INFO("simulator %s: serving task %s", name_.c_str(), task->spec().name.c_str());
    } catch (const std::exception& e) {
      ROS_ERROR("simulator %s: cannot build the task from experiment_config: %s", name_.c_str(), e.what());
    }
    beat();
  }

  void on_request(const extract_qd::EvaluationRequest::ConstPtr& msg) {
    if (msg->worker_id != name_) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(msg);
    }
    wake_.notify_one();
  }

  void beat() {
    // Announce ourselves only once everyone who must hear our results (optimizer, recorder) listens.
    if (results_pub_.getNumSubscribers() < min_result_subscribers_) return;
    extract_qd::WorkerStatus status;
    status.stamp = ros::Time::now();
    status.worker_id = name_;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      status.task = task_ ? task_->spec().name : std::string();
      status.batches_pending = queue_.size() + (busy_ ? 1 : 0);
    }
    status.threads = static_cast<std::uint32_t>(threads_);
    status.jobs_done = jobs_done_.load();
    status_pub_.publish(status);
  }

  void work() {
    for (;;) {
      extract_qd::EvaluationRequest::ConstPtr request;
      std::shared_ptr<eqd::Evaluator> evaluator;
      std::shared_ptr<eqd::Task> task;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
        if (stop_) return;
        request = queue_.front();
        queue_.pop_front();
        evaluator = evaluator_;
        task = task_;
        busy_ = true;
      }
      const ros::WallTime start = ros::WallTime::now();
      extract_qd::EvaluationResults reply;
      reply.run_id = request->run_id;
      reply.worker_id = name_;
      reply.batch_id = request->batch_id;
      std::vector<eqd::Job> jobs;
      jobs.reserve(request->jobs.size());
      for (const auto& j : request->jobs) jobs.push_back(eqd::ros_conversions::from_msg(j));
      if (!task || task->spec().name != request->task) {
        const std::string why = "worker " + name_ + " runs task '" + (task ? task->spec().name : "") +
                                "', the request is for '" + request->task + "'";
        for (const eqd::Job& job : jobs) {
          eqd::EvaluationResult r;
          r.job_id = job.id;
          r.ok = false;
          r.error = why;
          reply.results.push_back(eqd::ros_conversions::to_msg(r));
        }
      } else {
        for (eqd::EvaluationResult& r : evaluator->evaluate(jobs))
          reply.results.push_back(eqd::ros_conversions::to_msg(std::move(r)));
      }
      reply.compute_time = (ros::WallTime::now() - start).toSec();
      results_pub_.publish(reply);
      jobs_done_ += jobs.size();
      std::lock_guard<std::mutex> lock(mutex_);
      busy_ = false;
    }
  }

  ros::NodeHandle nh_;
  std::string name_;
  std::size_t threads_ = 1;
  std::string expected_task_;
  std::uint32_t min_result_subscribers_ = 1;
  ros::Publisher results_pub_;
  ros::Publisher status_pub_;
  ros::Subscriber config_sub_;
  ros::Subscriber requests_sub_;
  ros::WallTimer heartbeat_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<extract_qd::EvaluationRequest::ConstPtr> queue_;
  std::shared_ptr<eqd::Task> task_;
  std::shared_ptr<eqd::Evaluator> evaluator_;
  std::atomic<std::uint64_t> jobs_done_{0};
  bool busy_ = false;
  bool stop_ = false;
  std::thread worker_;
};

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "simulator");
  try {
    SimulatorNode node{ros::NodeHandle(), ros::NodeHandle("~")};
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("simulator: %s", e.what());
    return 1;
  }
  return 0;
}
