// Dispatcher: chunking over live workers, deadlines, dead workers, attempts.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <numeric>

#include "extract_qd/core/dispatcher.hpp"

namespace eqd {
namespace {

std::vector<std::uint64_t> ids(std::uint64_t from, std::uint64_t to) {
  std::vector<std::uint64_t> v(to - from + 1);
  std::iota(v.begin(), v.end(), from);
  return v;
}

DispatchConfig config(double worker_timeout = 3.0, double result_timeout = 10.0, std::uint64_t chunks = 2,
                      std::uint64_t attempts = 3) {
  DispatchConfig c;
  c.worker_timeout_s = worker_timeout;
  c.result_timeout_s = result_timeout;
  c.chunks_per_worker = chunks;
  c.max_attempts = attempts;
  return c;
}

TEST(Dispatcher, SplitsJobsEvenlyOverLiveWorkers) {
  Dispatcher d(config());
  d.heartbeat("/a", 0.0);
  d.heartbeat("/b", 0.0);
  d.submit(ids(1, 10));
  const auto out = d.poll(0.5);
  ASSERT_EQ(out.size(), 4u);  // 2 workers x 2 chunks
  std::vector<std::uint64_t> all;
  std::size_t to_a = 0;
  for (const auto& a : out) {
    all.insert(all.end(), a.job_ids.begin(), a.job_ids.end());
    to_a += a.worker == "/a" ? a.job_ids.size() : 0;
    EXPECT_LE(a.job_ids.size(), 3u);
  }
  EXPECT_EQ(all, ids(1, 10));  // every job exactly once, in id order
  EXPECT_GE(to_a, 4u);
  EXPECT_LE(to_a, 6u);
  EXPECT_TRUE(d.poll(1.0).empty());  // nothing new to send
}

TEST(Dispatcher, WaitsForAWorker) {
  Dispatcher d(config());
  d.submit(ids(1, 4));
  EXPECT_TRUE(d.poll(0.0).empty());
  d.heartbeat("/a", 1.0);
  const auto out = d.poll(1.0);
  ASSERT_FALSE(out.empty());
  EXPECT_EQ(out[0].worker, "/a");
}

TEST(Dispatcher, TimeTheOptimiserSpentComputingCountsAgainstNobody) {
  Dispatcher d(config(3.0, 10.0, 1, 5));
  d.heartbeat("/a", 0.0);
  d.heartbeat("/b", 0.0);
  d.submit(ids(1, 4));
  const auto sent = d.poll(0.0);
  ASSERT_EQ(sent.size(), 2u);
  // 8 s of policy-gradient work at t = 0..8: without the pause both workers would be dead and
  // both batches late at t = 9; with it they are neither (3 s and 10 s are measured from t = 8).
  d.pause(8.0);
  EXPECT_EQ(d.live_workers(9.0).size(), 2u);
  EXPECT_TRUE(d.poll(9.0).empty());
  EXPECT_EQ(d.resent_jobs(), 0u);
  EXPECT_TRUE(d.live_workers(11.5).empty());  // silent 3.5 s after the pause: dead
  // The deadlines moved too: with both workers heard again, nothing is late at 17.5 (it would
  // be from t = 10 without the pause); at 18.5, 10 s after the pause, both batches are.
  d.heartbeat("/a", 17.5);
  d.heartbeat("/b", 17.5);
  EXPECT_TRUE(d.poll(17.5).empty());
  EXPECT_EQ(d.resent_jobs(), 0u);
  EXPECT_EQ(d.poll(18.5).size(), 2u);
  EXPECT_EQ(d.resent_jobs(), 4u);
  d.pause(0.0);
  d.pause(-1.0);  // ignored
}

TEST(Dispatcher, ResendsOnlyUnansweredJobsOfALateBatchToAnotherWorker) {
  Dispatcher d(config(100.0, 10.0, 1, 5));
  d.heartbeat("/a", 0.0);
  d.heartbeat("/b", 0.0);
  d.submit(ids(1, 4));
  const auto first = d.poll(0.0);
  ASSERT_EQ(first.size(), 2u);
  const Assignment late = first[0];
  for (const auto& a : first) {
    if (&a == &first[0]) {
      d.completed(a.job_ids[0]);  // one answer of the late batch arrived
    } else {
      for (auto id : a.job_ids) d.completed(id);
    }
  }
  EXPECT_TRUE(d.poll(9.9).empty());  // before the deadline: nothing
  const auto again = d.poll(10.0);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_NE(again[0].worker, late.worker);
  EXPECT_EQ(again[0].job_ids, std::vector<std::uint64_t>(late.job_ids.begin() + 1, late.job_ids.end()));
  EXPECT_EQ(d.resent_jobs(), late.job_ids.size() - 1);
  EXPECT_GT(again[0].batch_id, first[1].batch_id);
}

TEST(Dispatcher, ADeadWorkersBatchesGoToTheSurvivorAtOnce) {
  Dispatcher d(config(3.0, 1000.0, 1, 5));
  d.heartbeat("/a", 0.0);
  d.heartbeat("/b", 0.0);
  d.submit(ids(1, 6));
  const auto first = d.poll(0.0);
  ASSERT_EQ(first.size(), 2u);
  // /b keeps beating, /a goes silent.
  d.heartbeat("/b", 2.0);
  d.heartbeat("/b", 4.0);
  const auto again = d.poll(4.0);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].worker, "/b");
  const auto& lost = first[0].worker == "/a" ? first[0] : first[1];
  EXPECT_EQ(again[0].job_ids, lost.job_ids);
  EXPECT_EQ(d.live_workers(4.0), std::vector<std::string>{"/b"});
}

