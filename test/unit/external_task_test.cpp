// External tasks (task.kind: external) and the protocol checks, deadlines, progress reports and
// pause of DistributedRun, on a simulated farm whose workers evaluate the C++ arm: the external
// `numpy_arm` declares the arm's shapes, so its archive must be the arm's, byte for byte.
#include <gtest/gtest.h>

#include "extract_qd/tasks/arm.hpp"
#include "extract_qd/tasks/external.hpp"
#include "farm_harness.hpp"

namespace eqd {
namespace {

using test::Behaviour;
using test::Farm;

std::vector<std::string> overrides(std::uint64_t generations) {
  return {"run.seed=3", "run.generations=" + std::to_string(generations), "algorithm.sampling_size=128",
          "run.output=/tmp/eqd_external_unused"};
}

Experiment external_arm(std::uint64_t generations, std::vector<std::string> extra = {}) {
  std::vector<std::string> o = overrides(generations);
  o.insert(o.end(), extra.begin(), extra.end());
  return compose_experiment({"numpy_arm", "eme", "", o});
}

Experiment cpp_arm(std::uint64_t generations) {
  return compose_experiment({"arm_fitness_noise", "eme", "", overrides(generations)});
}

struct Reference {
  std::string archive;
  CorrectedArchive corrected;
};

Reference in_process(const Experiment& e) {
  ExtractQD a(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator evaluator(e.task, 1);
  RunOutput out = run_in_process(e, a, evaluator);
  return {test::archive_text(a.container()), out.corrected};
}

FarmConfig farm_config() {
  FarmConfig c;
  c.dispatch.worker_timeout_s = 1.0;
  c.dispatch.result_timeout_s = 30.0;
  c.health.deadline_ceiling_s = 30.0;
  c.health.deadline_floor_s = 1.0;
  return c;
}

// A fake evaluator of the external arm: the C++ arm's samples, its ground truth for noise-free jobs.
void serve_arm(test::FakeWorker& w, std::shared_ptr<ArmTask> arm) {
  std::shared_ptr<TaskWorker> worker = arm->make_worker();
  w.answer_with = [arm, worker](const Job& job) {
    if (!job.noise_free) return worker->evaluate(job);
    EvaluationResult r;
    r.job_id = job.id;
    double f = 0.0;
    Vector d;
    arm->ground_truth(job.genotype, f, d);
    r.fitness = {f};
    r.descriptors.assign(d.data(), d.data() + d.size());
    return r;
  };
}

std::shared_ptr<ArmTask> arm_task() { return std::make_shared<ArmTask>(ArmConfig::defaults_for("arm_fitness_noise")); }

YAML::Node section(const std::string& text) { return YAML::Load(text); }

const char* kValid =
    "{name: rig, kind: external, genotype_size: 3, genotype_lower: [-1, -2, -3], genotype_upper: 1,"
    " descriptor_size: 2, descriptor_lower: 0, descriptor_upper: [1, 2], cells_per_dimension: [4, 8],"
    " fitness_offset: 2.5, evaluation_deadline: 90, evaluator: {anything: [1, 2]}}";

TEST(ExternalTask, IsDeclaredEntirelyInYaml) {
  const std::unique_ptr<Task> t = make_task(section(kValid));
  const TaskSpec& s = t->spec();
  EXPECT_EQ(s.name, "rig");
  EXPECT_TRUE(t->external());
  EXPECT_FALSE(t->has_ground_truth()) << "no ground truth computed in process";
  EXPECT_FALSE(t->evaluators_have_ground_truth());
  EXPECT_DOUBLE_EQ(t->evaluation_deadline(), 90.0);
  EXPECT_EQ(s.genotype.lower, (Vector(3) << -1, -2, -3).finished());
  EXPECT_EQ(s.genotype.upper, Vector::Ones(3));
  EXPECT_EQ(s.initial_genotype.lower, s.genotype.lower);
  EXPECT_EQ(s.descriptor.upper, (Vector(2) << 1, 2).finished());
  EXPECT_EQ(s.cells_per_dimension, (std::vector<int>{4, 8}));
  EXPECT_DOUBLE_EQ(s.fitness_offset, 2.5);
  try {
    t->make_worker();
    FAIL() << "an external task made an in-process worker";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("task 'rig' is external"), std::string::npos) << e.what();
  }
}

TEST(ExternalTask, BadDeclarationsAreRefusedNamingTheFullKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{name: rig, kind: external, descriptor_size: 2, cells_per_dimension: 4, genotype_lower: 0, genotype_upper: 1,"
       " descriptor_lower: 0, descriptor_upper: 1}",
       "task.genotype_size"},
      {"{name: rig, kind: external, genotype_size: 3, genotype_lower: [0, 0], genotype_upper: 1, descriptor_size: 1,"
       " descriptor_lower: 0, descriptor_upper: 1, cells_per_dimension: 4}",
       "task.genotype_lower"},
      {"{name: rig, kind: external, genotype_size: 1, genotype_lower: 0, genotype_upper: 1, descriptor_size: 2,"
       " descriptor_lower: 0, descriptor_upper: [1, 0], cells_per_dimension: 4}",
       "task.descriptor_upper"},
      {"{name: rig, kind: external, genotype_size: 1, genotype_lower: 0, genotype_upper: 1, descriptor_size: 2,"
       " descriptor_lower: 0, descriptor_upper: 1, cells_per_dimension: [4, 4, 4]}",
       "task.cells_per_dimension"},
      {"{name: rig, kind: external, genotype_size: 1, genotype_lower: 0, genotype_upper: 1, descriptor_size: 1,"
       " descriptor_lower: 0, descriptor_upper: 1, cells_per_dimension: 4, dofs: 8}",
       "task.dofs"},
      {"{name: rig, kind: external, genotype_size: 1, genotype_lower: 0, genotype_upper: 1, descriptor_size: 1,"
       " descriptor_lower: 0, descriptor_upper: 1, cells_per_dimension: 4, evaluation_deadline: -1}",
       "task.evaluation_deadline"},
      {"{name: rig, kind: internal}", "task.kind"},
  };
  for (const auto& [text, key] : cases) {
    try {
      make_task(section(text));
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + key), std::string::npos) << key << " not named in: " << e.what();
    }
  }
}

