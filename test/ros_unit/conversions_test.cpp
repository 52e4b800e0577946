// The msg <-> core conversion layer, and rosparam trees read through the same YAML validation.
#include <gtest/gtest.h>

#include <cmath>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/ros/conversions.hpp"
#include "extract_qd/runner/experiment.hpp"

namespace eqd {
namespace {

namespace conv = ros_conversions;

TEST(Conversions, JobsAndResultsRoundTripExactly) {
  Job job;
  job.id = 1ULL << 40;
  job.generation = 7;
  job.genotype = Vector::LinSpaced(8, 0.1, 0.8);
  job.genotype[3] = 0.1 + 0.2;  // not exactly representable in decimal: must survive bit for bit
  job.samples = 32;
  job.noise_seed = 0xFEDCBA9876543210ULL;
  const Job back = conv::from_msg(conv::to_msg(job));
  EXPECT_EQ(back.id, job.id);
  EXPECT_EQ(back.generation, job.generation);
  EXPECT_EQ(back.genotype, job.genotype);
  EXPECT_EQ(back.samples, job.samples);
  EXPECT_EQ(back.noise_seed, job.noise_seed);

  EvaluationResult r;
  r.job_id = 5;
  r.fitness = {-0.25, std::nextafter(-0.25, 0.0)};
  r.descriptors = {0.1, 0.2, 0.3, 0.4};
  const EvaluationResult rb = conv::from_msg(conv::to_msg(r));
  EXPECT_TRUE(rb.ok);
  EXPECT_EQ(rb.fitness, r.fitness);
  EXPECT_EQ(rb.descriptors, r.descriptors);

  r.ok = false;
  r.error = "rollout diverged";
  const extract_qd::JobResult failed = conv::to_msg(r);
  EXPECT_EQ(failed.status, extract_qd::JobResult::STATUS_FAILED);
  EXPECT_FALSE(conv::from_msg(failed).ok);
  EXPECT_EQ(conv::from_msg(failed).error, "rollout diverged");

  extract_qd::JobResult odd = conv::to_msg(rb);
  odd.status = 42;  // neither OK nor FAILED: treated as a failure with a reason
  const EvaluationResult weird = conv::from_msg(odd);
  EXPECT_FALSE(weird.ok);
  EXPECT_NE(weird.error.find("42"), std::string::npos);
}

XmlRpc::XmlRpcValue param_tree() {
  XmlRpc::XmlRpcValue algorithm;
  algorithm["name"] = std::string("eme");
  algorithm["depth"] = 4;
  algorithm["samples"] = 2;
  XmlRpc::XmlRpcValue variation;
  variation["type"] = std::string("iso_line_dd");
  variation["sigma_iso"] = 0.005;
  variation["sigma_line"] = 0.1 + 0.2;
  algorithm["variation"] = variation;
  XmlRpc::XmlRpcValue extraction;
  extraction["type"] = std::string("random_exponential");
  extraction["proportion"] = 0.25;
  algorithm["extraction"] = extraction;
  return algorithm;
}

TEST(Conversions, TransitionsTravelAsFloat32AndComeBackExactly) {
  Job job;
  job.id = 3;
  job.genotype = Vector::Zero(4);
  job.record_transitions = true;
  EXPECT_TRUE(conv::from_msg(conv::to_msg(job)).record_transitions);
  job.record_transitions = false;
  EXPECT_FALSE(conv::from_msg(conv::to_msg(job)).record_transitions);
  job.noise_free = true;
  EXPECT_TRUE(conv::from_msg(conv::to_msg(job)).noise_free);

  EvaluationResult r;
  r.job_id = 3;
  r.fitness = {1.5, 2.5};
  r.descriptors = {0.1, 0.2, 0.3, 0.4};
  for (std::uint32_t s = 0; s < 2; ++s) {
    Trajectory t;
    t.steps = 2 + s;
    for (std::uint32_t k = 0; k < (t.steps + 1) * 3; ++k) t.observations.push_back(0.1f * static_cast<float>(k + s));
    for (std::uint32_t k = 0; k < t.steps * 2; ++k) t.actions.push_back(-0.5f + 0.01f * static_cast<float>(k));
    for (std::uint32_t k = 0; k < t.steps; ++k) t.rewards.push_back(std::nextafter(1.0f, 2.0f) * static_cast<float>(k));
    t.terminated = s == 1;
    r.trajectories.push_back(t);
  }
  const extract_qd::JobResult msg = conv::to_msg(r);
  ASSERT_EQ(msg.trajectories.size(), 2u);
  EXPECT_EQ(msg.trajectories[1].observations.size(), 12u);
  const EvaluationResult back = conv::from_msg(msg);
  ASSERT_EQ(back.trajectories.size(), 2u);
  for (std::size_t s = 0; s < 2; ++s) {
    EXPECT_EQ(back.trajectories[s].steps, r.trajectories[s].steps);
    EXPECT_EQ(back.trajectories[s].observations, r.trajectories[s].observations);
    EXPECT_EQ(back.trajectories[s].actions, r.trajectories[s].actions);
    EXPECT_EQ(back.trajectories[s].rewards, r.trajectories[s].rewards);
    EXPECT_EQ(back.trajectories[s].terminated, r.trajectories[s].terminated);
  }
  // The moving overloads hand the buffers over instead of copying them.
  EvaluationResult moved = r;
  const float* data = moved.trajectories[0].observations.data();
  extract_qd::JobResult moved_msg = conv::to_msg(std::move(moved));
  EXPECT_EQ(moved_msg.trajectories[0].observations.data(), data);
  const EvaluationResult moved_back = conv::from_msg(std::move(moved_msg));
  EXPECT_EQ(moved_back.trajectories[0].observations.data(), data);
}

TEST(Conversions, RosparamTreesParseLikeTheYamlFiles) {
  const YAML::Node algorithm = conv::to_yaml(param_tree());
  const AlgorithmConfig c = algorithm_config_from_yaml(algorithm);
  EXPECT_EQ(c.name, "eme");
  EXPECT_EQ(c.depth, 4u);
  EXPECT_EQ(c.samples, 2u);
  EXPECT_EQ(c.variation.sigma_iso, 0.005);
  EXPECT_EQ(c.variation.sigma_line, 0.1 + 0.2);  // exact double through the text round trip
  EXPECT_EQ(c.extraction.type, "random_exponential");

  XmlRpc::XmlRpcValue bad = param_tree();
  bad["depht"] = 3;
  try {
    algorithm_config_from_yaml(conv::to_yaml(bad));
    FAIL() << "a misspelt key was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("algorithm.depht"), std::string::npos);
  }

  XmlRpc::XmlRpcValue list;
  list[0] = 16;
  list[1] = true;
  const YAML::Node seq = conv::to_yaml(list);
  ASSERT_TRUE(seq.IsSequence());
  EXPECT_EQ(seq[0].as<int>(), 16);
  EXPECT_TRUE(seq[1].as<bool>());
}

TEST(Conversions, ElitesCarryTheArchiveState) {
  Individual who(9, Vector::Constant(3, 0.5), 2, 10, 4, 2);
  const double d[2] = {0.25, 0.75};
  who.samples.add(-0.5, d);
  who.samples.add(-0.3, d);
  who.recompute_estimates(FitnessEstimator::kMedian);
  const extract_qd::Elite e = conv::to_msg(who, 17, 3);
  EXPECT_EQ(e.cell, 17u);
  EXPECT_EQ(e.depth_rank, 3u);
  EXPECT_EQ(e.id, 9u);
  EXPECT_EQ(e.parent_id, 4u);
  EXPECT_EQ(e.birth_generation, 2u);
  EXPECT_DOUBLE_EQ(e.fitness, -0.4);
  EXPECT_EQ(e.descriptor, (std::vector<double>{0.25, 0.75}));
  EXPECT_EQ(e.samples, 2u);
  EXPECT_EQ(e.genotype.size(), 3u);
}

TEST(Conversions, TagsSurviveTheTripThroughMessages) {
  // The optimiser checks tags on what it reads back from the wire: every field must survive the
  // conversion bit for bit (a result's status and error text as sent, the heartbeat's stamp).
  const MessageKey key = MessageKey::from_secret("conversion-test-key-0123");
  RequestBatch request;
  request.run_id = "run-1";
  request.worker = "/simulator_1";
  request.batch_id = 7;
  request.generation = 3;
  request.task = "arm_fitness_noise";
  request.purpose = BatchPurpose::kCopy;
  Job job;
  job.id = 12;
  job.genotype = Vector::Constant(8, 0.1 + 1e-17);
  job.samples = 2;
  job.noise_seed = 0xFFFFFFFFFFFFFFFFULL;
  job.perturbation_sigma = 0.02;
  request.jobs.push_back(job);
  key.sign(request);
  const RequestBatch back = conv::from_msg(conv::to_msg(request));
  EXPECT_TRUE(key.verify(back));
  EXPECT_EQ(back.purpose, BatchPurpose::kCopy);

  ResultBatch results;
  results.run_id = "run-1";
  results.worker = "/simulator_1";
  results.batch_id = 7;
  results.compute_time_s = 0.1234567;
  ReceivedResult ok;
  ok.result.job_id = 12;
  ok.result.fitness = {-0.25, -1e-300};
  ok.result.descriptors = {0.5, 0.25, 0.125, 1.0};
  ReceivedResult odd;
  odd.status = 7;  // malformed, but the tag still covers it as sent
  odd.result.job_id = 13;
  odd.result.ok = false;
  odd.result.error = "anything";
  results.results = {ok, odd};
  key.sign(results);
  ResultBatch read = conv::from_msg(conv::to_msg(ResultBatch(results)));
  EXPECT_TRUE(key.verify(read));
  EXPECT_EQ(read.results[1].status, 7);
  EXPECT_EQ(read.results[1].result.error, "anything");
  read.results[0].result.fitness[0] = -0.26;
  EXPECT_FALSE(key.verify(read)) << "a changed sample kept its tag";

  extract_qd::WorkerStatus status;
  status.stamp = ros::Time(1700000000, 123456789);
  status.worker_id = "/simulator_1";
  status.task = "arm_fitness_noise";
  status.threads = 4;
  status.protocol_version = kProtocolVersion;
  status.genotype_size = 8;
  status.descriptor_size = 2;
  status.progress_batch = 17;
  status.progress = 3;
  const Heartbeat beat = conv::from_msg(status);
  EXPECT_EQ(beat.protocol_version, kProtocolVersion);
  EXPECT_EQ(beat.genotype_size, 8u);
  EXPECT_EQ(beat.descriptor_size, 2u);
  EXPECT_EQ(beat.progress_batch, 17u);
  EXPECT_EQ(beat.progress, 3u);
  EXPECT_EQ(conv::to_msg(beat).progress, 3u);
  const std::string tag = key.tag(canonical_bytes(conv::from_msg(status)));
  status.signature.assign(tag.begin(), tag.end());
  EXPECT_TRUE(key.verify(conv::from_msg(status)));
  status.progress = 4;
  EXPECT_FALSE(key.verify(conv::from_msg(status))) << "the progress counter is not covered by the tag";
  status.progress = 3;
  EXPECT_FALSE(MessageKey::from_secret("another-key-0123456789").verify(conv::from_msg(status)));
}

}  // namespace
}  // namespace eqd
