#include "extract_qd/ros/conversions.hpp"

#include <cstdio>
#include <stdexcept>

namespace eqd::ros_conversions {

namespace {
std::vector<double> to_std(const Vector& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
}  // namespace

namespace {
// Into an existing message: a genotype of the same size is written in place.
void to_msg(const Job& job, extract_qd::EvaluationJob& msg) {
  msg.id = job.id;
  msg.generation = job.generation;
  msg.genotype.assign(job.genotype.data(), job.genotype.data() + job.genotype.size());
  msg.samples = job.samples;
  msg.noise_seed = job.noise_seed;
  msg.perturbation_sigma = job.perturbation_sigma;
  msg.record_transitions = job.record_transitions;
  msg.noise_free = job.noise_free;
}
}  // namespace

extract_qd::EvaluationJob to_msg(const Job& job) {
  extract_qd::EvaluationJob msg;
  to_msg(job, msg);
  return msg;
}

void from_msg(const extract_qd::EvaluationJob& msg, Job& job) {
  job.id = msg.id;
  job.generation = msg.generation;
  // From the map, not a temporary: an existing genotype of the right size is written in place.
  job.genotype = Eigen::Map<const Vector>(msg.genotype.data(), static_cast<Eigen::Index>(msg.genotype.size()));
  job.samples = msg.samples;
  job.noise_seed = msg.noise_seed;
  job.perturbation_sigma = msg.perturbation_sigma;
  job.record_transitions = msg.record_transitions;
  job.noise_free = msg.noise_free;
}

Job from_msg(const extract_qd::EvaluationJob& msg) {
  Job job;
  from_msg(msg, job);
  return job;
}

extract_qd::JobResult to_msg(EvaluationResult&& result) {
  extract_qd::JobResult msg;
  msg.job_id = result.job_id;
  msg.status = result.ok ? extract_qd::JobResult::STATUS_OK : extract_qd::JobResult::STATUS_FAILED;
  msg.error = std::move(result.error);
  msg.fitness = std::move(result.fitness);
  msg.descriptors = std::move(result.descriptors);
  msg.trajectories.resize(result.trajectories.size());
  for (std::size_t i = 0; i < result.trajectories.size(); ++i) {
    Trajectory& t = result.trajectories[i];
    extract_qd::Trajectory& m = msg.trajectories[i];
    m.steps = t.steps;
    m.observations = std::move(t.observations);
    m.actions = std::move(t.actions);
    m.rewards = std::move(t.rewards);
    m.terminated = t.terminated;
  }
  return msg;
}

extract_qd::JobResult to_msg(const EvaluationResult& result) { return to_msg(EvaluationResult(result)); }

EvaluationResult from_msg(extract_qd::JobResult&& msg) {
  EvaluationResult r;
  r.job_id = msg.job_id;
  r.ok = msg.status == extract_qd::JobResult::STATUS_OK;
  r.error = std::move(msg.error);
  if (msg.status != extract_qd::JobResult::STATUS_OK && msg.status != extract_qd::JobResult::STATUS_FAILED)
    r.error = "unknown result status " + std::to_string(msg.status) + (r.error.empty() ? "" : ": " + r.error);
  r.fitness = std::move(msg.fitness);
  r.descriptors = std::move(msg.descriptors);
  r.trajectories.resize(msg.trajectories.size());
  for (std::size_t i = 0; i < msg.trajectories.size(); ++i) {
    extract_qd::Trajectory& m = msg.trajectories[i];
    Trajectory& t = r.trajectories[i];
    t.steps = m.steps;
    t.observations = std::move(m.observations);
    t.actions = std::move(m.actions);
    t.rewards = std::move(m.rewards);
    t.terminated = m.terminated;
  }
  return r;
}

EvaluationResult from_msg(const extract_qd::JobResult& msg) { return from_msg(extract_qd::JobResult(msg)); }

namespace {
std::string bytes(const std::vector<std::uint8_t>& v) { return std::string(v.begin(), v.end()); }
std::vector<std::uint8_t> bytes(const std::string& s) { return std::vector<std::uint8_t>(s.begin(), s.end()); }
}  // namespace

RequestBatch from_msg(const extract_qd::EvaluationRequest& msg) {
  RequestBatch r;
  r.run_id = msg.run_id;
  r.worker = msg.worker_id;
  r.batch_id = msg.batch_id;
  r.generation = msg.generation;
  r.task = msg.task;
  r.purpose = static_cast<BatchPurpose>(msg.purpose);
  r.jobs.reserve(msg.jobs.size());
  for (const auto& j : msg.jobs) r.jobs.push_back(from_msg(j));
  r.signature = bytes(msg.signature);
  return r;
}

void to_msg(const RequestBatch& r, extract_qd::EvaluationRequest& msg) {
  msg.run_id = r.run_id;
  msg.worker_id = r.worker;
  msg.batch_id = r.batch_id;
  msg.generation = r.generation;
  msg.task = r.task;
  msg.purpose = static_cast<std::uint8_t>(r.purpose);
  msg.jobs.resize(r.jobs.size());
  for (std::size_t i = 0; i < r.jobs.size(); ++i) to_msg(r.jobs[i], msg.jobs[i]);
  msg.signature.assign(r.signature.begin(), r.signature.end());
}

extract_qd::EvaluationRequest to_msg(const RequestBatch& r) {
  extract_qd::EvaluationRequest msg;
  to_msg(r, msg);
  return msg;
}

ResultBatch from_msg(extract_qd::EvaluationResults&& msg) {
  ResultBatch b;
  b.run_id = std::move(msg.run_id);
  b.worker = std::move(msg.worker_id);
  b.batch_id = msg.batch_id;
  b.compute_time_s = msg.compute_time;
  b.results.reserve(msg.results.size());
  for (auto& m : msg.results) {
    const std::uint8_t status = m.status;
    std::string error = m.error;
    ReceivedResult rr;
    rr.status = status;
    rr.result = from_msg(std::move(m));
    rr.result.error = std::move(error);  // as sent: the tag covers it
    b.results.push_back(std::move(rr));
  }
  b.signature = bytes(msg.signature);
  return b;
}

ResultBatch from_msg(const extract_qd::EvaluationResults& msg) {
  ResultBatch b;
  from_msg(msg, b);
  return b;
}

void from_msg(const extract_qd::EvaluationResults& msg, ResultBatch& b) {
  b.run_id = msg.run_id;
  b.worker = msg.worker_id;
  b.batch_id = msg.batch_id;
  b.compute_time_s = msg.compute_time;
  b.results.resize(msg.results.size());
  for (std::size_t i = 0; i < msg.results.size(); ++i) {
    const extract_qd::JobResult& m = msg.results[i];
    ReceivedResult& rr = b.results[i];
    rr.status = m.status;
    EvaluationResult& r = rr.result;
    r.job_id = m.job_id;
    r.ok = m.status == extract_qd::JobResult::STATUS_OK;
    r.error = m.error;  // as sent: the tag covers it
    r.fitness.assign(m.fitness.begin(), m.fitness.end());
    r.descriptors.assign(m.descriptors.begin(), m.descriptors.end());
    r.trajectories.resize(m.trajectories.size());
    for (std::size_t k = 0; k < m.trajectories.size(); ++k) {
      const extract_qd::Trajectory& mt = m.trajectories[k];
      Trajectory& t = r.trajectories[k];
      t.steps = mt.steps;
      t.observations.assign(mt.observations.begin(), mt.observations.end());
      t.actions.assign(mt.actions.begin(), mt.actions.end());
      t.rewards.assign(mt.rewards.begin(), mt.rewards.end());
      t.terminated = mt.terminated;
    }
  }
  b.signature.assign(msg.signature.begin(), msg.signature.end());
}

extract_qd::EvaluationResults to_msg(ResultBatch&& b) {
  extract_qd::EvaluationResults msg;
  msg.run_id = std::move(b.run_id);
  msg.worker_id = std::move(b.worker);
  msg.batch_id = b.batch_id;
  msg.compute_time = b.compute_time_s;
  msg.results.reserve(b.results.size());
  for (ReceivedResult& rr : b.results) {
    extract_qd::JobResult m = to_msg(std::move(rr.result));
    m.status = rr.status;
    msg.results.push_back(std::move(m));
  }
  msg.signature = bytes(b.signature);
  return msg;
}

Heartbeat from_msg(const extract_qd::WorkerStatus& msg) {
  Heartbeat h;
  h.worker = msg.worker_id;
  h.task = msg.task;
  h.stamp = msg.stamp.toSec();
  h.threads = msg.threads;
  h.jobs_done = msg.jobs_done;
  h.batches_pending = msg.batches_pending;
  h.protocol_version = msg.protocol_version;
  h.genotype_size = msg.genotype_size;
  h.descriptor_size = msg.descriptor_size;
  h.progress_batch = msg.progress_batch;
  h.progress = msg.progress;
  h.signature = bytes(msg.signature);
  return h;
}

extract_qd::WorkerStatus to_msg(const Heartbeat& h) {
  extract_qd::WorkerStatus msg;
  msg.stamp.fromSec(h.stamp);
  msg.worker_id = h.worker;
  msg.task = h.task;
  msg.threads = h.threads;
  msg.jobs_done = h.jobs_done;
  msg.batches_pending = h.batches_pending;
  msg.protocol_version = h.protocol_version;
  msg.genotype_size = h.genotype_size;
  msg.descriptor_size = h.descriptor_size;
  msg.progress_batch = h.progress_batch;
  msg.progress = h.progress;
  msg.signature = bytes(h.signature);
  return msg;
}

FarmDecision from_msg(const extract_qd::FarmDecision& msg) {
  FarmDecision d;
  d.kind = static_cast<FarmDecision::Kind>(msg.kind);
  d.job_id = msg.job_id;
  d.reason = msg.reason;
  return d;
}

extract_qd::FarmDecision to_msg(const FarmDecision& d) {
  extract_qd::FarmDecision msg;
  msg.kind = static_cast<std::uint8_t>(d.kind);
  msg.job_id = d.job_id;
  msg.reason = d.reason;
  return msg;
}

extract_qd::Elite to_msg(const Individual& who, std::size_t cell, std::size_t depth_rank) {
  extract_qd::Elite msg;
  msg.cell = static_cast<std::uint32_t>(cell);
  msg.depth_rank = static_cast<std::uint32_t>(depth_rank);
  msg.id = who.id;
  msg.parent_id = who.parent_id;
  msg.birth_generation = who.birth_generation;
  msg.genotype = to_std(who.genotype);
  msg.fitness = who.estimates.fitness;
  msg.descriptor = to_std(who.estimates.descriptor);
  msg.descriptor_spread = who.estimates.descriptor_spread;
  msg.samples = who.samples.total_received();
  return msg;
}

extract_qd::Elite to_msg(const CorrectedElite& elite) {
  extract_qd::Elite msg;
  msg.cell = static_cast<std::uint32_t>(elite.cell);
  msg.depth_rank = 0;
  msg.id = elite.id;
  msg.genotype = to_std(elite.genotype);
  msg.fitness = elite.fitness;
  msg.descriptor = to_std(elite.descriptor);
  msg.samples = elite.samples;
  return msg;
}

extract_qd::GenerationStats to_msg(const GenerationMetrics& m) {
  extract_qd::GenerationStats msg;
  msg.generation = m.generation;
  msg.evaluations = m.evaluations;
  msg.illusory_qd_score = m.illusory_qd_score;
  msg.coverage = m.coverage;
  msg.max_fitness = m.max_fitness;
  msg.average_samples = m.average_samples;
  msg.extracted = m.extracted;
  msg.offspring = m.offspring;
  return msg;
}

YAML::Node to_yaml(const XmlRpc::XmlRpcValue& value) {
  XmlRpc::XmlRpcValue v = value;  // the accessors are non-const
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean: return YAML::Node(static_cast<bool>(v));
    case XmlRpc::XmlRpcValue::TypeInt: return YAML::Node(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble: {
      // Shortest text that reads back to the same double, so values survive the round trip.
      char buffer[40];
      const double d = static_cast<double>(v);
      for (int precision = 15; precision <= 17; ++precision) {
        std::snprintf(buffer, sizeof(buffer), "%.*g", precision, d);
        if (std::strtod(buffer, nullptr) == d) break;
      }
      return YAML::Load(buffer);
    }
    case XmlRpc::XmlRpcValue::TypeString: return YAML::Node(static_cast<std::string>(v));
    case XmlRpc::XmlRpcValue::TypeArray: {
      YAML::Node seq(YAML::NodeType::Sequence);
      for (int i = 0; i < v.size(); ++i) seq.push_back(to_yaml(v[i]));
      return seq;
    }
    case XmlRpc::XmlRpcValue::TypeStruct: {
      YAML::Node map(YAML::NodeType::Map);
      for (auto it = v.begin(); it != v.end(); ++it) map[it->first] = to_yaml(it->second);
      return map;
    }
    default:
      throw std::invalid_argument("parameter of unsupported type (dates and binary blobs are not configuration)");
  }
}

sensor_msgs::Image to_msg(const ArchiveImage& image) {
  sensor_msgs::Image msg;
  msg.height = image.height;
  msg.width = image.width;
  msg.encoding = image.encoding;
  msg.is_bigendian = 0;
  msg.step = image.step();
  msg.data = image.data;
  return msg;
}

}  // namespace eqd::ros_conversions
