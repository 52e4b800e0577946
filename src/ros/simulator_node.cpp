// Simulator worker: evaluates the batches addressed to it, announces itself by heartbeat.
// The task comes from the optimiser's latched `experiment_config`, so a worker on another
// machine needs nothing but the master's address (and, for a signed run, the key file).
#include <malloc.h>
#include <ros/ros.h>
#include <std_msgs/String.h>

#include <extract_qd/EvaluationRequest.h>
#include <extract_qd/EvaluationResults.h>
#include <extract_qd/WorkerRefusal.h>
#include <extract_qd/WorkerStatus.h>

#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <thread>

#include "extract_qd/ros/conversions.hpp"
#include "extract_qd/ros/master_watch.hpp"
#include "extract_qd/ros/message_pool.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/runner/limits.hpp"
#include "extract_qd/tasks/external.hpp"

namespace {

namespace conv = eqd::ros_conversions;

class SimulatorNode {
 public:
  SimulatorNode(ros::NodeHandle nh, ros::NodeHandle private_nh) : nh_(nh), name_(ros::this_node::getName()) {
    int threads = 1;
    private_nh.param("threads", threads, 1);
    const eqd::ResourceLimits limits = eqd::machine_limits();
    if (threads < 0 || static_cast<std::uint64_t>(threads) > limits.max_threads)
      throw std::invalid_argument("parameter '" + private_nh.resolveName("threads") + "' = " + std::to_string(threads) +
                                  " must lie in [0, " + std::to_string(limits.max_threads) + "] (0: one per core)");
    threads_ = eqd::resolve_thread_count(static_cast<std::size_t>(threads));
    double rate = 2.0;
    private_nh.param("heartbeat_rate", rate, 2.0);
    if (!(rate > 0))
      throw std::invalid_argument("parameter '" + private_nh.resolveName("heartbeat_rate") + "' must be > 0");
    private_nh.param<std::string>("task", expected_task_, "");
    int subscribers = 1;
    private_nh.param("min_result_subscribers", subscribers, 1);
    if (subscribers < 0)
      throw std::invalid_argument("parameter '" + private_nh.resolveName("min_result_subscribers") + "' must be >= 0");
    min_result_subscribers_ = static_cast<std::uint32_t>(subscribers);
    std::string key_file;
    private_nh.param<std::string>("key_file", key_file, "");
    if (!key_file.empty()) {
      key_ = eqd::MessageKey::from_file(key_file, private_nh.resolveName("key_file"));
      const std::string warning = eqd::key_file_warning(key_file);
      if (!warning.empty()) ROS_WARN("simulator %s: %s", name_.c_str(), warning.c_str());
    }
    double master_period = 1.0;
    private_nh.param("master_check_period", master_period, 1.0);
    results_pub_ = nh_.advertise<extract_qd::EvaluationResults>("evaluation_results", 4096);
    status_pub_ = nh_.advertise<extract_qd::WorkerStatus>("worker_status", 10);
    config_sub_ = nh_.subscribe("experiment_config", 1, &SimulatorNode::on_config, this);
    refusals_sub_ = nh_.subscribe("worker_refusals", 10, &SimulatorNode::on_refusal, this);
    // Our own topic (protocol 2): only our batches reach us. The optimiser opens it at our first
    // heartbeat and sends nothing until this subscription is connected.
    // Deserialised into recycled messages (as deep as the queue): a batch costs no allocation per job.
    ros::SubscribeOptions request_opts;
    request_opts.init<extract_qd::EvaluationRequest>(
        eqd::request_topic(name_), 256, boost::bind(&SimulatorNode::on_request, this, boost::placeholders::_1),
        [this] { return request_pool_.make(); });
    request_opts.transport_hints = ros::TransportHints().tcpNoDelay();
    requests_sub_ = nh_.subscribe(request_opts);
    heartbeat_ = nh_.createWallTimer(ros::WallDuration(1.0 / rate), [this](const ros::WallTimerEvent&) { beat(); });
    worker_ = std::thread([this] { work(); });
    if (master_period > 0.0)
      master_watch_ = std::make_unique<eqd::MasterWatch>(
          std::vector<eqd::MasterWatch::Subscription>{
              {config_sub_.getTopic(), ros::message_traits::datatype<std_msgs::String>()},
              {requests_sub_.getTopic(), ros::message_traits::datatype<extract_qd::EvaluationRequest>()}},
          std::vector<std::string>{}, master_period, [this](bool warning, const std::string& text) {
            if (warning) {
              ROS_WARN("simulator %s: %s", name_.c_str(), text.c_str());
            } else {
              ROS_INFO("simulator %s: %s", name_.c_str(), text.c_str());
            }
          });
    ROS_INFO("simulator %s: %zu evaluation threads, %s, waiting for experiment_config", name_.c_str(), threads_,
             key_.enabled() ? "signing with the shared key" : "no key");
  }

  ~SimulatorNode() {
    master_watch_.reset();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    worker_.join();
  }

