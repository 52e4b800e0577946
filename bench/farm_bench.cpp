// The optimiser's own cost per generation in a distributed run, with the farm's protections off
// and on, side by side in one process: worker health (deadlines, fault tracking), signed traffic
// (HMAC-SHA256 on every request, result and heartbeat), audits; and what the checkpoint checksum
// (SHA-256 of the whole file) adds to a checkpoint.
//
//   farm_bench [--generations G] [--rounds R] [--seed N]
//
// An EME run on arm_fitness_noise (S = 1024) with two in-process honest workers: the clock
// (simulated) only moves between calls, and only the optimiser's calls are timed
// (DistributedRun::step, receive, heartbeat: asking, dispatching, validating, settling, telling,
// signing requests, checking tags) - not the evaluations, nor the workers' own signing (its own
// figure). Configurations run interleaved, R rounds, the fastest round of each kept. Prints
// `figure <name> <value> <unit>` lines on stdout (bench/README.md).
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/runner/checkpoint.hpp"
#include "extract_qd/runner/digest.hpp"
#include "extract_qd/runner/distributed_run.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Setting {
  const char* name;
  bool health;
  bool signed_traffic;
  double audit_fraction;
};

struct Figures {
  double optimizer_s = 0.0;    // inside the optimiser's calls
  double worker_sign_s = 0.0;  // the workers signing their answers and heartbeats
};

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

