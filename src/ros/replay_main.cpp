// eqd_replay: rebuilds a run's archive from the optimizer's bag of its traffic, with the
// configuration the bag itself recorded (experiment_config, farm_config). Every request, result
// and decision goes through the same DistributedRun as in the live run, in the order the live
// optimizer handled it, so results are validated exactly as they were live.
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <std_msgs/String.h>

#include <extract_qd/EvaluationRequest.h>
#include <extract_qd/EvaluationResults.h>
#include <extract_qd/FarmDecision.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "extract_qd/ros/conversions.hpp"
#include "extract_qd/runner/experiment.hpp"
#include "extract_qd/tasks/external.hpp"

namespace {

namespace conv = eqd::ros_conversions;

const char* kUsage =
    "usage: eqd_replay BAG [--output DIR] [--threads T] [--partial] [--key-file FILE]\n"
    "Replays the requests, results and decisions recorded in BAG (by the optimizer's ~record_bag) into a fresh\n"
    "optimiser built from the bag's experiment_config and farm_config, validating every result as the live run\n"
    "did, and writes metrics.csv, summary.json, corrected_archive.csv and archive.csv into DIR (default: BAG's\n"
    "folder/replay). A bag holding fewer generations than its run is refused unless --partial is given (then the\n"
    "generations it holds are replayed). A run with a shared key (~key_file) needs the same key: --key-file.\n";

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

std::string first_string(rosbag::Bag& bag, const std::string& topic_tail) {
  rosbag::View all(bag);
  for (const rosbag::ConnectionInfo* c : all.getConnections()) {
    if (!ends_with(c->topic, topic_tail)) continue;
    rosbag::View view(bag, rosbag::TopicQuery(c->topic));
    for (const rosbag::MessageInstance& m : view)
      if (auto s = m.instantiate<std_msgs::String>()) return s->data;
  }
  return {};
}

int replay(const std::string& bag_path, std::string output, const std::string& threads, bool partial,
           const std::string& key_file) {
  rosbag::Bag bag;
  bag.open(bag_path, rosbag::bagmode::Read);

  const std::string config_text = first_string(bag, "experiment_config");
  if (config_text.empty())
    throw std::runtime_error("bag '" + bag_path + "' has no experiment_config message: record it with the run");
  const std::string farm_text = first_string(bag, "farm_config");
  if (farm_text.empty())
    throw std::runtime_error("bag '" + bag_path +
                             "' has no farm_config message: it was not recorded by the optimizer's "
                             "~record_bag (or by an older version)");
  YAML::Node root = YAML::Load(config_text);
  if (output.empty()) output = (std::filesystem::path(bag_path).parent_path() / "replay").string();
  root["run"]["output"] = output;
  root["run"]["resume_from"] = "";
  root["run"]["checkpoint_every"] = 0;
  if (!threads.empty()) root["run"]["threads"] = threads;
  const eqd::Experiment e = eqd::experiment_from_tree(root);
  // The corrected archive needs evaluations, and an external task's come from evaluators this
  // process does not have.
  if (e.task->external()) throw std::invalid_argument(eqd::external_task_refusal(e.task->spec().name, "eqd_replay"));
  const eqd::FarmConfig farm = eqd::FarmConfig::from_yaml(farm_text);
  const bool was_signed = YAML::Load(farm_text)["signed"] && YAML::Load(farm_text)["signed"].as<bool>();
  eqd::MessageKey key;
  if (was_signed) {
    if (key_file.empty())
      throw std::invalid_argument("the run's traffic was signed with a shared key: pass its key file with --key-file");
    key = eqd::MessageKey::from_file(key_file, "--key-file");
  }

  std::vector<std::string> topics;
  {
    rosbag::View all(bag);
    for (const rosbag::ConnectionInfo* c : all.getConnections())
      if (ends_with(c->topic, "evaluation_results") || ends_with(c->topic, "evaluation_requests") ||
          ends_with(c->topic, "evaluation_decisions"))
        topics.push_back(c->topic);
  }
  rosbag::View traffic(bag, rosbag::TopicQuery(topics));
  std::string run_id;
  for (const rosbag::MessageInstance& m : traffic) {
    if (auto req = m.instantiate<extract_qd::EvaluationRequest>()) {
      run_id = req->run_id;
      break;
    }
  }
  if (run_id.empty())
    throw std::runtime_error("bag '" + bag_path + "' holds no evaluation request (truncated or damaged)");

  eqd::DistributedRun run(e, farm, key, run_id, eqd::DistributedRun::Mode::kReplay);
  eqd::RunOutput out;
  std::set<std::uint64_t> requested;                                // batch ids seen in requests
  std::map<std::uint64_t, std::vector<eqd::ResultBatch>> deferred;  // results that came before their request
  auto note_generations = [&] {
    while (out.history.size() < run.algorithm().generation()) {
      out.history.push_back(run.algorithm().last_metrics());
      out.elapsed_s.push_back(0.0);
    }
  };
  for (const rosbag::MessageInstance& m : traffic) {
    if (auto req = m.instantiate<extract_qd::EvaluationRequest>()) {
      if (req->run_id != run_id) continue;  // another run's traffic
      // A `rosbag record -a` bag holds each batch twice, on the worker's own topic and on the
      // shared copy (protocol 2); batch ids are never reused, so the second is that copy.
      if (requested.count(req->batch_id)) continue;
      run.record_sent(conv::from_msg(*req));
      requested.insert(req->batch_id);
      const auto d = deferred.find(req->batch_id);
      if (d != deferred.end()) {
        for (auto& b : d->second) run.receive(std::move(b), 0.0);
        deferred.erase(d);
      }
    } else if (auto res = m.instantiate<extract_qd::EvaluationResults>()) {
      eqd::ResultBatch b = conv::from_msg(*res);
      // An external recorder may store a result before its request: wait for the request.
      if (b.run_id == run_id && !requested.count(b.batch_id) &&
          b.batch_id > (requested.empty() ? 0 : *requested.rbegin())) {
        deferred[b.batch_id].push_back(std::move(b));
        continue;
      }
      run.receive(std::move(b), 0.0);
    } else if (auto decision = m.instantiate<extract_qd::FarmDecision>()) {
      run.apply(conv::from_msg(*decision));
    } else {
      throw std::runtime_error("message of unexpected type " + m.getDataType() + " on " + m.getTopic());
    }
    note_generations();
  }
  for (auto& [id, batches] : deferred)
    for (auto& b : batches) run.receive(std::move(b), 0.0);
  note_generations();
  if (run.algorithm().generation_open())
    throw std::runtime_error("bag ends inside generation " + std::to_string(run.algorithm().generation()) + ": " +
                             std::to_string(run.algorithm().pending_jobs().size()) +
                             " jobs of its open round have no settled result (the bag is truncated or damaged)");
  if (run.algorithm().generation() < e.run.generations) {
    const std::string what = "the bag holds " + std::to_string(run.algorithm().generation()) + " of the run's " +
                             std::to_string(e.run.generations) + " generations";
    if (!partial) throw std::runtime_error(what + " (the bag is truncated or damaged; --partial replays them anyway)");
    std::fprintf(stderr, "eqd_replay: %s; replaying them (--partial)\n", what.c_str());
  }
  out.rejected_results = run.stats(0.0).rejected_results;
  eqd::Evaluator evaluator(e.task, e.run.threads);
  out.corrected = eqd::correct_in_process(e, run.algorithm().container(), evaluator);
  eqd::write_outputs(output, e, run.algorithm(), out);
  std::printf(
      "replayed %llu generations (%llu evaluations) from %s: corrected QD-score %.4f; %llu results rejected "
      "as live; wrote %s/archive.csv\n",
      static_cast<unsigned long long>(run.algorithm().generation()),
      static_cast<unsigned long long>(run.algorithm().evaluations()), bag_path.c_str(), out.corrected.qd_score,
      static_cast<unsigned long long>(out.rejected_results), output.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string bag;
  std::string output;
  std::string threads;
  std::string key_file;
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
    } else if (a == "--key-file" && i + 1 < argc) {
      key_file = argv[++i];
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
    return replay(bag, output, threads, partial, key_file);
  } catch (const rosbag::BagException& e) {
    std::fprintf(
        stderr,
        "eqd_replay: cannot read bag '%s': %s (a bag cut short by a crash may be repaired with `rosbag reindex`)\n",
        bag.c_str(), e.what());
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "eqd_replay: bad configuration in bag '%s': %s\n", bag.c_str(), e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "eqd_replay: bag '%s' is damaged: %s\n", bag.c_str(), e.what());
  }
  return 1;
}