TEST(Dispatcher, GivesUpOnAJobAfterMaxAttempts) {
  Dispatcher d(config(100.0, 1.0, 1, 2));
  d.heartbeat("/a", 0.0);
  d.submit({7});
  EXPECT_EQ(d.poll(0.0).size(), 1u);  // attempt 1
  EXPECT_EQ(d.poll(1.0).size(), 1u);  // attempt 2
  EXPECT_TRUE(d.poll(2.0).empty());   // no third send
  EXPECT_EQ(d.take_exhausted(), std::vector<std::uint64_t>{7});
  EXPECT_TRUE(d.take_exhausted().empty());
  EXPECT_FALSE(d.outstanding(7));
}

// With max_batches_in_flight, a worker holds at most that many work batches; whoever answers
// first takes the next (smaller) one, so a fast worker ends up with more of the jobs.
TEST(Dispatcher, BatchesInFlightGoToWhoeverAnswersFirst) {
  DispatchConfig c = config(3.0, 10.0, /*chunks=*/4);
  c.max_batches_in_flight = 1;
  Dispatcher d(c);
  d.heartbeat("/fast", 0.0);
  d.heartbeat("/slow", 0.0);
  d.submit(ids(1, 40));
  auto out = d.poll(0.1);
  ASSERT_EQ(out.size(), 2u);  // one each: 40 jobs over 2 x 4 chunks, 5 per batch
  for (const auto& a : out) EXPECT_EQ(a.job_ids.size(), 5u);
  EXPECT_EQ(d.queued(), 30u);
  EXPECT_TRUE(d.poll(0.2).empty());  // nobody has room
  std::map<std::string, std::size_t> jobs;
  std::set<std::uint64_t> sent;  // /fast's open jobs
  std::uint64_t slow_batch = 0;
  for (const auto& a : out) {
    jobs[a.worker] += a.job_ids.size();
    if (a.worker == "/fast") sent.insert(a.job_ids.begin(), a.job_ids.end());
    if (a.worker == "/slow") slow_batch = a.batch_id;
  }
  std::uint64_t fast_batch = out[0].worker == "/fast" ? out[0].batch_id : out[1].batch_id;
  std::vector<std::size_t> sizes;
  double now = 0.2;
  while (d.queued() > 0) {  // /fast answers each batch at once, /slow never does
    for (std::uint64_t id : sent) d.completed(id);
    d.answered(fast_batch);
    now += 0.01;
    d.heartbeat("/fast", now);
    d.heartbeat("/slow", now);
    out = d.poll(now);
    ASSERT_EQ(out.size(), 1u);
    EXPECT_EQ(out[0].worker, "/fast");
    fast_batch = out[0].batch_id;
    sizes.push_back(out[0].job_ids.size());
    jobs["/fast"] += out[0].job_ids.size();
    sent.clear();
    sent.insert(out[0].job_ids.begin(), out[0].job_ids.end());
  }
  EXPECT_EQ(jobs["/fast"] + jobs["/slow"], 40u);
  EXPECT_EQ(jobs["/slow"], 5u);
  EXPECT_TRUE(std::is_sorted(sizes.rbegin(), sizes.rend())) << "batches shrink as the queue does";
  EXPECT_EQ(sizes.back(), 1u);
  EXPECT_NE(slow_batch, 0u);
}

// Without a limit (the default) every worker gets its chunks at once.
TEST(Dispatcher, WithoutALimitEveryChunkGoesAtOnce) {
  Dispatcher d(config(3.0, 10.0, /*chunks=*/4));
  d.heartbeat("/a", 0.0);
  d.heartbeat("/b", 0.0);
  d.submit(ids(1, 40));
  EXPECT_EQ(d.poll(0.1).size(), 8u);
  EXPECT_EQ(d.queued(), 0u);
}

TEST(Dispatcher, RefusesBadSettingsAndDoubleSubmission) {
  EXPECT_THROW(Dispatcher(config(0.0)), std::invalid_argument);
  EXPECT_THROW(Dispatcher(config(1.0, -1.0)), std::invalid_argument);
  EXPECT_THROW(Dispatcher(config(1.0, 1.0, 0)), std::invalid_argument);
  EXPECT_THROW(Dispatcher(config(1.0, 1.0, 1, 0)), std::invalid_argument);
  Dispatcher d(config());
  d.submit({1});
  EXPECT_THROW(d.submit({1}), std::logic_error);
}

}  // namespace
}  // namespace eqd