Figures run_once(const eqd::Experiment& e, const Setting& s) {
  eqd::FarmConfig c;
  c.health.enabled = s.health;
  c.audit_fraction = s.audit_fraction;
  const eqd::MessageKey key =
      s.signed_traffic ? eqd::MessageKey::from_secret("bench-key-0123456789abcdef") : eqd::MessageKey();
  eqd::DistributedRun run(e, c, key, "run-bench");
  std::vector<std::unique_ptr<eqd::TaskWorker>> workers;
  const std::vector<std::string> names{"/simulator_1", "/simulator_2"};
  for (std::size_t i = 0; i < names.size(); ++i) workers.push_back(e.task->make_worker());
  Figures f;
  double now = 0.0;
  double last_beat = -1.0;
  std::vector<eqd::ResultBatch> inbox;
  while (!run.done()) {
    now += 0.001;
    if (now - last_beat >= 0.25) {
      last_beat = now;
      for (const std::string& w : names) {
        eqd::Heartbeat hb;
        hb.worker = w;
        hb.task = e.task->spec().name;
        hb.stamp = now;
        hb.threads = 1;
        hb.protocol_version = eqd::kProtocolVersion;
        hb.genotype_size = static_cast<std::uint32_t>(e.task->spec().genotype.dimension());
        hb.descriptor_size = static_cast<std::uint32_t>(e.task->spec().descriptor.dimension());
        auto t = Clock::now();
        key.sign(hb);
        f.worker_sign_s += seconds_since(t);
        t = Clock::now();
        run.heartbeat(hb, now);
        f.optimizer_s += seconds_since(t);
      }
    }
    auto t = Clock::now();
    std::vector<eqd::RequestBatch> requests = run.step(now);
    f.optimizer_s += seconds_since(t);
    for (const eqd::RequestBatch& r : requests) {
      const std::size_t w = r.worker == names[0] ? 0 : 1;
      eqd::ResultBatch b;
      b.run_id = r.run_id;
      b.worker = r.worker;
      b.batch_id = r.batch_id;
      for (const eqd::Job& job : r.jobs) {
        eqd::ReceivedResult rr;
        rr.result = workers[w]->evaluate(job);
        rr.status = rr.result.ok ? eqd::kResultOk : eqd::kResultFailed;
        b.results.push_back(std::move(rr));
      }
      t = Clock::now();
      key.sign(b);
      f.worker_sign_s += seconds_since(t);
      inbox.push_back(std::move(b));
    }
    run.recycle(std::move(requests));  // as the optimiser node does once it published them
    for (eqd::ResultBatch& b : inbox) {
      t = Clock::now();
      run.receive(std::move(b), now);
      f.optimizer_s += seconds_since(t);
    }
    inbox.clear();
  }
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t generations = 300;
  std::uint64_t rounds = 3;
  std::uint64_t seed = 1;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    const std::uint64_t v = std::strtoull(argv[i + 1], nullptr, 10);
    if (a == "--generations")
      generations = v;
    else if (a == "--rounds")
      rounds = v;
    else if (a == "--seed")
      seed = v;
    else {
      std::fprintf(stderr, "farm_bench: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  try {
    const eqd::Experiment e =
        eqd::compose_experiment({"arm_fitness_noise",
                                 "eme",
                                 "",
                                 {"run.seed=" + std::to_string(seed), "run.generations=" + std::to_string(generations),
                                  "run.output=/tmp/eqd_farm_bench"}});
    const std::vector<Setting> settings{{"plain", false, false, 0.0},
                                        {"health", true, false, 0.0},
                                        {"health_signed", true, true, 0.0},
                                        {"health_signed_audit5", true, true, 0.05}};
    std::vector<Figures> best(settings.size());
    for (auto& b : best) b.optimizer_s = 1e300;
    for (std::uint64_t r = 0; r < rounds; ++r)
      for (std::size_t k = 0; k < settings.size(); ++k) {
        const Figures f = run_once(e, settings[k]);
        std::fprintf(stderr, "farm_bench: round %llu %-22s optimiser %.3f s, worker signing %.3f s\n",
                     static_cast<unsigned long long>(r + 1), settings[k].name, f.optimizer_s, f.worker_sign_s);
        if (f.optimizer_s < best[k].optimizer_s) best[k] = f;
      }
    const double g = static_cast<double>(generations);
    const double plain = best[0].optimizer_s / g * 1000.0;
    for (std::size_t k = 0; k < settings.size(); ++k) {
      const double ms = best[k].optimizer_s / g * 1000.0;
      std::printf("figure farm_%s_optimizer_ms_per_generation %.4f ms\n", settings[k].name, ms);
      if (k > 0)
        std::printf("figure farm_%s_vs_plain_overhead_pct %.2f %%\n", settings[k].name, 100.0 * (ms / plain - 1.0));
    }
    std::printf("figure farm_worker_signing_ms_per_generation %.4f ms\n", best[2].worker_sign_s / g * 1000.0);

    // Checkpoints: save and load with the checksum, and the SHA-256 alone over the same bytes.
    eqd::ExtractQD a(e.algorithm, e.task->spec(), e.run.seed);
    eqd::Evaluator evaluator(e.task, 1);
    eqd::Experiment short_run = e;
    short_run.run.generations = 100;
    const eqd::RunOutput out = eqd::run_in_process(short_run, a, evaluator);
    const std::string path = (std::filesystem::temp_directory_path() / "eqd_farm_bench.eqd").string();
    const std::string fingerprint = eqd::experiment_fingerprint(e);
    double save = 1e300, load = 1e300, hash = 1e300;
    std::uintmax_t bytes = 0;
    for (int k = 0; k < 5; ++k) {
      auto t = Clock::now();
      eqd::save_checkpoint(path, a, eqd::CheckpointHistory{out.history, out.elapsed_s, 0}, fingerprint);
      save = std::min(save, seconds_since(t));
      eqd::ExtractQD b(e.algorithm, e.task->spec(), e.run.seed);
      eqd::CheckpointHistory h;
      t = Clock::now();
      eqd::load_checkpoint(path, b, h, fingerprint);
      load = std::min(load, seconds_since(t));
      std::ifstream in(path, std::ios::binary);
      const std::string data((std::istreambuf_iterator<char>(in)), {});
      bytes = data.size();
      t = Clock::now();
      eqd::sha256(data);
      hash = std::min(hash, seconds_since(t));
    }
    std::filesystem::remove(path);
    std::printf("figure checkpoint_arm_eme_bytes %llu bytes\n", static_cast<unsigned long long>(bytes));
    std::printf("figure checkpoint_save_ms %.3f ms\n", 1000.0 * save);
    std::printf("figure checkpoint_load_ms %.3f ms\n", 1000.0 * load);
    std::printf("figure checkpoint_sha256_ms %.3f ms\n", 1000.0 * hash);
    // Saving hashes the bytes once as they are written; loading hashes them before it parses.
    std::printf("figure checkpoint_checksum_share_of_save_pct %.2f %%\n", 100.0 * hash / save);
    std::printf("figure checkpoint_checksum_share_of_load_pct %.2f %%\n", 100.0 * hash / load);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "farm_bench: %s\n", ex.what());
    return 1;
  }
  return 0;
}
