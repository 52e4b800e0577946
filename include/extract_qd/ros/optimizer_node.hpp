#pragma once
// The optimiser node: owns the ExtractQD algorithm, hands jobs to simulator workers, collects
// and validates their results, publishes stats, answers archive services and checkpoints.
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosbag/bag.h>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <extract_qd/EvaluationResults.h>
#include <extract_qd/GetArchive.h>
#include <extract_qd/GetCorrectedArchive.h>
#include <extract_qd/SaveCheckpoint.h>
#include <extract_qd/WorkerStatus.h>

#include "extract_qd/core/dispatcher.hpp"
#include "extract_qd/runner/archive_image.hpp"
#include "extract_qd/runner/experiment.hpp"

namespace eqd {

class OptimizerNode {
 public:
  // Reads and validates every parameter; throws std::invalid_argument naming the key.
  OptimizerNode(ros::NodeHandle nh, ros::NodeHandle private_nh);
  // Runs until the experiment is done (and, unless exit_when_done, until shutdown).
  int run();

 private:
  struct Correction {
    std::uint64_t tag;
    std::uint64_t reevaluations;
    std::vector<CorrectedEntry> entries;  // the top layer when the correction started
    std::vector<Job> jobs;                // aligned with entries
    std::vector<EvaluationResult> results;
    std::vector<bool> answered;
    std::size_t remaining = 0;
    bool finished = false;
  };

  void on_results(const extract_qd::EvaluationResults::ConstPtr& msg);
  void on_worker_status(const extract_qd::WorkerStatus::ConstPtr& msg);
  bool on_get_archive(extract_qd::GetArchive::Request& req, extract_qd::GetArchive::Response& res);
  bool on_get_corrected_archive(extract_qd::GetCorrectedArchive::Request& req,
                                extract_qd::GetCorrectedArchive::Response& res);
  bool on_save_checkpoint(extract_qd::SaveCheckpoint::Request& req, extract_qd::SaveCheckpoint::Response& res);

  // All of these run with mutex_ held.
  void step();
  void after_generation_closed();
  void send(const std::vector<Assignment>& assignments);
  std::shared_ptr<Correction> start_correction(std::uint64_t reevaluations);
  void handle_correction_result(const EvaluationResult& result);
  CorrectedArchive finish_correction(const Correction& correction) const;
  void write_checkpoint(const std::string& path);
  // Writes a message to the run's own bag (~record_bag) under the topic's resolved name.
  template <typename Message>
  void record(const std::string& topic, const Message& msg) {
    if (bag_) bag_->write(nh_.resolveName(topic), ros::Time::now(), msg);
  }
  void finish_run(const CorrectedArchive& corrected);
  void publish_archive_image();
  double now() const;

  ros::NodeHandle nh_;
  ros::NodeHandle private_nh_;
  ros::CallbackQueue work_queue_;  // results and heartbeats, served by run()'s loop
  Experiment experiment_;
  std::unique_ptr<ExtractQD> algorithm_;
  Dispatcher dispatcher_;
  std::string run_id_;
  std::uint64_t min_workers_ = 1;
  double startup_timeout_s_ = 120.0;
  double correction_timeout_s_ = 3600.0;
  bool exit_when_done_ = true;
  double exit_delay_s_ = 1.0;
  bool wait_for_recorder_ = false;
  // The optimizer records its own traffic: it sees every request it sends and every result it
  // receives, so the bag cannot miss a message the way a lagging `rosbag record` can.
  std::unique_ptr<rosbag::Bag> bag_;
  std::uint64_t image_every_ = 10;  // generations between archive_image messages; 0 = never
  ArchiveImageOptions image_options_;

  ros::Publisher requests_pub_;
  ros::Publisher stats_pub_;
  ros::Publisher config_pub_;
  ros::Publisher image_pub_;
  ros::Subscriber results_sub_;
  ros::Subscriber status_sub_;
  ros::ServiceServer archive_srv_;
  ros::ServiceServer corrected_srv_;
  ros::ServiceServer checkpoint_srv_;

  std::mutex mutex_;
  std::condition_variable changed_;
  RunOutput output_;
  bool started_ = false;
  bool done_ = false;
  double start_time_ = 0.0;
  double generation_start_ = 0.0;
  double last_log_ = -1e9;
  double busy_s_ = 0.0;  // time spent in result handling and step(), i.e. the optimizer's own work
  std::uint64_t seen_generation_ = 0;
  std::uint64_t next_correction_tag_ = 1;
  std::vector<std::shared_ptr<Correction>> corrections_;
  std::shared_ptr<Correction> final_correction_;
  std::vector<std::string> checkpoint_requests_;
  std::string last_checkpoint_message_;
};

}  // namespace eqd
