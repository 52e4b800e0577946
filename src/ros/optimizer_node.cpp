// The optimiser node: parameters, topics and the main loop. The run itself (algorithm, workers,
// validation, audits) is a DistributedRun; services, checkpoints and outputs are in
// optimizer_services.cpp.
#include "extract_qd/ros/optimizer_node.hpp"

#include <ros/names.h>
#include <std_msgs/String.h>
#include <sys/resource.h>
#include <unistd.h>

#include <extract_qd/EvaluationRequest.h>
#include <extract_qd/FarmDecision.h>
#include <extract_qd/WorkerRefusal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "extract_qd/ros/conversions.hpp"

namespace eqd {

namespace conv = ros_conversions;

namespace {

Experiment experiment_from_params(const ros::NodeHandle& private_nh) {
  YAML::Node root(YAML::NodeType::Map);
  for (const char* section : {"algorithm", "task", "run"}) {
    XmlRpc::XmlRpcValue value;
    if (!private_nh.getParam(section, value))
      throw std::invalid_argument("parameter '" + private_nh.resolveName(section) +
                                  "' is missing: load a preset, a task and run defaults into the node's namespace");
    root[section] = conv::to_yaml(value);
  }
  // An overlay's variation-specific sections (`for_variation`), applied by experiment_from_tree.
  XmlRpc::XmlRpcValue for_variation;
  if (private_nh.getParam("for_variation", for_variation)) root["for_variation"] = conv::to_yaml(for_variation);
  return experiment_from_tree(root);
}

template <typename T>
T param(const ros::NodeHandle& nh, const std::string& key, T fallback) {
  T value = fallback;
  if (nh.hasParam(key) && !nh.getParam(key, value))
    throw std::invalid_argument("parameter '" + nh.resolveName(key) + "' has the wrong type");
  return value;
}

std::uint64_t positive(const ros::NodeHandle& nh, const std::string& key, int fallback) {
  const int v = param(nh, key, fallback);
  if (v < 1) throw std::invalid_argument("parameter '" + nh.resolveName(key) + "' must be >= 1");
  return static_cast<std::uint64_t>(v);
}

FarmConfig farm_config(const ros::NodeHandle& nh) {
  FarmConfig c;
  DispatchConfig& d = c.dispatch;
  d.worker_timeout_s = param(nh, "worker_timeout", d.worker_timeout_s);
  d.result_timeout_s = param(nh, "result_timeout", d.result_timeout_s);
  d.chunks_per_worker = positive(nh, "chunks_per_worker", static_cast<int>(d.chunks_per_worker));
  d.max_attempts = positive(nh, "max_attempts", static_cast<int>(d.max_attempts));
  const int in_flight = param(nh, "max_batches_in_flight", static_cast<int>(d.max_batches_in_flight));
  if (in_flight < 0)
    throw std::invalid_argument("parameter '" + nh.resolveName("max_batches_in_flight") +
                                "' must be >= 0 (0: no limit)");
  d.max_batches_in_flight = static_cast<std::uint64_t>(in_flight);
  HealthConfig& h = c.health;
  h.enabled = param(nh, "health", h.enabled);
  h.max_faults = positive(nh, "max_faults", static_cast<int>(h.max_faults));
  h.backoff_s = param(nh, "backoff", h.backoff_s);
  h.backoff_max_s = param(nh, "backoff_max", h.backoff_max_s);
  // A result_timeout below the default floor lowers the floor with it (unless set explicitly).
  h.deadline_floor_s = param(nh, "deadline_floor", std::min(h.deadline_floor_s, d.result_timeout_s));
  h.deadline_factor = param(nh, "deadline_factor", h.deadline_factor);
  h.deadline_ceiling_s = d.result_timeout_s;
  h.probe_interval_s = param(nh, "probe_interval", h.probe_interval_s);
  h.probe_interval_max_s = param(nh, "probe_interval_max", std::max(h.probe_interval_max_s, h.probe_interval_s));
  h.confirm_failures = param(nh, "confirm_failures", h.confirm_failures);
  c.audit_fraction = param(nh, "audit_fraction", c.audit_fraction);
  c.validate(nh.resolveName("") + "/");
  return c;
}

// User and system time of every thread of this process (roscpp's network threads included).
double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

MessageKey key_from_params(const ros::NodeHandle& nh) {
  const std::string path = param<std::string>(nh, "key_file", "");
  if (path.empty()) return {};
  return MessageKey::from_file(path, nh.resolveName("key_file"));
}

}  // namespace

OptimizerNode::OptimizerNode(ros::NodeHandle nh, ros::NodeHandle private_nh)
    : nh_(nh), private_nh_(private_nh), experiment_(experiment_from_params(private_nh)) {
  // status.json first: a script watching the output folder sees the run as started at once.
  write_run_status(experiment_.run.output,
                   {"running", 0, "", 0, experiment_.run.generations, "optimizer_node " + ros::this_node::getName()});
  const FarmConfig farm = farm_config(private_nh_);
  MessageKey key = key_from_params(private_nh_);
  signed_ = key.enabled();
  if (signed_) {
    const std::string warning = key_file_warning(param<std::string>(private_nh_, "key_file", ""));
    if (!warning.empty()) ROS_WARN("optimizer: %s", warning.c_str());
  }
  std::ostringstream id;
  id << "run-" << getpid() << "-" << std::chrono::steady_clock::now().time_since_epoch().count();
  run_id_ = id.str();
  run_ = std::make_unique<DistributedRun>(experiment_, farm, std::move(key), run_id_, DistributedRun::Mode::kLive,
                                          [this](LogLevel level, const std::string& text) { farm_log(level, text); });
  run_->set_clock([this] { return now(); });
  run_->set_reachability([this](const std::string& worker) { return reachable(worker); });
  min_workers_ = positive(private_nh_, "min_workers", 1);
  startup_timeout_s_ = param(private_nh_, "startup_timeout", startup_timeout_s_);
  correction_timeout_s_ = param(private_nh_, "correction_timeout", correction_timeout_s_);
  exit_when_done_ = param(private_nh_, "exit_when_done", exit_when_done_);
  exit_delay_s_ = param(private_nh_, "exit_delay", exit_delay_s_);
  wait_for_recorder_ = param(private_nh_, "wait_for_recorder", wait_for_recorder_);
  const double master_period = param(private_nh_, "master_check_period", 1.0);
  if (!(master_period >= 0.0))
    throw std::invalid_argument("parameter '" + private_nh_.resolveName("master_check_period") + "' must be >= 0");
  const int image_every = param(private_nh_, "image_every", 10);
  const int image_scale = param(private_nh_, "image_scale", 0);
  if (image_every < 0)
    throw std::invalid_argument("parameter '" + private_nh_.resolveName("image_every") + "' must be >= 0");
  if (image_scale < 0)
    throw std::invalid_argument("parameter '" + private_nh_.resolveName("image_scale") + "' must be >= 0");
  image_every_ = static_cast<std::uint64_t>(image_every);
  image_options_.scale = static_cast<std::uint32_t>(image_scale);
  image_options_.encoding = param<std::string>(private_nh_, "image_encoding", "rgb8");
  if (image_options_.encoding != "rgb8" && image_options_.encoding != "mono8")
    throw std::invalid_argument("parameter '" + private_nh_.resolveName("image_encoding") +
                                "' must be rgb8 or mono8, not '" + image_options_.encoding + "'");
  output_ = resume_if_requested(experiment_, run_->mutable_algorithm());
  resumed_rejected_ = output_.rejected_results;
  seen_generation_ = run_->algorithm().generation();

  // Deep queues: a recorder that lags briefly must not lose requests.
  requests_pub_ = nh_.advertise<extract_qd::EvaluationRequest>("evaluation_requests", 4096);  // the copy
  stats_pub_ = nh_.advertise<extract_qd::GenerationStats>("generation_stats", 1000);
  config_pub_ = nh_.advertise<std_msgs::String>("experiment_config", 1, /*latch=*/true);
  farm_pub_ = nh_.advertise<std_msgs::String>("farm_config", 1, /*latch=*/true);
  // Latched: a viewer that opens mid-run gets the latest archive at once.
  if (image_every_ > 0) image_pub_ = nh_.advertise<sensor_msgs::Image>("archive_image", 4, /*latch=*/true);
  refusals_pub_ = nh_.advertise<extract_qd::WorkerRefusal>("worker_refusals", 100);

  // Deserialised into recycled messages (see MessagePool), as deep as the queue.
  ros::SubscribeOptions results_opts;
  results_opts.init<extract_qd::EvaluationResults>(
      "evaluation_results", 1000, boost::bind(&OptimizerNode::on_results, this, boost::placeholders::_1),
      [this] { return results_pool_.make(); });
  results_opts.callback_queue = &work_queue_;
  results_opts.transport_hints = ros::TransportHints().tcpNoDelay();
  results_sub_ = nh_.subscribe(results_opts);
  ros::SubscribeOptions status_opts = ros::SubscribeOptions::create<extract_qd::WorkerStatus>(
      "worker_status", 100, boost::bind(&OptimizerNode::on_worker_status, this, boost::placeholders::_1),
      ros::VoidPtr(), &work_queue_);
  status_sub_ = nh_.subscribe(status_opts);
  // Services run on the global queue, served by an AsyncSpinner, so they can wait for results.
  archive_srv_ = nh_.advertiseService("get_archive", &OptimizerNode::on_get_archive, this);
  corrected_srv_ = nh_.advertiseService("get_corrected_archive", &OptimizerNode::on_get_corrected_archive, this);
  checkpoint_srv_ = nh_.advertiseService("save_checkpoint", &OptimizerNode::on_save_checkpoint, this);
  pause_srv_ = nh_.advertiseService("pause", &OptimizerNode::on_pause, this);
  if (master_period > 0.0)
    master_watch_ = std::make_unique<MasterWatch>(
        std::vector<MasterWatch::Subscription>{
            {results_sub_.getTopic(), ros::message_traits::datatype<extract_qd::EvaluationResults>()},
            {status_sub_.getTopic(), ros::message_traits::datatype<extract_qd::WorkerStatus>()}},
        std::vector<std::string>{archive_srv_.getService(), corrected_srv_.getService(), checkpoint_srv_.getService(),
                                 pause_srv_.getService()},
        master_period, [](bool warning, const std::string& text) {
          if (warning) {
            ROS_WARN("optimizer: %s", text.c_str());
          } else {
            ROS_INFO("optimizer: %s", text.c_str());
          }
        });

  std_msgs::String config;
  config.data = YAML::Dump(experiment_.root);
  config_pub_.publish(config);
  std_msgs::String farm_text;
  farm_text.data = farm.to_yaml() + (signed_ ? "\nsigned: true\n" : "\nsigned: false\n");
  farm_pub_.publish(farm_text);
  const std::string bag_path = param(private_nh_, "record_bag", std::string());
  if (!bag_path.empty()) {
    const std::filesystem::path folder = std::filesystem::path(bag_path).parent_path();
    if (!folder.empty()) std::filesystem::create_directories(folder);
    bag_ = std::make_unique<rosbag::Bag>();
    bag_->open(bag_path, rosbag::bagmode::Write);  // throws rosbag::BagException: the node stops, saying why
    bag_->setCompression(rosbag::compression::LZ4);
    record("experiment_config", config);
    record("farm_config", farm_text);
    ROS_INFO("optimizer: recording requests, results, decisions and stats to %s", bag_path.c_str());
  }
  const Budget& b = run_->algorithm().budget();
  ROS_INFO(
      "optimizer: %s on %s, seed %llu, %llu generations; per generation %llu offspring x %llu samples + up to "
      "%llu extracted elites; output %s",
      experiment_.algorithm.name.c_str(), experiment_.task->spec().name.c_str(),
      static_cast<unsigned long long>(experiment_.run.seed),
      static_cast<unsigned long long>(experiment_.run.generations), static_cast<unsigned long long>(b.offspring),
      static_cast<unsigned long long>(b.samples_per_offspring), static_cast<unsigned long long>(b.max_extracts),
      experiment_.run.output.c_str());
  ROS_INFO(
      "optimizer: workers: health tracking %s (quarantine after %llu faults, deadlines %.1f-%.0f s), audits %.0f%%, "
      "%s",
      farm.health.enabled ? "on" : "off", static_cast<unsigned long long>(farm.health.max_faults),
      farm.health.deadline_floor_s, farm.health.deadline_ceiling_s, 100.0 * farm.audit_fraction,
      signed_ ? "signed traffic (shared key)" : "unsigned traffic (no ~key_file)");
  if (!experiment_.run.resume_from.empty())
    ROS_INFO("optimizer: resumed from %s at generation %llu", experiment_.run.resume_from.c_str(),
             static_cast<unsigned long long>(run_->algorithm().generation()));
}

double OptimizerNode::now() const { return ros::WallTime::now().toSec(); }

void OptimizerNode::farm_log(LogLevel level, const std::string& text) const {
  switch (level) {
    case LogLevel::kDebug: ROS_DEBUG("optimizer: %s", text.c_str()); break;
    case LogLevel::kInfo: ROS_INFO("optimizer: %s", text.c_str()); break;
    case LogLevel::kWarn: ROS_WARN("optimizer: %s", text.c_str()); break;
    case LogLevel::kError: ROS_ERROR("optimizer: %s", text.c_str()); break;
  }
}

void OptimizerNode::on_worker_status(const extract_qd::WorkerStatus::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  run_->heartbeat(conv::from_msg(*msg), now());
  for (const WorkerRefusal& r : run_->take_refusals()) {
    extract_qd::WorkerRefusal refusal;
    refusal.worker_id = r.worker;
    refusal.reason = r.reason;
    refusal.protocol_version = kProtocolVersion;
    refusals_pub_.publish(refusal);
  }
}

void OptimizerNode::on_results(const extract_qd::EvaluationResults::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  record("evaluation_results", *msg);  // everything received, valid or not: replay validates it again
  const double begin = now();
  // Copied into buffers of results told earlier, from a message that goes back to its pool: in a
  // long run, neither deserialising nor converting allocates per result.
  ResultBatch batch;
  batch.results = run_->result_buffers(msg->results.size());
  conv::from_msg(*msg, batch);
  run_->receive(std::move(batch), begin);
  record_decisions();
  busy_s_ += now() - begin;
  changed_.notify_all();  // a correction may have finished
}

bool OptimizerNode::reachable(const std::string& worker) {
  auto it = worker_pubs_.find(worker);
  if (it == worker_pubs_.end()) {
    const std::string topic = request_topic(worker);
    std::string error;
    if (worker.empty() || worker[0] != '/' || !ros::names::validate(topic, error)) {
      ROS_WARN_THROTTLE(10.0,
                        "optimizer: worker id '%s' is no fully resolved node name (docs/protocol.md): it gets "
                        "no work",
                        worker.c_str());
      return false;
    }
    // Deep enough for every batch a round may queue for one worker while its connection is busy.
    it = worker_pubs_.emplace(worker, nh_.advertise<extract_qd::EvaluationRequest>(topic, 1024)).first;
    ROS_DEBUG("optimizer: opened %s for worker %s", topic.c_str(), worker.c_str());
  }
  // Only a connected subscriber hears a batch: one sent earlier would be lost (a whole deadline).
  return it->second.getNumSubscribers() > 0;
}

void OptimizerNode::publish(std::vector<RequestBatch> requests) {
  // Without a monitor the copy is not published at all, so it costs no serialisation whatever
  // roscpp does with a topic nobody hears.
  const bool monitored = requests_pub_.getNumSubscribers() > 0;
  extract_qd::EvaluationRequest& msg = request_msg_;
  for (RequestBatch& r : requests) {
    conv::to_msg(r, msg);
    const auto it = worker_pubs_.find(r.worker);
    if (it != worker_pubs_.end()) {
      it->second.publish(msg);
    } else {  // cannot happen: a worker is in service only once reachable() opened its topic
      ROS_ERROR("optimizer: no request topic for worker %s; batch %llu is lost", r.worker.c_str(),
                static_cast<unsigned long long>(r.batch_id));
    }
    if (monitored) requests_pub_.publish(msg);
    record("evaluation_requests", msg);
  }
  run_->recycle(std::move(requests));
}

void OptimizerNode::record_decisions() {
  for (const FarmDecision& d : run_->take_decisions()) record("evaluation_decisions", conv::to_msg(d));
}

void OptimizerNode::step() {
  const double t = now();
  if (!started_) {
    const auto eligible = run_->eligible_workers(t);
    if (eligible.size() < min_workers_) return;
    // A recorder must hear everything from the first request on: on the requests' copy, on
    // config (beside every worker) and on stats (workers wait for it on their results).
    if (wait_for_recorder_ &&
        (requests_pub_.getNumSubscribers() < 1 || config_pub_.getNumSubscribers() < eligible.size() + 1 ||
         stats_pub_.getNumSubscribers() < 1)) {
      ROS_INFO_THROTTLE(5.0, "optimizer: waiting for the recorder to subscribe");
      return;
    }
    started_ = true;
    cpu_at_start_ = process_cpu_s();
    start_time_ = t - (output_.elapsed_s.empty() ? 0.0 : output_.elapsed_s.back());
    generation_start_ = t;
    ROS_INFO("optimizer: %zu workers live, starting", eligible.size());
  }
  const bool was_open = run_->algorithm().generation_open();
  publish(run_->step(t));
  record_decisions();
  if (!was_open && run_->algorithm().generation_open()) generation_start_ = t;
  if (run_->algorithm().generation() != seen_generation_) after_generation_closed();
  if (run_->done() && !done_) finish_run();
  changed_.notify_all();
}

void OptimizerNode::after_generation_closed() {
  seen_generation_ = run_->algorithm().generation();
  const double t = now();
  const GenerationMetrics& m = run_->algorithm().last_metrics();
  output_.history.push_back(m);
  output_.elapsed_s.push_back(t - start_time_);
  const FarmStats farm = run_->stats(t);
  output_.rejected_results = resumed_rejected_ + farm.rejected_results;
  extract_qd::GenerationStats stats = conv::to_msg(m);
  stats.rejected_results = output_.rejected_results;
  stats.resent_jobs = farm.resent_jobs;
  stats.live_workers = static_cast<std::uint32_t>(farm.live_workers);
  stats.quarantined_workers = static_cast<std::uint32_t>(farm.quarantined_workers);
  stats.banned_workers = static_cast<std::uint32_t>(farm.banned_workers);
  stats.late_batches = farm.late_batches;
  stats.audited_jobs = farm.audited_jobs;
  stats.audit_mismatches = farm.audit_mismatches;
  stats.copy_evaluations = farm.copy_evaluations;
  stats.elapsed = t - start_time_;
  stats.generation_time = t - generation_start_;
  generation_start_ = t;
  if (const PolicyGradientLearner* learner = run_->algorithm().learner()) {
    stats.critic_loss = run_->algorithm().last_training().last_critic_loss;
    stats.replay_transitions = learner->buffer_size();
  }
  stats_pub_.publish(stats);
  record("generation_stats", stats);
  const std::uint64_t total = experiment_.run.generations;
  if (seen_generation_ == total) output_.optimizer_cpu_s = process_cpu_s() - cpu_at_start_;
  if (t - last_log_ >= 2.0 || seen_generation_ == total) {
    last_log_ = t;
    const double rate = stats.elapsed > 0 ? static_cast<double>(m.evaluations) / stats.elapsed : 0.0;
    const double left =
        stats.elapsed / static_cast<double>(seen_generation_) * static_cast<double>(total - seen_generation_);
    char learner[96] = "";
    if (run_->algorithm().learner())
      std::snprintf(learner, sizeof(learner), "  critic loss %.3g (%llu transitions)", stats.critic_loss,
                    static_cast<unsigned long long>(stats.replay_transitions));
    char farm_text[96] = "";
    if (farm.quarantined_workers + farm.banned_workers > 0)
      std::snprintf(farm_text, sizeof(farm_text), " (+%llu quarantined, %llu banned)",
                    static_cast<unsigned long long>(farm.quarantined_workers),
                    static_cast<unsigned long long>(farm.banned_workers));
    ROS_INFO("gen %llu/%llu  evals %llu  QD %.2f  cov %.1f%%  samples %.1f  %.0f evals/s  workers %u%s  ETA %.0fs%s",
             static_cast<unsigned long long>(seen_generation_), static_cast<unsigned long long>(total),
             static_cast<unsigned long long>(m.evaluations), m.illusory_qd_score, 100.0 * m.coverage, m.average_samples,
             rate, stats.live_workers, farm_text, left, learner);
  }
  // Rendered only for a listener, except the last one, which stays latched for late viewers.
  if (image_every_ > 0 &&
      ((seen_generation_ % image_every_ == 0 && image_pub_.getNumSubscribers() > 0) || seen_generation_ == total))
    publish_archive_image();
  const std::uint64_t every = experiment_.run.checkpoint_every;
  if (every > 0 && seen_generation_ % every == 0) write_checkpoint(checkpoint_path(experiment_));
  for (const std::string& path : checkpoint_requests_) write_checkpoint(path);
  if (!checkpoint_requests_.empty()) {
    checkpoint_requests_.clear();
    changed_.notify_all();
  }
}

int OptimizerNode::run() {
  ros::AsyncSpinner service_spinner(1);  // global queue: services
  service_spinner.start();
  const double begin = now();
  bool warned = false;
  int code = 0;
  std::string why;
  while (ros::ok()) {
    work_queue_.callAvailable(ros::WallDuration(0.01));
    std::lock_guard<std::mutex> lock(mutex_);
    const double step_begin = now();
    // At once when the run has something to send; else every few milliseconds, for what the clock
    // decides (deadlines, dead workers, probes). A step after every answer would cost the optimiser
    // more per generation the more workers (and so answers) there are.
    if (!started_ || done_ || run_->step_wanted() || step_begin - last_step_ >= kStepPeriod_s) {
      last_step_ = step_begin;
      step();
      busy_s_ += now() - step_begin;
    }
    if (!started_ && now() - begin > startup_timeout_s_) {
      char text[256];
      std::snprintf(
          text, sizeof(text), "fewer than %llu simulator workers for task %s appeared within startup_timeout (%.0f s)",
          static_cast<unsigned long long>(min_workers_), experiment_.task->spec().name.c_str(), startup_timeout_s_);
      ROS_FATAL("optimizer: %s", text);
      code = 1;
      why = text;
      break;
    }
    if (started_ && !done_ && run_->eligible_workers(now()).empty()) {
      if (!warned) ROS_WARN("optimizer: no live simulator worker in service; waiting for one");
      warned = true;
    } else {
      warned = false;
    }
    if (done_ && exit_when_done_) break;
  }
  if (!done_ && code == 0) {
    code = 1;
    why = "interrupted (ROS shut down: SIGINT, rosnode kill or roslaunch) at generation " +
          std::to_string(run_->algorithm().generation());
  }
  if (code != 0)
    write_run_status(experiment_.run.output,
                     {"failed", code, why, run_->algorithm().generation(), experiment_.run.generations,
                      "optimizer_node " + ros::this_node::getName()});
  // Give recorders time to drain the last results and stats before roslaunch tears down.
  if (done_ && exit_when_done_) ros::WallDuration(exit_delay_s_).sleep();
  service_spinner.stop();
  master_watch_.reset();
  return code;
}

}  // namespace eqd