TEST(ExternalTask, TheInProcessRunnerRefusesIt) {
  const Experiment e = external_arm(2);
  EXPECT_THROW(Evaluator(e.task, 1), std::invalid_argument);
  const std::string why = external_task_refusal("numpy_arm", "eqd_run");
  EXPECT_NE(why.find("eqd_run has no evaluator"), std::string::npos) << why;
}

TEST(ExternalTask, ServedByOutsideEvaluatorsItGivesTheArchiveOfTheTaskTheyImplement) {
  const Reference reference = in_process(cpp_arm(10));
  for (int workers : {1, 2}) {
    const Experiment e = external_arm(10);
    Farm farm(e, farm_config());
    for (int i = 0; i < workers; ++i) serve_arm(farm.add("/eval_" + std::to_string(i), Behaviour::kHonest), arm_task());
    farm.run_to_end();
    ASSERT_TRUE(farm.run->done()) << workers << " workers";
    EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference.archive) << workers << " workers";
    // Ground truth through the evaluators (noise-free jobs): the arm's own corrected archive.
    EXPECT_EQ(farm.run->final_correction().qd_score, reference.corrected.qd_score);
    EXPECT_EQ(farm.run->final_correction().elites.size(), reference.corrected.elites.size());
  }
}

TEST(ExternalTask, WithoutGroundTruthTheCorrectionTakesRReevaluationsThroughTheEvaluators) {
  const Experiment e = external_arm(6, {"task.has_ground_truth=false", "run.reevaluations=5"});
  Farm farm(e, farm_config());
  serve_arm(farm.add("/eval", Behaviour::kHonest), arm_task());
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  // The same correction as the C++ arm's re-evaluated one: R samples each, median.
  const Experiment cpp = compose_experiment({"arm_fitness_noise", "eme", "", overrides(6)});
  ExtractQD a(cpp.algorithm, cpp.task->spec(), cpp.run.seed);
  Evaluator evaluator(cpp.task, 1);
  run_in_process(cpp, a, evaluator);
  const auto results = evaluator.evaluate(corrected_archive_jobs(a.container(), 5, cpp.run.seed));
  const CorrectedArchive expected = correct_archive(a.container(), *cpp.task, &results);
  EXPECT_EQ(farm.run->final_correction().qd_score, expected.qd_score);
  const CorrectedArchive truth = correct_archive(a.container(), *cpp.task, nullptr);
  EXPECT_NE(expected.qd_score, truth.qd_score) << "re-evaluations equal to the ground truth: no samples drawn?";
}

