// The optimiser node's services, checkpoints and outputs (summary, workers.json, status.json).
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "extract_qd/ros/conversions.hpp"
#include "extract_qd/ros/optimizer_node.hpp"

namespace eqd {

namespace conv = ros_conversions;

void OptimizerNode::publish_archive_image() {
  try {
    sensor_msgs::Image image = conv::to_msg(render_archive_image(run_->algorithm().container(), image_options_));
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
    save_checkpoint(path, run_->algorithm(),
                    CheckpointHistory{output_.history, output_.elapsed_s, output_.rejected_results},
                    experiment_fingerprint(experiment_));
    last_checkpoint_message_ = "";
  } catch (const std::exception& e) {
    last_checkpoint_message_ = e.what();
    ROS_ERROR("optimizer: checkpoint failed: %s", e.what());
  }
}

void OptimizerNode::write_workers_json() const {
  const std::string path = experiment_.run.output + "/workers.json";
  std::ofstream out(path, std::ios::trunc);
  if (!out) {
    ROS_ERROR("optimizer: cannot write %s", path.c_str());
    return;
  }
  out << "{\n  \"workers\": [";
  bool first = true;
  for (const auto& [name, r] : run_->health().records()) {
    char line[1024];
    std::snprintf(line, sizeof(line),
                  "%s\n    {\"name\": \"%s\", \"state\": \"%s\", \"batches_sent\": %llu, \"answered\": %llu, "
                  "\"late\": %llu, \"rejected_batches\": %llu, \"results_accepted\": %llu, \"results_rejected\": %llu, "
                  "\"failures\": %llu, \"false_failures\": %llu, \"probes\": %llu, \"faults\": %llu, "
                  "\"quarantines\": %llu, \"compute_time_s\": %.6g, \"seconds_per_job\": %.6g}",
                  first ? "" : ",", name.c_str(), to_string(r.state), static_cast<unsigned long long>(r.batches_sent),
                  static_cast<unsigned long long>(r.answered), static_cast<unsigned long long>(r.late),
                  static_cast<unsigned long long>(r.rejected), static_cast<unsigned long long>(r.results_accepted),
                  static_cast<unsigned long long>(r.results_rejected), static_cast<unsigned long long>(r.failures),
                  static_cast<unsigned long long>(r.false_failures), static_cast<unsigned long long>(r.probes),
                  static_cast<unsigned long long>(r.faults), static_cast<unsigned long long>(r.quarantines),
                  r.compute_time_s, r.per_job_s);
    out << line;
    first = false;
  }
  const FarmStats s = run_->stats(now());
  out << "\n  ],\n  \"late_batches\": " << s.late_batches << ",\n  \"audited_jobs\": " << s.audited_jobs
      << ",\n  \"audit_mismatches\": " << s.audit_mismatches << ",\n  \"copy_evaluations\": " << s.copy_evaluations
      << ",\n  \"waived_jobs\": " << s.waived_jobs << ",\n  \"unsigned_rejected\": " << s.unsigned_rejected
      << ",\n  \"rejected_results\": " << s.rejected_results << "\n}\n";
}

void OptimizerNode::finish_run() {
  done_ = true;
  output_.corrected = run_->final_correction();
  output_.optimisation_s = output_.elapsed_s.empty() ? 0.0 : output_.elapsed_s.back();
  output_.correction_s = (now() - start_time_) - output_.optimisation_s;
  output_.optimizer_busy_s = busy_s_;
  const FarmStats farm = run_->stats(now());
  output_.rejected_results = resumed_rejected_ + farm.rejected_results;
  if (bag_) bag_->close();  // complete before the outputs appear, so summary.json means the bag is final
  bag_.reset();
  std::string failure;
  try {
    write_outputs(experiment_.run.output, experiment_, run_->algorithm(), output_);
    write_workers_json();
  } catch (const std::exception& e) {
    failure = std::string("could not write outputs: ") + e.what();
    ROS_ERROR("optimizer: %s", failure.c_str());
  }
  write_run_status(experiment_.run.output,
                   {failure.empty() ? "ok" : "failed", failure.empty() ? 0 : 1, failure, run_->algorithm().generation(),
                    experiment_.run.generations, "optimizer_node " + ros::this_node::getName()});
  const CorrectedArchive& corrected = output_.corrected;
  ROS_INFO(
      "optimizer: done. corrected QD-score %.4f (coverage %.1f%%, max fitness %.4f; illusory QD-score %.4f); "
      "%llu results rejected, %llu jobs resent, %llu workers quarantined, %llu banned; wrote %s/summary.json",
      corrected.qd_score, 100.0 * corrected.coverage, corrected.max_fitness,
      output_.history.empty() ? 0.0 : output_.history.back().illusory_qd_score,
      static_cast<unsigned long long>(output_.rejected_results), static_cast<unsigned long long>(farm.resent_jobs),
      static_cast<unsigned long long>(farm.quarantined_workers), static_cast<unsigned long long>(farm.banned_workers),
      experiment_.run.output.c_str());
  changed_.notify_all();
}

bool OptimizerNode::on_get_archive(extract_qd::GetArchive::Request& req, extract_qd::GetArchive::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  const GridContainer& c = run_->algorithm().container();
  res.generation = run_->algorithm().generation();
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
    corrected = correct_archive(run_->algorithm().container(), *experiment_.task, nullptr);
    res.method = "ground_truth";
  } else {
    // Re-evaluate the top layer as it is now, through the simulators (an external task's
    // evaluators answer noise-free jobs when they have a ground truth); the archive may move on
    // meanwhile, so the correction is of the elites that were sent.
    const bool noise_free = experiment_.task->evaluators_have_ground_truth() && !req.force_reevaluation;
    const std::shared_ptr<const DistributedRun::Correction> c = run_->start_correction(r, noise_free);
    const bool finished = changed_.wait_for(lock, std::chrono::duration<double>(correction_timeout_s_),
                                            [&] { return run_->finished(*c) || !ros::ok(); });
    if (!finished || !run_->finished(*c)) {
      res.success = false;
      res.message =
          "re-evaluations did not complete within correction_timeout (" + std::to_string(correction_timeout_s_) + " s)";
      return true;
    }
    corrected = run_->corrected(*c);
    res.method = noise_free ? "ground_truth" : std::to_string(r) + "_reevaluations";
  }
  res.success = true;
  res.corrected_qd_score = corrected.qd_score;
  res.coverage = corrected.coverage;
  res.max_fitness = corrected.max_fitness;
  for (const CorrectedElite& e : corrected.elites) res.elites.push_back(conv::to_msg(e));
  return true;
}

