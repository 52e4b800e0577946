// The ROS layer's recycled buffers: a pooled message comes back with its capacity, conversions
// into existing buffers give exactly what the allocating ones give and write in place.
#include <gtest/gtest.h>

#include <extract_qd/EvaluationRequest.h>
#include <extract_qd/EvaluationResults.h>

#include "extract_qd/ros/conversions.hpp"
#include "extract_qd/ros/message_pool.hpp"

namespace eqd {
namespace {

namespace conv = ros_conversions;

TEST(MessagePool, AReleasedMessageComesBackWithItsBuffers) {
  MessagePool<extract_qd::EvaluationResults> pool(2);
  const extract_qd::EvaluationResults* first = nullptr;
  const double* samples = nullptr;
  {
    auto m = pool.make();
    m->results.resize(3);
    m->results[1].fitness.assign(5, 1.0);
    first = m.get();
    samples = m->results[1].fitness.data();
  }
  auto again = pool.make();
  EXPECT_EQ(again.get(), first);
  ASSERT_EQ(again->results.size(), 3u);  // the deserialiser overwrites what it reads
  EXPECT_EQ(again->results[1].fitness.data(), samples);
  auto fresh = pool.make();  // the pool had one idle message: this one is new
  EXPECT_NE(fresh.get(), first);
}

struct Counted {
  static int live;
  Counted() { ++live; }
  ~Counted() { --live; }
};
int Counted::live = 0;

TEST(MessagePool, KeepsAtMostItsLimitAndFreesEverythingOnceTheLastMessageGoes) {
  std::vector<boost::shared_ptr<Counted>> out;
  {
    MessagePool<Counted> pool(1);
    for (int i = 0; i < 3; ++i) out.push_back(pool.make());
    EXPECT_EQ(Counted::live, 3);
    out.resize(1);  // two released: one kept idle, one freed
    EXPECT_EQ(Counted::live, 2);
    out.push_back(pool.make());  // the idle one
    EXPECT_EQ(Counted::live, 2);
    out.pop_back();
  }
  EXPECT_EQ(Counted::live, 2) << "the idle message lives as long as a message from its pool";
  out.clear();  // released after the pool is gone: into the shelf it holds, freed with it
  EXPECT_EQ(Counted::live, 0);
}

extract_qd::EvaluationResults results_message() {
  extract_qd::EvaluationResults msg;
  msg.run_id = "run-1";
  msg.worker_id = "/sim_1";
  msg.batch_id = 7;
  msg.compute_time = 0.25;
  msg.signature = {1, 2, 3};
  for (std::uint64_t id : {11u, 12u, 13u}) {
    extract_qd::JobResult r;
    r.job_id = id;
    r.status = id == 12 ? extract_qd::JobResult::STATUS_FAILED : extract_qd::JobResult::STATUS_OK;
    r.error = id == 12 ? "crashed" : "";
    if (id != 12) {
      r.fitness = {0.5 * static_cast<double>(id), -1.0};
      r.descriptors = {0.1, 0.2, 0.3, 0.4};
    }
    if (id == 13) {
      extract_qd::Trajectory t;
      t.steps = 2;
      t.observations = {1.0f, 2.0f, 3.0f, 4.0f};
      t.actions = {0.5f, -0.5f};
      t.rewards = {1.0f, 2.0f};
      t.terminated = true;
      r.trajectories = {t, t};
    }
    msg.results.push_back(r);
  }
  return msg;
}

void expect_same(const ResultBatch& a, const ResultBatch& b) {
  EXPECT_EQ(a.run_id, b.run_id);
  EXPECT_EQ(a.worker, b.worker);
  EXPECT_EQ(a.batch_id, b.batch_id);
  EXPECT_EQ(a.compute_time_s, b.compute_time_s);
  EXPECT_EQ(a.signature, b.signature);
  ASSERT_EQ(a.results.size(), b.results.size());
  for (std::size_t i = 0; i < a.results.size(); ++i) {
    const EvaluationResult& x = a.results[i].result;
    const EvaluationResult& y = b.results[i].result;
    EXPECT_EQ(a.results[i].status, b.results[i].status);
    EXPECT_EQ(x.job_id, y.job_id);
    EXPECT_EQ(x.ok, y.ok);
    EXPECT_EQ(x.error, y.error);
    EXPECT_EQ(x.fitness, y.fitness);
    EXPECT_EQ(x.descriptors, y.descriptors);
    ASSERT_EQ(x.trajectories.size(), y.trajectories.size());
    for (std::size_t k = 0; k < x.trajectories.size(); ++k) {
      EXPECT_EQ(x.trajectories[k].steps, y.trajectories[k].steps);
      EXPECT_EQ(x.trajectories[k].observations, y.trajectories[k].observations);
      EXPECT_EQ(x.trajectories[k].actions, y.trajectories[k].actions);
      EXPECT_EQ(x.trajectories[k].rewards, y.trajectories[k].rewards);
      EXPECT_EQ(x.trajectories[k].terminated, y.trajectories[k].terminated);
    }
  }
}

TEST(Conversions, ResultsIntoBuffersEqualTheAllocatingConversionAndWriteInPlace) {
  const extract_qd::EvaluationResults msg = results_message();
  const ResultBatch reference = conv::from_msg(msg);
  ResultBatch reused;
  reused.results.resize(3);
  for (ReceivedResult& rr : reused.results) {  // buffers as DistributedRun::result_buffers lends them
    rr.result.fitness.reserve(8);
    rr.result.descriptors.reserve(8);
    rr.result.error = "left over from an earlier result";
  }
  const double* fitness = reused.results[0].result.fitness.data();
  conv::from_msg(msg, reused);
  expect_same(reused, reference);
  EXPECT_EQ(reused.results[0].result.fitness.data(), fitness) << "the buffer was replaced, not reused";
  conv::from_msg(msg, reused);  // again into the same batch: still the same values
  expect_same(reused, reference);
}

TEST(Conversions, RequestsIntoAMessageEqualTheAllocatingConversionAndWriteInPlace) {
  RequestBatch r;
  r.run_id = "run-1";
  r.worker = "/sim_1";
  r.batch_id = 3;
  r.generation = 4;
  r.task = "arm_fitness_noise";
  r.purpose = BatchPurpose::kCopy;
  r.signature = std::string("\x01\x02", 2);
  for (std::uint64_t id : {5u, 6u}) {
    Job j;
    j.id = id;
    j.generation = 4;
    j.genotype = Vector::Constant(8, 0.25 * static_cast<double>(id));
    j.samples = 2;
    j.noise_seed = 99 + id;
    j.perturbation_sigma = 0.1;
    j.record_transitions = id == 6;
    j.noise_free = id == 5;
    r.jobs.push_back(j);
  }
  const extract_qd::EvaluationRequest reference = conv::to_msg(r);
  extract_qd::EvaluationRequest msg = conv::to_msg(r);
  const double* genotype = msg.jobs[1].genotype.data();
  r.jobs[1].genotype[3] = -1.0;
  conv::to_msg(r, msg);
  EXPECT_EQ(msg.jobs[1].genotype.data(), genotype) << "the genotype was replaced, not written in place";
  EXPECT_EQ(msg.jobs[1].genotype[3], -1.0);
  r.jobs[1].genotype[3] = reference.jobs[1].genotype[3];
  conv::to_msg(r, msg);
  EXPECT_EQ(msg, reference);
  r.jobs.pop_back();  // fewer jobs: the message shrinks with them
  conv::to_msg(r, msg);
  EXPECT_EQ(msg.jobs.size(), 1u);
  // And back: a request's jobs into existing jobs.
  Job into;
  into.genotype = Vector::Zero(8);
  const double* storage = into.genotype.data();
  conv::from_msg(reference.jobs[0], into);
  EXPECT_EQ(into.genotype.data(), storage);
  const Job fresh = conv::from_msg(reference.jobs[0]);
  EXPECT_EQ(into.genotype, fresh.genotype);
  EXPECT_EQ(into.id, fresh.id);
  EXPECT_EQ(into.noise_seed, fresh.noise_seed);
  EXPECT_EQ(into.noise_free, fresh.noise_free);
}

}  // namespace
}  // namespace eqd
