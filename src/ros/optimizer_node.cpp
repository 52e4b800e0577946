#include "extract_qd/ros/optimizer_node.hpp"

#include <std_msgs/String.h>
#include <cstdio>
#include <unistd.h>

#include <extract_qd/EvaluationRequest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cmath>
#include <sstream>

#include "extract_qd/ros/conversions.hpp"

namespace eqd {

namespace conv = ros_conversions;

namespace {

// Correction jobs live in their own id space: top bit set, then a 23-bit request tag.
constexpr std::uint64_t kCorrectionBit = 1ULL << 63;
std::uint64_t correction_job_id(std::uint64_t tag, std::size_t index) {
  return kCorrectionBit | (tag << 40) | static_cast<std::uint64_t>(index + 1);
}
bool is_correction_job(std::uint64_t id) { return (id & kCorrectionBit) != 0; }
std::uint64_t correction_tag(std::uint64_t id) { return (id & ~kCorrectionBit) >> 40; }
std::size_t correction_index(std::uint64_t id) { return static_cast<std::size_t>((id & ((1ULL << 40) - 1)) - 1); }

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

DispatchConfig dispatch_config(const ros::NodeHandle& nh) {
  DispatchConfig c;
  c.worker_timeout_s = param(nh, "worker_timeout", c.worker_timeout_s);
  c.result_timeout_s = param(nh, "result_timeout", c.result_timeout_s);
  const int chunks = param(nh, "chunks_per_worker", static_cast<int>(c.chunks_per_worker));
  const int attempts = param(nh, "max_attempts", static_cast<int>(c.max_attempts));
  if (chunks < 1) throw std::invalid_argument("parameter '" + nh.resolveName("chunks_per_worker") + "' must be >= 1");
  if (attempts < 1) throw std::invalid_argument("parameter '" + nh.resolveName("max_attempts") + "' must be >= 1");
  if (!(c.worker_timeout_s > 0)) throw std::invalid_argument("parameter '" + nh.resolveName("worker_timeout") + "' must be > 0");
  if (!(c.result_timeout_s > 0)) throw std::invalid_argument("parameter '" + nh.resolveName("result_timeout") + "' must be > 0");
  c.chunks_per_worker = static_cast<std::uint64_t>(chunks);
  c.max_attempts = static_cast<std::uint64_t>(attempts);
  return c;
}

}  // namespace

OptimizerNode::OptimizerNode(ros::NodeHandle nh, ros::NodeHandle private_nh)
    : nh_(nh),
      private_nh_(private_nh),
      experiment_(experiment_from_params(private_nh)),
      dispatcher_(dispatch_config(private_nh)) {
  algorithm_ = std::make_unique<ExtractQD>(experiment_.algorithm, experiment_.task->spec(), experiment_.run.seed);
  const int min_workers = param(private_nh_, "min_workers", 1);
  if (min_workers < 1) throw std::invalid_argument("parameter '" + private_nh_.resolveName("min_workers") + "' must be >= 1");
  min_workers_ = static_cast<std::uint64_t>(min_workers);
  startup_timeout_s_ = param(private_nh_, "startup_timeout", startup_timeout_s_);
  correction_timeout_s_ = param(private_nh_, "correction_timeout", correction_timeout_s_);
  exit_when_done_ = param(private_nh_, "exit_when_done", exit_when_done_);
  exit_delay_s_ = param(private_nh_, "exit_delay", exit_delay_s_);
  wait_for_recorder_ = param(private_nh_, "wait_for_recorder", wait_for_recorder_);
  const int image_every = param(private_nh_, "image_every", 10);
  const int image_scale = param(private_nh_, "image_scale", 0);
  if (image_every < 0) throw std::invalid_argument("parameter '" + private_nh_.resolveName("image_every") + "' must be >= 0");
  if (image_scale < 0) throw std::invalid_argument("parameter '" + private_nh_.resolveName("image_scale") + "' must be >= 0");
  image_every_ = static_cast<std::uint64_t>(image_every);
  image_options_.scale = static_cast<std::uint32_t>(image_scale);
  image_options_.encoding = param<std::string>(private_nh_, "image_encoding", "rgb8");
  if (image_options_.encoding != "rgb8" && image_options_.encoding != "mono8")
    throw std::invalid_argument("parameter '" + private_nh_.resolveName("image_encoding") + "' must be rgb8 or mono8, not '" +
                                image_options_.encoding + "'");
  output_ = resume_if_requested(experiment_, *algorithm_);
  seen_generation_ = algorithm_->generation();
  std::ostringstream id;
  id << "run-" << getpid() << "-" << std::chrono::steady_clock::now().time_since_epoch().count();
  run_id_ = id.str();

  // Deep queues: a recorder that lags briefly must not lose requests.
  requests_pub_ = nh_.advertise<extract_qd::EvaluationRequest>("evaluation_requests", 4096);
  stats_pub_ = nh_.advertise<extract_qd::GenerationStats>("generation_stats", 1000);
  config_pub_ = nh_.advertise<std_msgs::String>("experiment_config", 1, /*latch=*/true);
  // Latched: a viewer that opens mid-run gets the latest archive at once.
  if (image_every_ > 0) image_pub_ = nh_.advertise<sensor_msgs::Image>("archive_image", 4, /*latch=*/true);

  ros::SubscribeOptions results_opts = ros::SubscribeOptions::create<extract_qd::EvaluationResults>(
      "evaluation_results", 1000, boost::bind(&OptimizerNode::on_results, this, boost::placeholders::_1),
      ros::VoidPtr(), &work_queue_);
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

  std_msgs::String config;
  config.data = YAML::Dump(experiment_.root);
  config_pub_.publish(config);
  const std::string bag_path = param(private_nh_, "record_bag", std::string());
  if (!bag_path.empty()) {
    const std::filesystem::path folder = std::filesystem::path(bag_path).parent_path();
    if (!folder.empty()) std::filesystem::create_directories(folder);
    bag_ = std::make_unique<rosbag::Bag>();
    bag_->open(bag_path, rosbag::bagmode::Write);  // throws rosbag::BagException: the node stops, saying why
    bag_->setCompression(rosbag::compression::LZ4);
    record("experiment_config", config);
    ROS_INFO("optimizer: recording requests, results and stats to %s", bag_path.c_str());
  }
  const Budget& b = algorithm_->budget();
  ROS_INFO("optimizer: %s on %s, seed %llu, %llu generations; per generation %llu offspring x %llu samples + up to "
           "%llu extracted elites; output %s",
           experiment_.algorithm.name.c_str(), experiment_.task->spec().name.c_str(),
           static_cast<unsigned long long>(experiment_.run.seed),
           static_cast<unsigned long long>(experiment_.run.generations),
           static_cast<unsigned long long>(b.offspring), static_cast<unsigned long long>(b.samples_per_offspring),
           static_cast<unsigned long long>(b.max_extracts), experiment_.run.output.c_str());
  if (!experiment_.run.resume_from.empty())
    ROS_INFO("optimizer: resumed from %s at generation %llu", experiment_.run.resume_from.c_str(),
             static_cast<unsigned long long>(algorithm_->generation()));
}

double OptimizerNode::now() const { return ros::WallTime::now().toSec(); }

void OptimizerNode::on_worker_status(const extract_qd::WorkerStatus::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (msg->task != experiment_.task->spec().name) {
    ROS_WARN_THROTTLE(10.0, "optimizer: ignoring worker %s: it runs task '%s', this run needs '%s'",
                      msg->worker_id.c_str(), msg->task.c_str(), experiment_.task->spec().name.c_str());
    return;
  }
  dispatcher_.heartbeat(msg->worker_id, now());
}

void OptimizerNode::on_results(const extract_qd::EvaluationResults::ConstPtr& msg) {
  std::lock_guard<std::mutex> lock(mutex_);
  record("evaluation_results", *msg);  // everything received, valid or not: replay validates it again
  const double begin = now();
  struct Busy {
    double& total;
    double begin;
    const OptimizerNode& node;
    ~Busy() { total += node.now() - begin; }
  } busy{busy_s_, begin, *this};
  if (msg->run_id != run_id_) {
    output_.rejected_results += msg->results.size();
    ROS_WARN_THROTTLE(5.0, "optimizer: rejected %zu results from worker '%s' for run '%s' (this run is '%s')",
                      msg->results.size(), msg->worker_id.c_str(), msg->run_id.c_str(), run_id_.c_str());
    return;
  }
  std::vector<EvaluationResult> for_algorithm;
  for (const auto& r : msg->results) {
    if (r.status != extract_qd::JobResult::STATUS_OK && r.status != extract_qd::JobResult::STATUS_FAILED) {
      ++output_.rejected_results;  // malformed: the job stays open and will be sent again
      ROS_WARN("optimizer: rejected result from %s (bad_status): job %llu has unknown status %u",
               msg->worker_id.c_str(), static_cast<unsigned long long>(r.job_id), static_cast<unsigned>(r.status));
      continue;
    }
    EvaluationResult result = conv::from_msg(r);
    if (is_correction_job(result.job_id)) {
      handle_correction_result(result);
    } else {
      for_algorithm.push_back(std::move(result));
    }
  }
  if (!for_algorithm.empty()) {
    const double before_tell = now();
    const std::vector<TellOutcome> outcomes = algorithm_->tell(std::move(for_algorithm));
    dispatcher_.pause(now() - before_tell);  // closing a generation may train a critic for seconds
    for (const TellOutcome& o : outcomes) {
      if (!o.rejected()) {
        dispatcher_.completed(o.job_id);
        if (o.status == TellStatus::kEvaluationFailed)
          ROS_WARN("optimizer: job %llu failed on worker %s: %s", static_cast<unsigned long long>(o.job_id),
                   msg->worker_id.c_str(), o.reason.c_str());
        continue;
      }
      ++output_.rejected_results;
      // A resent job answered twice is expected; anything else is worth a warning.
      if (o.status == TellStatus::kDuplicate || o.status == TellStatus::kStale) {
        ROS_DEBUG("optimizer: late duplicate from %s: %s", msg->worker_id.c_str(), o.reason.c_str());
      } else {
        ROS_WARN("optimizer: rejected result from %s (%s): %s", msg->worker_id.c_str(), to_string(o.status),
                 o.reason.c_str());
      }
    }
  }
  step();
}

void OptimizerNode::handle_correction_result(const EvaluationResult& result) {
  const std::uint64_t tag = correction_tag(result.job_id);
  for (auto& c : corrections_) {
    if (c->tag != tag) continue;
    const std::size_t index = correction_index(result.job_id);
    if (index >= c->jobs.size() || c->answered[index]) {
      ++output_.rejected_results;
      ROS_DEBUG("optimizer: re-evaluation result for job %llu is unknown or a duplicate",
                static_cast<unsigned long long>(result.job_id));
      return;
    }
    const std::size_t dim = experiment_.task->spec().descriptor.dimension();
    bool valid = !result.ok || (result.fitness.size() == c->reevaluations &&
                                result.descriptors.size() == c->reevaluations * dim);
    for (double v : result.fitness) valid = valid && std::isfinite(v);
    for (double v : result.descriptors) valid = valid && std::isfinite(v);
    if (!valid) {
      ++output_.rejected_results;
      ROS_WARN("optimizer: rejected malformed re-evaluation result for job %llu",
               static_cast<unsigned long long>(result.job_id));
      return;
    }
    c->results[index] = result;
    c->answered[index] = true;
    dispatcher_.completed(result.job_id);
    if (--c->remaining == 0) {
      c->finished = true;
      changed_.notify_all();
    }
    return;
  }
  ++output_.rejected_results;
  ROS_WARN("optimizer: rejected re-evaluation result for job %llu: no such correction (over or never issued)",
           static_cast<unsigned long long>(result.job_id));
}

std::shared_ptr<OptimizerNode::Correction> OptimizerNode::start_correction(std::uint64_t reevaluations) {
  auto c = std::make_shared<Correction>();
  c->tag = next_correction_tag_++;
  c->reevaluations = reevaluations;
  c->entries = top_layer_entries(algorithm_->container());
  c->jobs = corrected_archive_jobs(algorithm_->container(), reevaluations, experiment_.run.seed);
  std::vector<std::uint64_t> ids;
  for (std::size_t i = 0; i < c->jobs.size(); ++i) {
    c->jobs[i].id = correction_job_id(c->tag, i);
    ids.push_back(c->jobs[i].id);
  }
  c->results.resize(c->jobs.size());
  c->answered.assign(c->jobs.size(), false);
  c->remaining = c->jobs.size();
  c->finished = c->jobs.empty();
  corrections_.push_back(c);
  dispatcher_.submit(ids);
  return c;
}

CorrectedArchive OptimizerNode::finish_correction(const Correction& c) const {
  return correct_entries(c.entries, algorithm_->container().geometry(), *experiment_.task, &c.results);
}

void OptimizerNode::send(const std::vector<Assignment>& assignments) {
  for (const Assignment& a : assignments) {
    extract_qd::EvaluationRequest request;
    request.run_id = run_id_;
    request.worker_id = a.worker;
    request.batch_id = a.batch_id;
    request.generation = algorithm_->generation();
    request.task = experiment_.task->spec().name;
    request.jobs.reserve(a.job_ids.size());
    for (std::uint64_t id : a.job_ids) {
      if (is_correction_job(id)) {
        for (const auto& c : corrections_) {
          if (c->tag == correction_tag(id)) request.jobs.push_back(conv::to_msg(c->jobs[correction_index(id)]));
        }
      } else {
        if (const Job* job = algorithm_->find_job(id)) request.jobs.push_back(conv::to_msg(*job));
      }
    }
    requests_pub_.publish(request);
    record("evaluation_requests", request);
  }
}

void OptimizerNode::step() {
  double t = now();
  if (!started_) {
    const auto live = dispatcher_.live_workers(t);
    if (live.size() < min_workers_) return;
    // A recorder must hear everything from the first request on: every worker plus the recorder
    // on requests and config, the recorder on stats (workers wait for it on their results).
    if (wait_for_recorder_ && (requests_pub_.getNumSubscribers() < live.size() + 1 ||
                               config_pub_.getNumSubscribers() < live.size() + 1 || stats_pub_.getNumSubscribers() < 1)) {
      ROS_INFO_THROTTLE(5.0, "optimizer: waiting for the recorder to subscribe");
      return;
    }
    started_ = true;
    start_time_ = t - (output_.elapsed_s.empty() ? 0.0 : output_.elapsed_s.back());
    ROS_INFO("optimizer: %zu workers live, starting", live.size());
  }
  if (algorithm_->generation() != seen_generation_) after_generation_closed();
  // The next round: a new generation's first, or the sequential Adapt-ME's next one.
  if (!algorithm_->awaiting_results() &&
      (algorithm_->generation_open() || algorithm_->generation() < experiment_.run.generations)) {
    if (!algorithm_->generation_open()) generation_start_ = t;
    std::vector<std::uint64_t> ids;
    for (const Job& job : algorithm_->ask()) ids.push_back(job.id);
    dispatcher_.submit(ids);
    const double asked = now();
    dispatcher_.pause(asked - t);  // policy-gradient children can take seconds to make
    t = asked;
  }
  if (algorithm_->generation() >= experiment_.run.generations && !final_correction_ && !done_) {
    if (experiment_.task->has_ground_truth()) {
      finish_run(correct_archive(algorithm_->container(), *experiment_.task, nullptr));
    } else {
      final_correction_ = start_correction(experiment_.run.reevaluations);
    }
  }
  send(dispatcher_.poll(t));
  for (std::uint64_t id : dispatcher_.take_exhausted()) {
    ROS_ERROR("optimizer: job %llu got no valid answer after %llu attempts; counted as a failed evaluation",
              static_cast<unsigned long long>(id), static_cast<unsigned long long>(dispatcher_.config().max_attempts));
    EvaluationResult failed;
    failed.job_id = id;
    failed.ok = false;
    failed.error = "no valid answer from any worker";
    if (is_correction_job(id)) {
      handle_correction_result(failed);
    } else {
      algorithm_->tell({failed});
    }
  }
  if (algorithm_->generation() != seen_generation_) after_generation_closed();
  if (final_correction_ && final_correction_->finished && !done_) finish_run(finish_correction(*final_correction_));
  // Forget finished corrections nobody waits for any more.
  corrections_.erase(std::remove_if(corrections_.begin(), corrections_.end(),
                                    [](const auto& c) { return c->finished && c.use_count() == 1; }),
                     corrections_.end());
}

void OptimizerNode::after_generation_closed() {
  seen_generation_ = algorithm_->generation();
  const double t = now();
  const GenerationMetrics& m = algorithm_->last_metrics();
  output_.history.push_back(m);
  output_.elapsed_s.push_back(t - start_time_);
  extract_qd::GenerationStats stats = conv::to_msg(m);
  stats.rejected_results = output_.rejected_results;
  stats.resent_jobs = dispatcher_.resent_jobs();
  stats.live_workers = static_cast<std::uint32_t>(dispatcher_.live_workers(t).size());
  stats.elapsed = t - start_time_;
  stats.generation_time = t - generation_start_;
  if (const PolicyGradientLearner* learner = algorithm_->learner()) {
    stats.critic_loss = algorithm_->last_training().last_critic_loss;
    stats.replay_transitions = learner->buffer_size();
  }
  stats_pub_.publish(stats);
  record("generation_stats", stats);
  const std::uint64_t total = experiment_.run.generations;
  if (t - last_log_ >= 2.0 || seen_generation_ == total) {
    last_log_ = t;
    const double rate = stats.elapsed > 0 ? static_cast<double>(m.evaluations) / stats.elapsed : 0.0;
    const double left = stats.elapsed / static_cast<double>(seen_generation_) * static_cast<double>(total - seen_generation_);
    char learner[96] = "";
    if (algorithm_->learner())
      std::snprintf(learner, sizeof(learner), "  critic loss %.3g (%llu transitions)", stats.critic_loss,
                    static_cast<unsigned long long>(stats.replay_transitions));
    ROS_INFO("gen %llu/%llu  evals %llu  QD %.2f  cov %.1f%%  samples %.1f  %.0f evals/s  workers %u  ETA %.0fs%s",
             static_cast<unsigned long long>(seen_generation_), static_cast<unsigned long long>(total),
             static_cast<unsigned long long>(m.evaluations), m.illusory_qd_score, 100.0 * m.coverage,
             m.average_samples, rate, stats.live_workers, left, learner);
  }
  // Rendered only for a listener, except the last one, which stays latched for late viewers.
  if (image_every_ > 0 && ((seen_generation_ % image_every_ == 0 && image_pub_.getNumSubscribers() > 0) ||
                           seen_generation_ == total))
    publish_archive_image();
  const std::uint64_t every = experiment_.run.checkpoint_every;
  if (every > 0 && seen_generation_ % every == 0) write_checkpoint(checkpoint_path(experiment_));
  for (const std::string& path : checkpoint_requests_) write_checkpoint(path);
  if (!checkpoint_requests_.empty()) {
    checkpoint_requests_.clear();
    changed_.notify_all();
  }
}

void OptimizerNode::publish_archive_image() {
  try {
    sensor_msgs::Image image = conv::to_msg(render_archive_image(algorithm_->container(), image_options_));
    image.header.stamp = ros::Time::now();
    image.header.frame_id = "archive";
    image.header.seq = static_cast<std::uint32_t>(seen_generation_);
    image_pub_.publish(image);
  } catch (const std::exception& e) {
    ROS_ERROR_THROTTLE(60.0, "optimizer: archive image not published: %s", e.what());
  }
}

void OptimizerNode::write_checkpoint(const std::string& path) {
  try {
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    if (!folder.empty()) std::filesystem::create_directories(folder);
    save_checkpoint(path, *algorithm_, CheckpointHistory{output_.history, output_.elapsed_s, output_.rejected_results},
                    experiment_fingerprint(experiment_));
    last_checkpoint_message_ = "";
  } catch (const std::exception& e) {
    last_checkpoint_message_ = e.what();
    ROS_ERROR("optimizer: checkpoint failed: %s", e.what());
  }
}

void OptimizerNode::finish_run(const CorrectedArchive& corrected) {
  done_ = true;
  output_.corrected = corrected;
  output_.optimisation_s = output_.elapsed_s.empty() ? 0.0 : output_.elapsed_s.back();
  output_.correction_s = (now() - start_time_) - output_.optimisation_s;
  output_.optimizer_busy_s = busy_s_;
  if (bag_) bag_->close();  // complete before the outputs appear, so summary.json means the bag is final
  bag_.reset();
  try {
    write_outputs(experiment_.run.output, experiment_, *algorithm_, output_);
  } catch (const std::exception& e) {
    ROS_ERROR("optimizer: could not write outputs: %s", e.what());
  }
  ROS_INFO("optimizer: done. corrected QD-score %.4f (coverage %.1f%%, max fitness %.4f; illusory QD-score %.4f); "
           "%llu results rejected, %llu jobs resent; wrote %s/summary.json",
           corrected.qd_score, 100.0 * corrected.coverage, corrected.max_fitness,
           output_.history.empty() ? 0.0 : output_.history.back().illusory_qd_score,
           static_cast<unsigned long long>(output_.rejected_results),
           static_cast<unsigned long long>(dispatcher_.resent_jobs()), experiment_.run.output.c_str());
  changed_.notify_all();
}

bool OptimizerNode::on_get_archive(extract_qd::GetArchive::Request& req, extract_qd::GetArchive::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  const GridContainer& c = algorithm_->container();
  res.generation = algorithm_->generation();
  res.cells = static_cast<std::uint32_t>(c.geometry().num_cells());
  res.depth = static_cast<std::uint32_t>(c.depth());
  res.filled_cells = static_cast<std::uint32_t>(c.filled_cells());
  res.qd_score = illusory_metrics(c, experiment_.task->spec().fitness_offset).illusory_qd_score;
  for (std::size_t cell = 0; cell < c.cells().size(); ++cell) {
    const auto& members = c.cells()[cell];
    const std::size_t n = req.full_depth ? members.size() : std::min<std::size_t>(1, members.size());
    for (std::size_t rank = 0; rank < n; ++rank) res.elites.push_back(conv::to_msg(*members[rank], cell, rank));
  }
  return true;
}

bool OptimizerNode::on_get_corrected_archive(extract_qd::GetCorrectedArchive::Request& req,
                                             extract_qd::GetCorrectedArchive::Response& res) {
  std::unique_lock<std::mutex> lock(mutex_);
  CorrectedArchive corrected;
  const std::uint64_t r = req.reevaluations > 0 ? req.reevaluations : experiment_.run.reevaluations;
  if (experiment_.task->has_ground_truth() && !req.force_reevaluation) {
    corrected = correct_archive(algorithm_->container(), *experiment_.task, nullptr);
    res.method = "ground_truth";
  } else {
    // Re-evaluate the top layer as it is now, through the simulators; the archive may move on
    // meanwhile, so the correction is of the elites that were sent.
    std::shared_ptr<Correction> c = start_correction(r);
    const bool finished = changed_.wait_for(lock, std::chrono::duration<double>(correction_timeout_s_),
                                            [&] { return c->finished || !ros::ok(); });
    if (!finished || !c->finished) {
      res.success = false;
      res.message = "re-evaluations did not complete within correction_timeout (" +
                    std::to_string(correction_timeout_s_) + " s)";
      return true;
    }
    corrected = finish_correction(*c);
    res.method = std::to_string(r) + "_reevaluations";
  }
  res.success = true;
  res.corrected_qd_score = corrected.qd_score;
  res.coverage = corrected.coverage;
  res.max_fitness = corrected.max_fitness;
  for (const CorrectedElite& e : corrected.elites) res.elites.push_back(conv::to_msg(e));
  return true;
}

bool OptimizerNode::on_save_checkpoint(extract_qd::SaveCheckpoint::Request& req,
                                       extract_qd::SaveCheckpoint::Response& res) {
  std::unique_lock<std::mutex> lock(mutex_);
  const std::string path = req.path.empty() ? checkpoint_path(experiment_) : req.path;
  if (algorithm_->generation_open()) {
    checkpoint_requests_.push_back(path);
    changed_.wait(lock, [&] { return checkpoint_requests_.empty() || !ros::ok(); });
  } else {
    write_checkpoint(path);
  }
  res.success = last_checkpoint_message_.empty();
  res.message = last_checkpoint_message_;
  res.path = path;
  res.generation = algorithm_->generation();
  return true;
}

int OptimizerNode::run() {
  ros::AsyncSpinner service_spinner(1);  // global queue: services
  service_spinner.start();
  const double begin = now();
  bool warned = false;
  while (ros::ok()) {
    work_queue_.callAvailable(ros::WallDuration(0.01));
    std::lock_guard<std::mutex> lock(mutex_);
    const double step_begin = now();
    step();
    busy_s_ += now() - step_begin;
    if (!started_ && now() - begin > startup_timeout_s_) {
      ROS_FATAL("optimizer: fewer than %llu simulator workers for task %s appeared within startup_timeout (%.0f s)",
                static_cast<unsigned long long>(min_workers_), experiment_.task->spec().name.c_str(), startup_timeout_s_);
      return 1;
    }
    if (started_ && !done_ && dispatcher_.live_workers(now()).empty()) {
      if (!warned) ROS_WARN("optimizer: no live simulator worker; waiting for one");
      warned = true;
    } else {
      warned = false;
    }
    if (done_ && exit_when_done_) break;
  }
  // Give recorders time to drain the last results and stats before roslaunch tears down.
  if (done_ && exit_when_done_) ros::WallDuration(exit_delay_s_).sleep();
  service_spinner.stop();
  return 0;
}

}  // namespace eqd