bool OptimizerNode::on_pause(std_srvs::SetBool::Request& req, std_srvs::SetBool::Response& res) {
  std::lock_guard<std::mutex> lock(mutex_);
  const bool was = run_->dispatching_paused();
  run_->set_dispatching_paused(req.data, now());
  res.success = true;
  const std::string generation = " at generation " + std::to_string(run_->algorithm().generation());
  if (req.data) {
    res.message = std::string(was ? "already paused" : "paused") + generation +
                  ": no new batch is sent; answers to the batches out are kept";
  } else {
    res.message = std::string(was ? "resumed" : "was not paused") + generation;
  }
  ROS_INFO("optimizer: pause service: %s", res.message.c_str());
  changed_.notify_all();
  return true;
}

bool OptimizerNode::on_save_checkpoint(extract_qd::SaveCheckpoint::Request& req,
                                       extract_qd::SaveCheckpoint::Response& res) {
  std::unique_lock<std::mutex> lock(mutex_);
  const std::string path = req.path.empty() ? checkpoint_path(experiment_) : req.path;
  if (run_->algorithm().generation_open()) {
    checkpoint_requests_.push_back(path);
    changed_.wait(lock, [&] { return checkpoint_requests_.empty() || !ros::ok(); });
  } else {
    write_checkpoint(path);
  }
  res.success = last_checkpoint_message_.empty();
  res.message = last_checkpoint_message_;
  res.path = path;
  res.generation = run_->algorithm().generation();
  return true;
}

}  // namespace eqd