TEST(ExternalTask, WorkersSpeakingAnotherProtocolTaskOrShapeAreRefusedSayingWhy) {
  const Experiment e = external_arm(2);
  DistributedRun run(e, farm_config(), {}, "run-x");
  struct Case {
    std::uint32_t version, genes, dims;
    std::string task, expected;
  };
  const std::vector<Case> cases = {
      {7, 8, 2, "numpy_arm", "it speaks protocol version 7, this optimiser speaks version 2"},
      // A worker of protocol 1 listens on the shared topic only: refused, not left waiting.
      {1, 8, 2, "numpy_arm", "it speaks protocol version 1, this optimiser speaks version 2"},
      {0, 8, 2, "numpy_arm", "protocol version 0 (none announced)"},
      {kProtocolVersion, 8, 2, "arm_fitness_noise", "it serves task 'arm_fitness_noise', this run needs 'numpy_arm'"},
      {kProtocolVersion, 9, 2, "numpy_arm", "it announces genotype_size 9, task 'numpy_arm' has 8 genes"},
      {kProtocolVersion, 8, 3, "numpy_arm", "it announces descriptor_size 3"},
  };
  double now = 0.0;
  for (const Case& c : cases) {
    Heartbeat hb;
    hb.worker = "/w";
    hb.task = c.task;
    hb.protocol_version = c.version;
    hb.genotype_size = c.genes;
    hb.descriptor_size = c.dims;
    run.heartbeat(hb, now += 11.0);  // past the 10 s throttle
    const std::vector<WorkerRefusal> refusals = run.take_refusals();
    ASSERT_EQ(refusals.size(), 1u) << c.expected;
    EXPECT_EQ(refusals[0].worker, "/w");
    EXPECT_NE(refusals[0].reason.find(c.expected), std::string::npos) << refusals[0].reason;
    EXPECT_TRUE(run.eligible_workers(now).empty()) << "a refused worker would get work: " << c.expected;
  }
  Heartbeat again;  // the same refusal within 10 s is not repeated
  again.worker = "/w";
  run.heartbeat(again, now + 1.0);
  run.heartbeat(again, now + 2.0);
  EXPECT_EQ(run.take_refusals().size(), 1u);
  Heartbeat good;
  good.worker = "/ok";
  good.task = "numpy_arm";
  good.protocol_version = kProtocolVersion;
  good.genotype_size = 8;
  good.descriptor_size = 2;
  run.heartbeat(good, now);
  EXPECT_TRUE(run.take_refusals().empty());
  EXPECT_EQ(run.eligible_workers(now), std::vector<std::string>{"/ok"});
}

// A worker 40 times slower than the 0.5 s result_timeout allows for a batch, health off.
FarmConfig tight_deadlines() {
  FarmConfig c = farm_config();
  c.health.enabled = false;
  c.dispatch.result_timeout_s = 0.5;
  c.health.deadline_floor_s = 0.5;
  c.health.deadline_ceiling_s = 0.5;
  return c;
}

