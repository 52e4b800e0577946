// eqd_replay: rebuilds a run's archive from a rosbag of its evaluation traffic, with the
// configuration the bag itself recorded on experiment_config.
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <std_msgs/String.h>

#include <extract_qd/EvaluationRequest.h>
#include <extract_qd/EvaluationResults.h>

#include <cstdio>
#include <deque>
#include <filesystem>
#include <functional>
#include <string>
#include <unordered_map>

#include "extract_qd/ros/conversions.hpp"
#include "extract_qd/runner/experiment.hpp"

namespace {

const char* kUsage =
    "usage: eqd_replay BAG [--output DIR] [--threads T] [--partial]\n"
    "Replays the results recorded in BAG into a fresh optimiser built from the bag's experiment_config,\n"
    "and writes metrics.csv, summary.json, corrected_archive.csv and archive.csv into DIR\n"
    "(default: BAG's folder/replay). A bag holding fewer generations than its run is refused unless\n"
    "--partial is given (then the generations it holds are replayed).\n";

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

struct RequestedJob {
  std::size_t genotype_hash;
  std::uint32_t samples;
  std::uint64_t noise_seed;
};

std::size_t hash_genotype(const std::vector<double>& g) {
  std::size_t h = g.size();
  for (double v : g) h = h * 1000003u ^ std::hash<double>{}(v);
  return h;
}

int replay(const std::string& bag_path, std::string output, const std::string& threads, bool partial) {
  rosbag::Bag bag;
  bag.open(bag_path, rosbag::bagmode::Read);

  std::string config_text;
  {
    rosbag::View all(bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      if (!ends_with(c->topic, "experiment_config")) continue;
      rosbag::View config_view(bag, rosbag::TopicQuery(c->topic));
      for (const rosbag::MessageInstance& m : config_view) {
        if (auto s = m.instantiate<std_msgs::String>()) {
          config_text = s->data;
          break;
        }
      }
    }
  }
  if (config_text.empty())
    throw std::runtime_error("bag '" + bag_path + "' has no experiment_config message: record it with the run");
  YAML::Node root = YAML::Load(config_text);
  if (output.empty()) output = (std::filesystem::path(bag_path).parent_path() / "replay").string();
  root["run"]["output"] = output;
  root["run"]["resume_from"] = "";
  root["run"]["checkpoint_every"] = 0;
  if (!threads.empty()) root["run"]["threads"] = threads;
  const eqd::Experiment e = eqd::experiment_from_tree(root);
  eqd::ExtractQD algorithm(e.algorithm, e.task->spec(), e.run.seed);

  std::vector<std::string> topics;
  {
    rosbag::View all(bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections())
      if (ends_with(c->topic, "evaluation_results") || ends_with(c->topic, "evaluation_requests"))
        topics.push_back(c->topic);
  }
  rosbag::View traffic(bag, rosbag::TopicQuery(topics));
  auto it = traffic.begin();
  std::unordered_map<std::uint64_t, RequestedJob> requested;
  eqd::RunOutput out;
  std::string run_id;

  // The recorder orders messages by arrival over several connections, so a result can precede
  // its request and a fast worker's answers for generation g+1 can precede a slow worker's for g.
  // Results therefore wait in a backlog until their generation is open.
  std::deque<eqd::EvaluationResult> backlog;
  std::unordered_map<std::uint64_t, RequestedJob> asked;  // issued by the replay, request not yet seen
  auto check = [&](std::uint64_t id, const RequestedJob& mine) {
    const auto r = requested.find(id);
    if (r == requested.end()) return false;
    if (r->second.genotype_hash != mine.genotype_hash || r->second.samples != mine.samples ||
        r->second.noise_seed != mine.noise_seed)
      throw std::runtime_error("job " + std::to_string(id) +
                               " differs from the recorded request: the bag does not match its configuration");
    requested.erase(r);
    return true;
  };
  // Reads messages up to and including the next results message; false at the end of the bag.
  auto pull = [&]() {
    for (; it != traffic.end();) {
      const rosbag::MessageInstance m = *it;  // a copy: ++it invalidates references
      ++it;
      if (auto req = m.instantiate<extract_qd::EvaluationRequest>()) {
        if (run_id.empty()) run_id = req->run_id;
        if (req->run_id != run_id) continue;
        for (const auto& j : req->jobs)
          requested.emplace(j.id, RequestedJob{hash_genotype(j.genotype), j.samples, j.noise_seed});
        continue;
      }
      auto res = m.instantiate<extract_qd::EvaluationResults>();
      if (!res) throw std::runtime_error("message of unexpected type " + m.getDataType() + " on " + m.getTopic());
      if (run_id.empty()) run_id = res->run_id;
      if (res->run_id != run_id) continue;  // another run's traffic
      for (const auto& r : res->results)
        if (!(r.job_id >> 63)) backlog.push_back(eqd::ros_conversions::from_msg(r));  // skip correction jobs
      return true;
    }
    return false;
  };
  auto backlog_has_issuable = [&](std::uint64_t from) {
    for (const auto& r : backlog)
      if (r.job_id >= from) return true;
    return false;
  };

  while (algorithm.generation() < e.run.generations) {
    const std::uint64_t horizon = algorithm.next_job_id();
    while (!backlog_has_issuable(horizon) && pull()) {
    }
    if (!backlog_has_issuable(horizon)) {
      if (!algorithm.generation_open()) break;  // the bag ends at a generation boundary
      throw std::runtime_error("bag ends inside generation " + std::to_string(algorithm.generation()) +
                               " between two rounds (the bag is truncated or damaged)");
    }
    const std::vector<eqd::Job>& jobs = algorithm.ask();  // one round
    while (algorithm.awaiting_results()) {
      std::vector<eqd::EvaluationResult> feed;
      std::deque<eqd::EvaluationResult> later;
      for (auto& r : backlog) {
        if (r.job_id < horizon) continue;  // late duplicate of a closed round
        if (r.job_id < algorithm.next_job_id()) feed.push_back(std::move(r));
        else later.push_back(std::move(r));
      }
      backlog.swap(later);
      for (const auto& o : algorithm.tell(feed)) out.rejected_results += o.rejected() ? 1 : 0;
      if (algorithm.awaiting_results() && !pull())
        throw std::runtime_error("bag ends inside generation " + std::to_string(algorithm.generation()) + ": " +
                                 std::to_string(algorithm.pending_jobs().size()) +
                                 " jobs have no valid result (the bag is truncated or damaged)");
    }
    for (const eqd::Job& job : jobs) {
      const std::vector<double> g(job.genotype.data(), job.genotype.data() + job.genotype.size());
      const RequestedJob mine{hash_genotype(g), job.samples, job.noise_seed};
      if (!check(job.id, mine)) asked.emplace(job.id, mine);
    }
    if (algorithm.generation_open()) continue;  // the sequential Adapt-ME's next round
    out.history.push_back(algorithm.last_metrics());
    out.elapsed_s.push_back(0.0);
  }
  while (!asked.empty() && pull()) {
  }
  for (const auto& [id, mine] : asked)
    if (!check(id, mine))
      throw std::runtime_error("job " + std::to_string(id) +
                               " was answered but its request is not in the bag (the bag is truncated or damaged)");
  if (algorithm.generation() < e.run.generations) {
    const std::string what = "the bag holds " + std::to_string(algorithm.generation()) + " of the run's " +
                             std::to_string(e.run.generations) + " generations";
    if (!partial) throw std::runtime_error(what + " (the bag is truncated or damaged; --partial replays them anyway)");
    std::fprintf(stderr, "eqd_replay: %s; replaying them (--partial)\n", what.c_str());
  }
  eqd::Evaluator evaluator(e.task, e.run.threads);
  out.corrected = eqd::correct_in_process(e, algorithm.container(), evaluator);
  eqd::write_outputs(output, e, algorithm, out);
  std::printf("replayed %llu generations (%llu evaluations) from %s: corrected QD-score %.4f; wrote %s/archive.csv\n",
              static_cast<unsigned long long>(algorithm.generation()),
              static_cast<unsigned long long>(algorithm.evaluations()), bag_path.c_str(), out.corrected.qd_score,
              output.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string bag;
  std::string output;
  std::string threads;
  bool partial = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf("%s", kUsage);
      return 0;
    } else if (a == "--output" && i + 1 < argc) {
      output = argv[++i];
    } else if (a == "--partial") {
      partial = true;
    } else if (a == "--threads" && i + 1 < argc) {
      threads = argv[++i];
    } else if (bag.empty() && a.rfind("--", 0) != 0) {
      bag = a;
    } else {
      std::fprintf(stderr, "eqd_replay: unexpected argument '%s'\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  if (bag.empty()) {
    std::fprintf(stderr, "%s", kUsage);
    return 2;
  }
  try {
    return replay(bag, output, threads, partial);
  } catch (const rosbag::BagException& e) {
    std::fprintf(stderr, "eqd_replay: cannot read bag '%s': %s (a bag cut short by a crash may be repaired with `rosbag reindex`)\n", bag.c_str(), e.what());
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "eqd_replay: bad configuration in bag '%s': %s\n", bag.c_str(), e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "eqd_replay: bag '%s' is damaged: %s\n", bag.c_str(), e.what());
  }
  return 1;
}
