#pragma once
// The optimiser node: parameters, publishers, subscribers and services around a DistributedRun,
// which owns the algorithm, the dispatching, worker health, audits and every result's validation.
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosbag/bag.h>

#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <extract_qd/EvaluationRequest.h>
#include <extract_qd/EvaluationResults.h>
#include <extract_qd/GetArchive.h>
#include <extract_qd/GetCorrectedArchive.h>
#include <extract_qd/SaveCheckpoint.h>
#include <extract_qd/WorkerStatus.h>
#include <std_srvs/SetBool.h>

#include "extract_qd/ros/master_watch.hpp"
#include "extract_qd/ros/message_pool.hpp"
#include "extract_qd/runner/archive_image.hpp"
#include "extract_qd/runner/distributed_run.hpp"
#include "extract_qd/runner/experiment.hpp"

namespace eqd {

class OptimizerNode {
 public:
  // Reads and validates every parameter; throws std::invalid_argument naming the key.
  OptimizerNode(ros::NodeHandle nh, ros::NodeHandle private_nh);
  // Runs until the experiment is done (and, unless exit_when_done, until shutdown). Writes
  // status.json beside summary.json: ok, or the failure and why.
  int run();

  const std::string& output_directory() const { return experiment_.run.output; }

 private:
  void on_results(const extract_qd::EvaluationResults::ConstPtr& msg);
  void on_worker_status(const extract_qd::WorkerStatus::ConstPtr& msg);
  bool on_get_archive(extract_qd::GetArchive::Request& req, extract_qd::GetArchive::Response& res);
  bool on_get_corrected_archive(extract_qd::GetCorrectedArchive::Request& req,
                                extract_qd::GetCorrectedArchive::Response& res);
  bool on_save_checkpoint(extract_qd::SaveCheckpoint::Request& req, extract_qd::SaveCheckpoint::Response& res);
  // `pause` (std_srvs/SetBool): true stops dispatching between batches, false resumes.
  bool on_pause(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res);

  // All of these run with mutex_ held.
  void step();
  void publish(std::vector<RequestBatch> requests);
  // The run's reachability test: opens the worker's request topic on first call; true once the
  // worker subscribes to it.
  bool reachable(const std::string& worker);
  void record_decisions();
  void after_generation_closed();
  void write_checkpoint(const std::string& path);
  template <typename Message>
  void record(const std::string& topic, const Message& msg) {
    if (bag_) bag_->write(nh_.resolveName(topic), ros::Time::now(), msg);
  }
  void finish_run();
  void publish_archive_image();
  void write_workers_json() const;
  void farm_log(LogLevel level, const std::string& text) const;
  double now() const;

  ros::NodeHandle nh_;
  ros::NodeHandle private_nh_;
  extract_qd::EvaluationRequest request_msg_;  // filled for each batch sent, keeping its buffers
  // A generation's results in flight (two per worker by default); results with transitions are large.
  MessagePool<extract_qd::EvaluationResults> results_pool_{32};
  ros::CallbackQueue work_queue_;  // results and heartbeats, served by run()'s loop
  Experiment experiment_;
  std::string run_id_;
  std::unique_ptr<DistributedRun> run_;
  std::uint64_t min_workers_ = 1;
  double startup_timeout_s_ = 120.0;
  double correction_timeout_s_ = 3600.0;
  bool exit_when_done_ = true;
  double exit_delay_s_ = 1.0;
  bool wait_for_recorder_ = false;
  bool signed_ = false;
  // The optimizer records its own traffic: it sees every request it sends, every result it
  // receives and every decision it takes, so the bag cannot miss a message the way a lagging
  // `rosbag record` can.
  std::unique_ptr<rosbag::Bag> bag_;
  std::uint64_t image_every_ = 10;  // generations between archive_image messages; 0 = never
  ArchiveImageOptions image_options_;

  // Each worker's own request topic (request_topic), opened at its first accepted heartbeat.
  std::map<std::string, ros::Publisher> worker_pubs_;
  // `evaluation_requests`: a copy of every batch for monitors and recorders, published only while
  // someone subscribes (workers do not: they hear their own topic).
  ros::Publisher requests_pub_;
  ros::Publisher stats_pub_;
  ros::Publisher config_pub_;
  ros::Publisher farm_pub_;
  ros::Publisher image_pub_;
  ros::Publisher refusals_pub_;
  ros::Subscriber results_sub_;
  ros::Subscriber status_sub_;
  ros::ServiceServer archive_srv_;
  ros::ServiceServer corrected_srv_;
  ros::ServiceServer checkpoint_srv_;
  ros::ServiceServer pause_srv_;
  std::unique_ptr<MasterWatch> master_watch_;

  std::mutex mutex_;
  std::condition_variable changed_;
  RunOutput output_;
  std::uint64_t resumed_rejected_ = 0;
  bool started_ = false;
  bool done_ = false;
  double start_time_ = 0.0;
  double generation_start_ = 0.0;
  double last_log_ = -1e9;
  static constexpr double kStepPeriod_s = 0.005;  // the longest wait for a step the clock calls for
  double last_step_ = -1e9;
  double busy_s_ = 0.0;
  double cpu_at_start_ = 0.0;  // process CPU time when the first generation started  // time spent in result handling
                               // and step(), i.e. the optimizer's own work
  std::uint64_t seen_generation_ = 0;
  std::vector<std::string> checkpoint_requests_;
  std::string last_checkpoint_message_;
};

}  // namespace eqd