TEST(ExternalTask, APerSampleDeadlineKeepsSlowEvaluationsFromBeingResent) {
  const double per_job = 0.02;  // a batch of ~64 jobs takes ~1.3 s, beyond result_timeout
  {
    const Experiment e = external_arm(3);
    Farm farm(e, tight_deadlines());
    serve_arm(farm.add("/slow", Behaviour::kHonest, per_job), arm_task());
    serve_arm(farm.add("/slow2", Behaviour::kHonest, per_job), arm_task());
    farm.run_to_end(120.0);
    EXPECT_GT(farm.run->stats(farm.now).late_batches, 0u) << "the test's batches fit the timeout anyway";
  }
  // Samples of 2 (EME's offspring) or 1: 0.05 s per sample covers every batch.
  const Experiment e = external_arm(3, {"task.evaluation_deadline=0.05"});
  Farm farm(e, tight_deadlines());
  serve_arm(farm.add("/slow", Behaviour::kHonest, per_job), arm_task());
  serve_arm(farm.add("/slow2", Behaviour::kHonest, per_job), arm_task());
  farm.run_to_end(120.0);
  ASSERT_TRUE(farm.run->done());
  EXPECT_EQ(farm.run->stats(farm.now).late_batches, 0u);
  EXPECT_EQ(farm.run->stats(farm.now).resent_jobs, 0u);
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), in_process(cpp_arm(3)).archive);
}

TEST(ExternalTask, ProgressReportsKeepASlowBatchFromBeingResent) {
  for (bool progress : {false, true}) {
    const Experiment e = external_arm(3);
    Farm farm(e, tight_deadlines());
    for (const char* name : {"/slow", "/slow2"}) {
      test::FakeWorker& w = farm.add(name, Behaviour::kHonest, 0.05);  // a batch takes ~0.8 s
      serve_arm(w, arm_task());
      w.reports_progress = progress;
    }
    farm.run_to_end(120.0);
    if (progress) {
      ASSERT_TRUE(farm.run->done());
      EXPECT_EQ(farm.run->stats(farm.now).late_batches, 0u);
      EXPECT_EQ(farm.run->stats(farm.now).resent_jobs, 0u);
      EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), in_process(cpp_arm(3)).archive);
    } else {
      EXPECT_GT(farm.run->stats(farm.now).late_batches, 0u) << "the batches fit the timeout without progress";
    }
  }
}

TEST(DistributedRunPause, APausedRunSendsNothingTakesAnswersAndEndsWithTheUnpausedArchive) {
  const Experiment e = cpp_arm(12);
  Farm farm(e, farm_config());
  farm.add("/a", Behaviour::kHonest, 0.002);
  farm.add("/b", Behaviour::kHonest, 0.002);
  while (farm.run->algorithm().generation() < 4) farm.tick(0.005);
  farm.run->set_dispatching_paused(true, farm.now);
  EXPECT_TRUE(farm.run->dispatching_paused());
  const std::size_t sent = farm.recorded.size();
  const std::uint64_t generation = farm.run->algorithm().generation();
  for (int i = 0; i < 2000; ++i) farm.tick(0.005);  // 10 s paused, longer than any deadline
  std::size_t requests = 0;
  for (std::size_t i = sent; i < farm.recorded.size(); ++i)
    requests += farm.recorded[i].kind == Farm::Recorded::kRequest;
  EXPECT_EQ(requests, 0u) << "requests were sent while paused";
  EXPECT_LE(farm.run->algorithm().generation(), generation + 1) << "at most the round out closes";
  farm.run->set_dispatching_paused(false, farm.now);
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), in_process(e).archive);
  const FarmStats s = farm.run->stats(farm.now);
  EXPECT_EQ(s.late_batches, 0u) << "the pause counted against deadlines";
  EXPECT_EQ(s.resent_jobs, 0u);
  EXPECT_EQ(s.rejected_results, 0u);
}

}  // namespace
}  // namespace eqd
