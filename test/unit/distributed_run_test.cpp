// DistributedRun without ROS: each farm policy on a simulated farm, and every disturbed run ends
// with the archive of the undisturbed in-process run, byte for byte.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdlib>

#include "farm_harness.hpp"

namespace eqd {
namespace {

using test::Behaviour;
using test::Farm;

Experiment arm(std::uint64_t generations = 12, const std::string& algorithm = "eme") {
  return compose_experiment({"arm_fitness_noise",
                             algorithm,
                             "",
                             {"run.seed=3", "run.generations=" + std::to_string(generations),
                              "algorithm.sampling_size=128", "run.output=/tmp/eqd_farm_unused"}});
}

std::string reference_archive(const Experiment& e) {
  ExtractQD a(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator evaluator(e.task, 1);
  run_in_process(e, a, evaluator);
  return test::archive_text(a.container());
}

FarmConfig farm_config(double audit = 0.0) {
  FarmConfig c;
  c.dispatch.worker_timeout_s = 1.0;
  c.dispatch.result_timeout_s = 30.0;
  c.health.deadline_ceiling_s = 30.0;
  c.health.deadline_floor_s = 1.0;
  c.audit_fraction = audit;
  return c;
}

const WorkerRecord& record(const Farm& farm, const std::string& worker) {
  const WorkerRecord* r = farm.run->health().find(worker);
  if (!r) throw std::runtime_error("no record of " + worker);
  return *r;
}

TEST(DistributedRun, AnHonestFarmGivesTheInProcessArchive) {
  const Experiment e = arm();
  Farm farm(e, farm_config());
  farm.add("/a", Behaviour::kHonest);
  farm.add("/b", Behaviour::kHonest);
  farm.add("/c", Behaviour::kHonest, 0.003);
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
  const FarmStats s = farm.run->stats(farm.now);
  EXPECT_EQ(s.rejected_results, 0u);
  EXPECT_EQ(s.late_batches, 0u);
  EXPECT_EQ(s.live_workers, 3u);
  EXPECT_EQ(s.quarantined_workers, 0u);
  // Told results' buffers are kept for the transport: the next results cost no allocation.
  std::size_t with_capacity = 0;
  for (const ReceivedResult& rr : farm.run->result_buffers(8))
    with_capacity += rr.result.fitness.empty() && rr.result.fitness.capacity() > 0;
  EXPECT_EQ(with_capacity, 8u);
}

// The ROS node answers "reachable" once the worker's own request topic has a subscriber: before,
// a batch would be lost; after a connection is lost, the worker's batches must go elsewhere.
TEST(DistributedRun, AWorkerGetsWorkOnlyWhileTheTransportCanReachIt) {
  const Experiment e = arm(150);  // about 7 simulated seconds: long enough for every phase below
  Farm farm(e, farm_config());
  farm.add("/a", Behaviour::kHonest);
  farm.add("/b", Behaviour::kHonest);
  auto reachable_b = [&farm] { return (farm.now >= 1.5 && farm.now < 3.0) || farm.now >= 5.0; };
  std::vector<std::string> asked;
  farm.run->set_reachability([&](const std::string& w) {
    asked.push_back(w);
    return w != "/b" || reachable_b();
  });
  while (farm.now < 1.45) farm.tick(0.005);
  EXPECT_EQ(farm.requests_to.count("/b"), 0u) << "a batch went to a worker that could not hear it";
  EXPECT_GT(farm.requests_to["/a"], 0u);
  EXPECT_EQ(farm.run->live_workers(farm.now), std::vector<std::string>{"/a"});
  EXPECT_TRUE(farm.logged("worker /b heartbeats but has not been reachable")) << "no warning after worker_timeout";
  EXPECT_NE(std::find(asked.begin(), asked.end(), "/b"), asked.end());
  while (farm.now < 2.9) farm.tick(0.005);
  const std::size_t while_reachable = farm.requests_to["/b"];
  EXPECT_GT(while_reachable, 0u);
  EXPECT_EQ(farm.run->live_workers(farm.now), (std::vector<std::string>{"/a", "/b"}));
  // Unreachable again (its connection dropped): out of service after worker_timeout, as if silent.
  while (farm.now < 4.5) farm.tick(0.005);
  EXPECT_EQ(farm.run->live_workers(farm.now), std::vector<std::string>{"/a"});
  const std::size_t later = farm.requests_to["/b"];
  while (farm.now < 4.9) farm.tick(0.005);
  EXPECT_EQ(farm.requests_to["/b"], later) << "batches went to an unreachable worker";
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  ASSERT_GT(farm.now, 5.5) << "the run ended before the worker could reconnect: nothing tested";
  EXPECT_GT(farm.requests_to["/b"], later) << "the reconnected worker got no work";
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
}

// The node steps at once only when step_wanted(), else every few milliseconds for the clock.
TEST(DistributedRun, AStepIsWantedWhenThereIsSomethingToSendNotWhileAnswersAreAwaited) {
  const Experiment e = arm(3);
  Farm farm(e, farm_config());
  farm.add("/a", Behaviour::kHonest, 0.01);
  farm.add("/b", Behaviour::kHonest, 0.01);
  EXPECT_TRUE(farm.run->step_wanted()) << "no round open yet";
  while (farm.requests_to.empty()) farm.tick(0.005);
  EXPECT_FALSE(farm.run->step_wanted()) << "the round is out: only answers or the clock can change anything";
  farm.run->set_dispatching_paused(true, farm.now);
  EXPECT_FALSE(farm.run->step_wanted()) << "a paused run sends nothing";
  farm.run->set_dispatching_paused(false, farm.now);
  // The tick that delivers the round's last answer closes it after its step: the next round is due.
  const std::uint64_t generation = farm.run->algorithm().generation();
  bool wanted_early = false;
  while (farm.run->algorithm().generation() == generation) {
    farm.tick(0.001);
    wanted_early = wanted_early || (farm.run->algorithm().generation() == generation && farm.run->step_wanted());
  }
  EXPECT_FALSE(wanted_early) << "a step was wanted before the round closed (nothing to send)";
  EXPECT_TRUE(farm.run->step_wanted()) << "the next round is due";
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  EXPECT_FALSE(farm.run->step_wanted());
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
}

TEST(DistributedRun, ASilentWorkerCostsAFewDeadlinesInAllNotOnePerGeneration) {
  const Experiment e = arm(150);
  Farm calm(e, farm_config());
  calm.add("/a", Behaviour::kHonest);
  calm.add("/b", Behaviour::kHonest);
  const double undisturbed = calm.run_to_end();

  Farm farm(e, farm_config());
  farm.add("/a", Behaviour::kHonest);
  farm.add("/b", Behaviour::kHonest);
  farm.add("/silent", Behaviour::kSilent);
  const double disturbed = farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
  const WorkerRecord& s = record(farm, "/silent");
  if (std::getenv("EQD_FARM_LOG"))
    for (const auto& l : farm.log) std::printf("%s\n", l.c_str());
  std::printf("undisturbed %.3f s, disturbed %.3f s\n", undisturbed, disturbed);
  EXPECT_EQ(s.state, WorkerState::kQuarantined);
  EXPECT_TRUE(farm.logged("quarantined worker /silent")) << "no warning naming the silent worker";
  EXPECT_EQ(farm.run->stats(farm.now).quarantined_workers, 1u);
  EXPECT_EQ(farm.run->stats(farm.now).live_workers, 2u);
  // 3 faults at the 1 s floor, then probes only (copies: they delay nothing). Without health
  // tracking every generation would wait for the silent worker's batches.
  EXPECT_LT(disturbed - undisturbed, 4.0 * 1.0)
      << "undisturbed " << undisturbed << " s, with the silent worker " << disturbed << " s";
  EXPECT_GT(s.probes, 0u);
}

TEST(DistributedRun, AQuarantinedWorkerReturnsWhenItAnswersAProbeWell) {
  // A simulator that hangs for 20 s, heartbeating all the while, then works again.
  const Experiment e = arm(600);
  FarmConfig c = farm_config();
  c.health.probe_interval_s = 2.0;
  Farm farm(e, c);
  farm.add("/a", Behaviour::kHonest);
  farm.add("/b", Behaviour::kHonest);
  farm.add("/hung", Behaviour::kHonest).hang_until = 20.0;
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
  const WorkerRecord& r = record(farm, "/hung");
  if (std::getenv("EQD_FARM_LOG"))
    for (const auto& l : farm.log) std::printf("%s\n", l.c_str());
  EXPECT_TRUE(farm.logged("quarantined worker /hung"));
  EXPECT_TRUE(farm.logged("worker /hung answers well again"));
  EXPECT_EQ(r.state, WorkerState::kActive);
  EXPECT_GT(r.probes, 0u);
  EXPECT_GT(r.results_accepted, 0u) << "it got no work after its return";
  EXPECT_GT(farm.now, 25.0) << "the run ended before the worker could return: the test proves nothing";
}

TEST(DistributedRun, ASlowHonestWorkerKeepsWorkingUnderAdaptiveDeadlines) {
  const Experiment e = arm(20);
  FarmConfig c = farm_config();
  c.health.deadline_floor_s = 0.05;  // tight: only the adapted deadline saves the slow worker
  Farm farm(e, c);
  farm.add("/a", Behaviour::kHonest, 0.0005);
  farm.add("/b", Behaviour::kHonest, 0.0005);
  farm.add("/slow", Behaviour::kHonest, 0.004);  // 8 times slower
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
  const WorkerRecord& s = record(farm, "/slow");
  EXPECT_EQ(s.state, WorkerState::kActive) << s.reason;
  EXPECT_LE(s.late, 2u) << "its deadline did not adapt to its speed";
  EXPECT_GT(s.results_accepted, 0u);
  EXPECT_GT(s.per_job_s, 4 * record(farm, "/a").per_job_s);
}

// With a limit on batches in flight, work goes to whoever answers: the slow worker takes a small
// share and the generations end sooner than when every worker gets its equal share at once.
TEST(DistributedRun, BatchesInFlightBalanceASlowWorker) {
  const Experiment e = arm(10);
  auto run = [&](std::uint64_t in_flight, std::uint64_t chunks) {
    FarmConfig c = farm_config();
    c.dispatch.max_batches_in_flight = in_flight;
    c.dispatch.chunks_per_worker = chunks;
    auto farm = std::make_unique<Farm>(e, c);
    farm->add("/a", Behaviour::kHonest, 0.0005);
    farm->add("/slow", Behaviour::kHonest, 0.004);  // 8 times slower
    farm->run_to_end(600.0, 0.0005);  // fine ticks: a batch answered goes out again at once, as in the node
    return farm;
  };
  const auto equal_shares = run(0, 2);
  const auto balanced = run(2, 8);
  ASSERT_TRUE(equal_shares->run->done());
  ASSERT_TRUE(balanced->run->done());
  EXPECT_EQ(test::archive_text(balanced->run->algorithm().container()), reference_archive(e));
  const std::uint64_t slow = record(*balanced, "/slow").results_accepted;
  const std::uint64_t fast = record(*balanced, "/a").results_accepted;
  EXPECT_LT(3 * slow, fast) << "the slow worker kept an equal share";
  EXPECT_LT(balanced->now, 0.6 * equal_shares->now) << "balancing did not shorten the run";
}

TEST(DistributedRun, AWorkerThatKeepsSendingMalformedResultsIsQuarantined) {
  const Experiment e = arm(100);
  Farm farm(e, farm_config());
  farm.add("/a", Behaviour::kHonest);
  farm.add("/b", Behaviour::kHonest);
  farm.add("/broken", Behaviour::kMalformed);
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
  const WorkerRecord& r = record(farm, "/broken");
  EXPECT_EQ(r.state, WorkerState::kQuarantined);
  EXPECT_GE(r.rejected, 3u);
  EXPECT_TRUE(farm.logged("quarantined worker /broken"));
  EXPECT_TRUE(farm.logged("(non_finite)"));
  EXPECT_GT(farm.run->stats(farm.now).rejected_results, 0u);
}

TEST(DistributedRun, AWorkerThatFailsWhatOthersEvaluateIsQuarantinedAndDropsNothing) {
  const Experiment e = arm(100);
  Farm farm(e, farm_config());
  farm.add("/a", Behaviour::kHonest);
  farm.add("/b", Behaviour::kHonest);
  farm.add("/failing", Behaviour::kFailing);
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  // Without the second opinion its failures would drop offspring and change the archive.
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
  const WorkerRecord& r = record(farm, "/failing");
  EXPECT_EQ(r.state, WorkerState::kQuarantined);
  EXPECT_GE(r.false_failures, 3u);
  EXPECT_TRUE(farm.logged("reported job"));
}

TEST(DistributedRun, ALiarIsCaughtByAuditsAndLeavesNoTraceInTheArchive) {
  const Experiment e = arm();
  Farm farm(e, farm_config(0.2));
  farm.add("/a", Behaviour::kHonest);
  farm.add("/b", Behaviour::kHonest);
  farm.add("/liar", Behaviour::kLiar);
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
  EXPECT_EQ(record(farm, "/liar").state, WorkerState::kBanned);
  EXPECT_TRUE(farm.logged("banned worker /liar"));
  const FarmStats s = farm.run->stats(farm.now);
  EXPECT_GE(s.audit_mismatches, 1u);
  EXPECT_GT(s.audited_jobs, 0u);
  EXPECT_EQ(s.banned_workers, 1u);
  // Audits do not count against the budget: the same evaluations as the in-process run.
  ExtractQD ref(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator ev(e.task, 1);
  run_in_process(e, ref, ev);
  EXPECT_EQ(farm.run->algorithm().evaluations(), ref.evaluations());
  EXPECT_GT(s.copy_evaluations, 0u);
}

TEST(DistributedRun, WithoutAuditsTheSameLiarChangesTheArchive) {
  // The test above can fail: here nothing checks the liar, and its fitness 0.5 enters.
  const Experiment e = arm();
  Farm farm(e, farm_config(0.0));
  farm.add("/a", Behaviour::kHonest);
  farm.add("/liar", Behaviour::kLiar);
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  EXPECT_NE(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
}

TEST(DistributedRun, ResultsCountOnlyFromTheWorkerAndBatchTheyWereSentTo) {
  const Experiment e = arm(6);
  Farm farm(e, farm_config());
  farm.add("/a", Behaviour::kHonest);
  farm.add("/b", Behaviour::kHonest);
  // Answer each of /a's batches first, as /rogue (another worker), under /a's name but for a
  // batch never sent, and for a foreign run: fitness 0.5, which would enter the archive.
  std::size_t forged = 0;
  while (!farm.run->done() && farm.now < 120) {
    const std::size_t before = farm.recorded.size();
    farm.tick(0.005);
    for (std::size_t i = before; i < farm.recorded.size(); ++i) {
      const auto& rec = farm.recorded[i];
      if (rec.kind == Farm::Recorded::kResults && rec.results.worker == "/b") {
        // /b's own answer, sent a second time (and one forged for it): its batch took one already.
        ResultBatch again = rec.results;
        for (ReceivedResult& rr : again.results) std::fill(rr.result.fitness.begin(), rr.result.fitness.end(), 0.5);
        forged += again.results.size();
        farm.run->receive(again, farm.now);
        continue;
      }
      if (rec.kind != Farm::Recorded::kRequest || rec.request.worker != "/a") continue;
      ResultBatch fake;
      fake.run_id = rec.request.run_id;
      fake.batch_id = rec.request.batch_id;
      for (const Job& j : rec.request.jobs) {
        ReceivedResult rr;
        rr.result.job_id = j.id;
        rr.result.fitness.assign(j.samples, 0.5);
        rr.result.descriptors.assign(j.samples * 2, 0.5);
        fake.results.push_back(rr);
      }
      ResultBatch other_worker = fake, unknown_batch = fake, foreign = fake;
      other_worker.worker = "/rogue";
      unknown_batch.worker = "/a";
      unknown_batch.batch_id += 1000000;
      foreign.worker = "/a";
      foreign.run_id = "run-other";
      for (ResultBatch* b : {&other_worker, &unknown_batch, &foreign}) {
        forged += b->results.size();
        farm.run->receive(*b, farm.now);
      }
    }
  }
  ASSERT_TRUE(farm.run->done());
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
  EXPECT_GT(forged, 0u);
  EXPECT_GE(farm.run->stats(farm.now).rejected_results, forged);
  EXPECT_TRUE(farm.logged("(wrong_worker)"));
  EXPECT_TRUE(farm.logged("(unknown_batch)"));
  EXPECT_TRUE(farm.logged("(foreign_run)"));
  EXPECT_TRUE(farm.logged("(batch_answered)"));
}

TEST(DistributedRun, WithAKeyUnsignedAndWronglySignedTrafficIsRefused) {
  const Experiment e = arm(6);
  const MessageKey key = MessageKey::from_secret("0123456789abcdef-shared");
  const MessageKey wrong = MessageKey::from_secret("fedcba9876543210-other");
  Farm farm(e, farm_config(), key);
  farm.add("/a", Behaviour::kHonest, 0.001, key);
  farm.add("/b", Behaviour::kHonest, 0.001, key);
  farm.add("/nokey", Behaviour::kUnsigned);
  farm.add("/wrongkey", Behaviour::kLiar, 0.001, wrong);
  std::size_t forged = 0;
  while (!farm.run->done() && farm.now < 120) {
    const std::size_t before = farm.recorded.size();
    farm.tick(0.005);
    for (std::size_t i = before; i < farm.recorded.size(); ++i) {
      const auto& rec = farm.recorded[i];
      if (rec.kind != Farm::Recorded::kRequest) continue;
      EXPECT_TRUE(key.verify(rec.request)) << "an unsigned request";
      // /a's answer, forged before /a's own: unsigned, then signed with the wrong key.
      ResultBatch fake;
      fake.run_id = rec.request.run_id;
      fake.worker = rec.request.worker;
      fake.batch_id = rec.request.batch_id;
      for (const Job& j : rec.request.jobs) {
        ReceivedResult rr;
        rr.result.job_id = j.id;
        rr.result.fitness.assign(j.samples, 0.5);
        rr.result.descriptors.assign(j.samples * 2, 0.5);
        fake.results.push_back(rr);
      }
      forged += 2 * fake.results.size();
      farm.run->receive(fake, farm.now);
      wrong.sign(fake);
      farm.run->receive(fake, farm.now);
    }
  }
  ASSERT_TRUE(farm.run->done());
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
  EXPECT_EQ(farm.requests_to.count("/nokey"), 0u) << "a worker without the key got work";
  EXPECT_EQ(farm.requests_to.count("/wrongkey"), 0u) << "a worker with another key got work";
  EXPECT_GE(farm.run->stats(farm.now).unsigned_rejected, 2u);
  EXPECT_TRUE(farm.logged("(unsigned)"));
  EXPECT_TRUE(farm.logged("(bad_signature)"));
  EXPECT_TRUE(farm.logged("ignoring worker /nokey"));
  EXPECT_GT(forged, 0u);
}

TEST(DistributedRun, AReplayOfTheTrafficTakesTheLiveDecisions) {
  // A disturbed live run (unknown statuses, malformed results, false failures, a liar under
  // audit), then its traffic fed in the same order to a replaying run: the same archive.
  const Experiment e = arm(8);
  const FarmConfig config = farm_config(0.25);
  Farm farm(e, config);
  farm.add("/a", Behaviour::kHonest);
  farm.add("/b", Behaviour::kHonest);
  farm.add("/status", Behaviour::kBadStatus);
  farm.add("/failing", Behaviour::kFailing);
  farm.add("/liar", Behaviour::kLiar);
  farm.run_to_end();
  ASSERT_TRUE(farm.run->done());
  const std::string live = test::archive_text(farm.run->algorithm().container());
  EXPECT_EQ(live, reference_archive(e));

  DistributedRun replay(e, FarmConfig::from_yaml(config.to_yaml()), {}, "run-test", DistributedRun::Mode::kReplay);
  for (auto& rec : farm.recorded) {
    if (rec.kind == Farm::Recorded::kRequest) replay.record_sent(rec.request);
    if (rec.kind == Farm::Recorded::kResults) replay.receive(rec.results, 0.0);
    if (rec.kind == Farm::Recorded::kDecision) replay.apply(rec.decision);
  }
  EXPECT_EQ(replay.algorithm().generation(), e.run.generations);
  EXPECT_EQ(test::archive_text(replay.algorithm().container()), live);
  EXPECT_EQ(replay.health().find("/liar")->state, WorkerState::kBanned);
}

TEST(DistributedRun, ASilentWorkerAndALiarInOneFarm) {
  const Experiment e = compose_experiment(
      {"arm_fitness_noise", "eme", "", {"run.seed=26", "run.generations=40", "run.output=/tmp/eqd_farm_unused"}});
  FarmConfig c = farm_config(0.05);
  c.health.deadline_floor_s = 2.0;
  Farm farm(e, c);
  farm.add("/silent", Behaviour::kSilent);
  farm.add("/liar", Behaviour::kLiar);
  farm.add("/simulator_2", Behaviour::kHonest, 0.0001);
  farm.add("/simulator_1", Behaviour::kHonest, 0.0001);
  farm.run_to_end(300);
  if (!farm.run->done() || std::getenv("EQD_FARM_LOG"))
    for (const auto& l : farm.log) std::printf("%s\n", l.c_str());
  ASSERT_TRUE(farm.run->done()) << "stalled at generation " << farm.run->algorithm().generation() << ":\n"
                                << farm.run->describe_unsettled();
  EXPECT_EQ(test::archive_text(farm.run->algorithm().container()), reference_archive(e));
  EXPECT_EQ(record(farm, "/liar").state, WorkerState::kBanned);
  EXPECT_EQ(record(farm, "/silent").state, WorkerState::kQuarantined);
}

TEST(DistributedRun, RandomFarmsAlwaysFinishWithTheHonestArchiveAndReplayToIt) {
  // Mixed farms from a seeded generator: two honest workers at least, then any of the
  // misbehaviours at random speeds; liars only with audits (nothing could catch them otherwise).
  const int scenarios = std::getenv("EQD_FARM_SCENARIOS") ? std::atoi(std::getenv("EQD_FARM_SCENARIOS")) : 24;
  const Experiment experiments[] = {arm(6), arm(4, "adapt_me"), arm(6, "deep_grid")};
  const std::string references[] = {reference_archive(experiments[0]), reference_archive(experiments[1]),
                                    reference_archive(experiments[2])};
  Rng rng(2024);
  const Behaviour bad[] = {Behaviour::kSilent, Behaviour::kMalformed, Behaviour::kFailing,
                           Behaviour::kLiar,   Behaviour::kBadStatus, Behaviour::kHonest};
  for (int scenario = 0; scenario < scenarios; ++scenario) {
    const Experiment& e = experiments[scenario % 3];
    const std::string& reference = references[scenario % 3];
    const bool audits = scenario % 2 == 0;
    FarmConfig c = farm_config(audits ? 0.3 : 0.0);
    c.health.deadline_floor_s = 0.2 + 0.1 * (scenario % 3);
    c.health.backoff_s = 0.1 * (scenario % 4);
    if ((scenario / 4) % 2 == 1) {  // work handed out as the workers answer
      c.dispatch.chunks_per_worker = 6;
      c.dispatch.max_batches_in_flight = 1 + static_cast<std::uint64_t>(scenario % 2);
    }
    Farm farm(e, c, {}, 0.001 + 0.001 * (scenario % 5));
    std::string names;
    farm.add("/h1", Behaviour::kHonest, 0.0005 * (1 + rng() % 8));
    test::FakeWorker& h2 = farm.add("/h2", Behaviour::kHonest, 0.0005 * (1 + rng() % 8));
    // Half the farms lose an honest worker for a while (a network cut, a restarted master's
    // reconnection) or some of its answers.
    if (scenario % 4 < 2) {
      h2.offline_from = 0.05 * static_cast<double>(rng() % 20);
      h2.offline_until = h2.offline_from + 0.5 + 0.1 * static_cast<double>(rng() % 30);
      h2.drop_rate = 0.02 * static_cast<double>(rng() % 5);
    }
    const int extra = 1 + static_cast<int>(rng() % 3);
    int liars = 0;
    for (int k = 0; k < extra; ++k) {
      Behaviour b = bad[rng() % 6];
      // One liar at most: two that tell the same lie outvote an honest worker (README, threat model).
      if (b == Behaviour::kLiar && (!audits || liars++ > 0)) b = Behaviour::kSilent;
      const std::string name = "/w" + std::to_string(k);
      farm.add(name, b, 0.0005 * (1 + rng() % 8));
      names += name + "=" + std::to_string(static_cast<int>(b)) + " ";
    }
    if (std::getenv("EQD_FARM_ONLY") && std::atoi(std::getenv("EQD_FARM_ONLY")) != scenario) continue;
    farm.run_to_end(300);
    ASSERT_TRUE(farm.run->done()) << "scenario " << scenario << " (" << names << ") stalled at generation "
                                  << farm.run->algorithm().generation() << ":\n"
                                  << farm.run->describe_unsettled();
    const bool same = test::archive_text(farm.run->algorithm().container()) == reference;
    EXPECT_TRUE(same) << "scenario " << scenario << " (" << e.algorithm.name << ", audits " << audits << ", in flight "
                      << c.dispatch.max_batches_in_flight << ", " << names << "): another archive";
    if (!same && std::getenv("EQD_FARM_LOG"))
      for (const auto& l : farm.log) std::printf("%s\n", l.c_str());
    DistributedRun replay(e, FarmConfig::from_yaml(c.to_yaml()), {}, "run-test", DistributedRun::Mode::kReplay);
    for (auto& rec : farm.recorded) {
      if (rec.kind == Farm::Recorded::kRequest) replay.record_sent(rec.request);
      if (rec.kind == Farm::Recorded::kResults) replay.receive(rec.results, 0.0);
      if (rec.kind == Farm::Recorded::kDecision) replay.apply(rec.decision);
    }
    EXPECT_TRUE(test::archive_text(replay.algorithm().container()) == reference) << "replay of scenario " << scenario;
  }
}

TEST(DistributedRun, BadSettingsAreRefusedWithTheirKey) {
  const Experiment e = arm(2);
  auto refused = [&](FarmConfig c, const std::string& key) {
    try {
      DistributedRun run(e, c, {}, "r");
      ADD_FAILURE() << "accepted a bad " << key;
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find(key), std::string::npos) << error.what();
    }
  };
  FarmConfig c = farm_config();
  c.audit_fraction = 1.5;
  refused(c, "audit_fraction");
  c = farm_config();
  c.health.max_faults = 0;
  refused(c, "max_faults");
  c = farm_config();
  c.health.deadline_floor_s = 0;
  refused(c, "deadline_floor");
  c = farm_config();
  c.dispatch.max_attempts = 0;
  refused(c, "max_attempts");
  EXPECT_THROW(DistributedRun(e, farm_config(), {}, ""), std::invalid_argument);
  EXPECT_THROW(MessageKey::from_file("/nonexistent/key", "~key_file"), std::invalid_argument);
}

TEST(MessageKey, WithoutAKeyNothingIsSignedAndEverythingVerifies) {
  RequestBatch r;
  r.run_id = "run";
  r.worker = "/a";
  r.batch_id = 3;
  Job j;
  j.id = 1;
  j.genotype = Vector::Constant(4, 0.25);
  j.samples = 2;
  r.jobs.push_back(j);
  r.signature = "left over";
  const MessageKey none;
  none.sign(r);
  EXPECT_TRUE(r.signature.empty());
  r.signature = "anything";
  EXPECT_TRUE(none.verify(r));

  const MessageKey key = MessageKey::from_secret("0123456789abcdef-shared");
  key.sign(r);
  EXPECT_EQ(r.signature.size(), 32u);
  EXPECT_TRUE(key.verify(r));
  r.jobs[0].genotype[2] = 0.5;  // tampered after signing
  EXPECT_FALSE(key.verify(r));
}

}  // namespace
}  // namespace eqd