 private:
  void on_config(const std_msgs::String::ConstPtr& msg) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (task_ && msg->data == config_text_) return;  // the latched config again (a reconnection)
    }
    try {
      const YAML::Node root = YAML::Load(msg->data);
      eqd::check_raw_limits(root, eqd::machine_limits());
      std::shared_ptr<eqd::Task> task = eqd::make_experiment_task(root["task"], "task");
      if (task->external()) {
        ROS_ERROR("simulator %s: %s", name_.c_str(),
                  eqd::external_task_refusal(task->spec().name, "simulator_node").c_str());
        return;
      }
      if (!expected_task_.empty() && task->spec().name != expected_task_) {
        ROS_ERROR("simulator %s: the optimiser runs task '%s' but this worker was started for '%s'; not joining",
                  name_.c_str(), task->spec().name.c_str(), expected_task_.c_str());
        return;
      }
      auto evaluator = std::make_shared<eqd::Evaluator>(task, threads_);
      std::lock_guard<std::mutex> lock(mutex_);
      task_ = task;
      evaluator_ = evaluator;
      config_text_ = msg->data;
      ROS_INFO("simulator %s: serving task %s", name_.c_str(), task->spec().name.c_str());
    } catch (const std::exception& e) {
      ROS_ERROR("simulator %s: cannot build the task from experiment_config: %s", name_.c_str(), e.what());
    }
    beat();
  }

  void on_refusal(const extract_qd::WorkerRefusal::ConstPtr& msg) {
    if (msg->worker_id == name_)
      ROS_ERROR("simulator %s: the optimiser refuses this worker: %s", name_.c_str(), msg->reason.c_str());
  }

  void on_request(const extract_qd::EvaluationRequest::ConstPtr& msg) {
    if (msg->worker_id != name_) return;  // published on our topic by someone else: not ours to answer
    if (key_.enabled() && !key_.verify(conv::from_msg(*msg))) {
      ROS_WARN_THROTTLE(10.0, "simulator %s: ignoring batch %llu of run '%s': %s", name_.c_str(),
                        static_cast<unsigned long long>(msg->batch_id), msg->run_id.c_str(),
                        msg->signature.empty() ? "unsigned, and this worker has a key"
                                               : "its tag does not verify with this worker's key");
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      queue_.push_back(msg);
    }
    wake_.notify_one();
  }

  void beat() {
    // Announce ourselves only once everyone who must hear our results (optimizer, recorder) listens.
    // Our request topic has no publisher before our first heartbeat: the optimiser waits for our
    // subscription to connect before it sends us anything.
    if (results_pub_.getNumSubscribers() < min_result_subscribers_) return;
    extract_qd::WorkerStatus status;
    status.stamp = ros::Time::now();
    status.worker_id = name_;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      status.task = task_ ? task_->spec().name : std::string();
      status.genotype_size = task_ ? static_cast<std::uint32_t>(task_->spec().genotype.dimension()) : 0;
      status.descriptor_size = task_ ? static_cast<std::uint32_t>(task_->spec().descriptor.dimension()) : 0;
      status.batches_pending = queue_.size() + (busy_ ? 1 : 0);
    }
    status.protocol_version = eqd::kProtocolVersion;
    status.threads = static_cast<std::uint32_t>(threads_);
    status.jobs_done = jobs_done_.load();
    if (key_.enabled()) {
      // Signed as the optimiser will read it back.
      const std::string tag = key_.tag(eqd::canonical_bytes(conv::from_msg(status)));
      status.signature.assign(tag.begin(), tag.end());
    }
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
      eqd::ResultBatch reply;
      reply.run_id = request->run_id;
      reply.worker = name_;
      reply.batch_id = request->batch_id;
      std::vector<eqd::Job>& jobs = jobs_;  // refilled in place: the genotypes keep their storage
      jobs.resize(request->jobs.size());
      for (std::size_t i = 0; i < jobs.size(); ++i) conv::from_msg(request->jobs[i], jobs[i]);
      std::vector<eqd::EvaluationResult> results;
      if (!task || task->spec().name != request->task) {
        const std::string why = "worker " + name_ + " runs task '" + (task ? task->spec().name : "") +
                                "', the request is for '" + request->task + "'";
        for (const eqd::Job& job : jobs) {
          eqd::EvaluationResult r;
          r.job_id = job.id;
          r.ok = false;
          r.error = why;
          results.push_back(std::move(r));
        }
      } else {
        results = evaluator->evaluate(jobs);
      }
      reply.results.reserve(results.size());
      for (eqd::EvaluationResult& r : results) {
        eqd::ReceivedResult rr;
        rr.status = r.ok ? eqd::kResultOk : eqd::kResultFailed;
        rr.result = std::move(r);
        reply.results.push_back(std::move(rr));
      }
      reply.compute_time_s = (ros::WallTime::now() - start).toSec();
      key_.sign(reply);
      results_pub_.publish(conv::to_msg(std::move(reply)));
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
  eqd::MessageKey key_;
  ros::Publisher results_pub_;
  ros::Publisher status_pub_;
  ros::Subscriber config_sub_;
  ros::Subscriber refusals_sub_;
  ros::Subscriber requests_sub_;
  ros::WallTimer heartbeat_;
  std::unique_ptr<eqd::MasterWatch> master_watch_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<extract_qd::EvaluationRequest::ConstPtr> queue_;
  // A worker holds a few batches at a time (two per generation by default); policy genotypes are large.
  eqd::MessagePool<extract_qd::EvaluationRequest> request_pool_{16};
  std::vector<eqd::Job> jobs_;  // the worker thread's: the batch being evaluated
  std::shared_ptr<eqd::Task> task_;
  std::shared_ptr<eqd::Evaluator> evaluator_;
  std::string config_text_;
  std::atomic<std::uint64_t> jobs_done_{0};
  bool busy_ = false;
  bool stop_ = false;
  std::thread worker_;
};

}  // namespace

int main(int argc, char** argv) {
  // Batches are allocated and freed all run long: keep freed memory (see optimizer_main.cpp).
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  ros::init(argc, argv, "simulator");
  ros::NodeHandle nh;  // outlives the node, so a failure can still be logged
  try {
    SimulatorNode node{nh, ros::NodeHandle("~")};
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("simulator: %s", e.what());
    return 1;
  }
  return 0;
}
