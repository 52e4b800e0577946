// Rollout throughput of the MuJoCo locomotion tasks, side by side with MuJoCo's own speed test.
//
//   mujoco_bench [--quick] [--rounds R] [--tasks walker,ant,...] [--testspeed PATH]
//
// For each task: physics steps per second of our rollout loop (LocomotionWorker::evaluate: the
// MLP controller, observations, reward, contact scan and divergence checks included) and of
// `mujoco-testspeed MODEL NSTEP NTHREAD CTRLNOISE` on the same model file, in the same invocation.
//   matched: the same trajectory in both. testspeed with CTRLNOISE 0 steps the model from its
//            rest pose with zero controls and never resets; ours runs one episode as long as
//            NSTEP physics steps, without termination or initial-state noise, with an all-zero
//            genotype: the MLP is fully computed (same cost as any weights) and outputs 0. The
//            physics is then identical, so the ratio is our loop's overhead alone.
//   task:    the task as configured (early termination, resets, noise, LeCun-uniform random
//            controllers): the throughput an optimisation run sees in its first generations.
//   2 threads: two workers on one shared mjModel in two threads (testspeed: NTHREAD 2); the
//            gain is total steps per second over the 1-thread figure.
//   sensor noise (docs/noise.md), each right after its noise-free twin, per CPU second:
//            matched + every noise source on at negligible magnitudes (1e-9: every draw, the
//            per-rollout model variation and mj_setConst, the odometry, on the same trajectory),
//            so the ratio is the cost of injecting the noise; matched + the named task's
//            magnitudes (walker_sensor_noise, ant_sensor_noise; the trajectory then differs a
//            little); task + negligible magnitudes (short, often terminated rollouts, where the
//            per-rollout costs weigh most). These alternate three times per round (best of
//            3 x R), since a few per cent is within what a shared machine does to one run.
// Rates per wall second and per CPU second (ours: thread CPU clocks; testspeed: the child's
// rusage minus the CPU of a 1-step run, i.e. without loading and compiling the model). The CPU-second rates are the
// per-core figures that hold on a busy machine; the wall rates and thread gains need idle cores.
// Each of our measurements directly follows testspeed's on the same model, so both see the same
// machine; each figure is the best of R rounds (default 2; 1 with --quick), since on a shared
// machine the fastest run is the least disturbed (testspeed's: best over the tasks of a model). stdout: `figure <name>
// <value> <unit>` lines; stderr: a table. See bench/README.md.
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "extract_qd/core/random.hpp"
#include "extract_qd/tasks/mujoco/locomotion.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Options {
  bool quick = false;
  int rounds = 2;
  std::vector<std::string> tasks{"walker", "ant", "qdrl_walker", "qdrl_cheetah", "qdrl_ant"};
  std::string testspeed = "/usr/bin/mujoco-testspeed";
};

std::vector<std::string> split(const std::string& list) {
  std::vector<std::string> out;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

Options parse(int argc, char** argv) {
  Options o;
  bool rounds_set = false;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(flag + " needs a value");
      return argv[++i];
    };
    if (flag == "--quick") {
      o.quick = true;
    } else if (flag == "--rounds") {
      o.rounds = std::stoi(value());
      rounds_set = true;
    } else if (flag == "--tasks") {
      o.tasks = split(value());
    } else if (flag == "--testspeed") {
      o.testspeed = value();
    } else {
      throw std::invalid_argument("unknown option " + flag +
                                  " (mujoco_bench [--quick] [--rounds R] [--tasks a,b] [--testspeed PATH])");
    }
  }
  if (o.quick && !rounds_set) o.rounds = 1;
  if (o.rounds < 1) throw std::invalid_argument("--rounds must be >= 1");
  return o;
}

// Physics steps of one measurement, chosen for about one second per model on this machine.
std::uint64_t steps_for(const std::string& model_file, bool quick) {
  std::uint64_t n = 20000;
  if (model_file.find("ant") != std::string::npos) n = 15000;
  if (model_file.find("halfcheetah") != std::string::npos) n = 60000;
  return quick ? n / 4 : n;
}

struct Rate {
  double wall = 0.0;   // steps per wall second
  double cpu = 0.0;    // steps per CPU second
  double cpu_s = 0.0;  // CPU seconds used
};

double children_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Total steps per second reported by mujoco-testspeed, and per CPU second of the child minus
// `startup_cpu_s` (what a 1-step run costs: loading and compiling the model).
Rate testspeed(const Options& o, const std::string& model, std::uint64_t steps, int threads,
               double startup_cpu_s = 0.0) {
  const std::string cmd =
      o.testspeed + " '" + model + "' " + std::to_string(steps) + " " + std::to_string(threads) + " 0";
  const double cpu_before = children_cpu_s();
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run " + cmd);
  std::string out;
  char buffer[512];
  while (std::fgets(buffer, sizeof(buffer), pipe)) out += buffer;
  const int status = pclose(pipe);
  const char* key = threads > 1 ? "Total steps per second :" : "Steps per second     :";
  const auto at = out.find(key);
  if (status != 0 || at == std::string::npos) throw std::runtime_error(cmd + " failed:\n" + out);
  const double cpu = children_cpu_s() - cpu_before - startup_cpu_s;
  return {std::stod(out.substr(at + std::strlen(key))), static_cast<double>(steps) * threads / cpu, cpu};
}

enum class Noise { kOff, kNegligible, kNamed };

// Every source of sensor noise on, for a task of this robot: negligible magnitudes (the same code
// paths on the same trajectory), or the named noise tasks' (walker_sensor_noise for the planar
// robots, ant_sensor_noise for the ants; contact flips where a descriptor reads contacts).
eqd::SensorNoiseConfig sensor_noise(const eqd::LocomotionConfig& c, Noise level) {
  const bool ant = c.robot == eqd::Robot::kAnt;
  const bool contacts = c.descriptor == eqd::LocomotionDescriptor::kFeetContact;
  eqd::SensorNoiseConfig n;
  if (level == Noise::kNamed) {
    n = eqd::LocomotionConfig::defaults_for(ant ? "ant_sensor_noise" : "walker_sensor_noise").sensor_noise;
    n.contact_flip = contacts ? 0.02 : 0.0;
    return n;
  }
  const double tiny = 1e-9;
  n.joint_position = n.joint_position_bias = n.joint_velocity = n.joint_velocity_bias = tiny;
  n.orientation = n.orientation_bias = n.angular_velocity = n.angular_velocity_bias = tiny;
  n.linear_velocity = n.linear_velocity_bias = n.body_position = n.body_position_bias = tiny;
  n.contact_flip = contacts ? tiny : 0.0;
  n.actuator_torque = n.actuator_gain = tiny;
  n.pose_measurement = eqd::PoseMeasurement::kOdometry;  // reads the velocity and gyro channels
  n.friction_scale_max = n.mass_scale_max = 1.0 + tiny;  // a model variation and mj_setConst per rollout
  return n;
}

std::unique_ptr<eqd::LocomotionTask> make(const std::string& name, bool matched, std::uint64_t steps,
                                          Noise noise = Noise::kOff) {
  YAML::Node n(YAML::NodeType::Map);
  n["name"] = name;
  if (matched) {
    const eqd::LocomotionConfig c = eqd::LocomotionConfig::defaults_for(name);
    n["terminate_when_unhealthy"] = false;
    n["initial_state_noise"] = 0.0;
    n["episode_length"] = (steps + c.frame_skip - 1) / c.frame_skip;
  }
  eqd::LocomotionConfig c = eqd::LocomotionConfig::from_yaml(n, "task");
  if (noise != Noise::kOff) c.sensor_noise = sensor_noise(c, noise);
  return std::make_unique<eqd::LocomotionTask>(c);
}

eqd::Vector genotype(const eqd::TaskSpec& spec, std::uint64_t seed, double scale) {
  eqd::Rng rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const eqd::Bounds& b = spec.initial_genotype;
  eqd::Vector g(b.lower.size());
  for (Eigen::Index i = 0; i < g.size(); ++i) g[i] = scale * (b.lower[i] + u(rng) * (b.upper[i] - b.lower[i]));
  return g;
}

// Runs `threads` workers at once, each until it has done `steps` physics steps; total steps/s.
// Genotypes are drawn before the clock starts.
Rate ours(const eqd::LocomotionTask& task, std::uint64_t steps, int threads, double scale) {
  std::vector<std::unique_ptr<eqd::LocomotionWorker>> workers;
  for (int t = 0; t < threads; ++t) workers.push_back(std::make_unique<eqd::LocomotionWorker>(task));
  const std::size_t n = static_cast<std::size_t>(threads);
  std::vector<std::string> errors(n);
  std::vector<double> cpu(n, 0.0);
  std::vector<eqd::Vector> genotypes;
  for (std::uint64_t j = 0; j < 64; ++j) genotypes.push_back(genotype(task.spec(), j, scale));
  const auto body = [&](int t) {
    const std::size_t i = static_cast<std::size_t>(t);
    eqd::LocomotionWorker& w = *workers[i];
    const double cpu_start = thread_cpu_s();
    for (std::uint64_t job = 0; w.physics_steps() < steps; ++job) {
      const auto r = w.evaluate(job, genotypes[job % genotypes.size()], 1, job * 7919 + i);
      if (!r.ok) errors[i] = r.error;
    }
    cpu[i] = thread_cpu_s() - cpu_start;
  };
  const auto start = Clock::now();
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(body, t);
  body(0);
  for (auto& th : pool) th.join();
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  std::uint64_t total = 0;
  for (const auto& w : workers) total += w->physics_steps();
  for (const auto& e : errors)
    if (!e.empty()) std::fprintf(stderr, "mujoco_bench: a rollout failed: %s\n", e.c_str());
  double cpu_total = 0.0;
  for (double c : cpu) cpu_total += c;
  return {static_cast<double>(total) / seconds, static_cast<double>(total) / cpu_total, cpu_total};
}

void figure(const std::string& name, double value, const char* unit) {
  std::printf("figure %s %.6g %s\n", name.c_str(), value, unit);
}

std::string model_name(const std::string& path) {
  const auto slash = path.find_last_of('/');
  std::string file = slash == std::string::npos ? path : path.substr(slash + 1);
  return file.substr(0, file.find('.'));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options o = parse(argc, argv);
    std::map<std::string, double> best;  // figure name -> best value over rounds
    const auto keep1 = [&](const std::string& name, double v) {
      if (!best.count(name) || v > best[name]) best[name] = v;
    };
    const auto keep = [&](const std::string& name, Rate r) {
      keep1(name + "_steps_per_s", r.wall);
      keep1(name + "_steps_per_cpu_s", r.cpu);
    };
    double load[3] = {0, 0, 0};
    if (getloadavg(load, 3) < 1) load[0] = -1;
    std::map<std::string, std::string> model_of;
    std::map<std::string, double> startup;  // model -> CPU of loading it (least of 3 one-step runs)
    for (int round = 0; round < o.rounds; ++round) {
      for (const std::string& name : o.tasks) {
        const auto probe = make(name, false, 1);
        const std::string path = probe->model_path();
        const std::string model = model_name(path);
        model_of[name] = model;
        const std::uint64_t steps = steps_for(path, o.quick);
        if (!startup.count(model)) {
          for (int k = 0; k < 3; ++k) {
            const double c = testspeed(o, path, 1, 1).cpu_s;
            startup[model] = k == 0 ? c : std::min(startup[model], c);
          }
        }
        // Each of our measurements right after testspeed's on the same model, so both see the
        // same machine; testspeed's figures are the best over every task of that model.
        const auto matched = make(name, true, steps);
        const std::string ts = "mujoco_" + model + "_testspeed";
        keep(ts, testspeed(o, path, steps, 1, startup[model]));
        keep("mujoco_" + name + "_rollout", ours(*matched, steps, 1, 0.0));
        keep(ts + "_2_threads", testspeed(o, path, steps, 2, startup[model]));
        keep("mujoco_" + name + "_rollout_2_threads", ours(*matched, steps, 2, 0.0));
        keep("mujoco_" + name + "_task_rollout", ours(*probe, steps, 1, 1.0));
        // Sensor noise, each right after its noise-free twin (per CPU second is what compares).
        const auto noisy = make(name, true, steps, Noise::kNegligible);
        const auto named = make(name, true, steps, Noise::kNamed);
        const auto task_noisy = make(name, false, steps, Noise::kNegligible);
        // Alternated three times per round: a few per cent is within what this shared machine
        // does to one measurement, so each figure is the best of 3 x rounds.
        for (int repeat = 0; repeat < 3; ++repeat) {
          keep("mujoco_" + name + "_noise_off_rollout", ours(*matched, steps, 1, 0.0));
          keep("mujoco_" + name + "_noise_on_rollout", ours(*noisy, steps, 1, 0.0));
          keep("mujoco_" + name + "_noise_named_rollout", ours(*named, steps, 1, 0.0));
          keep("mujoco_" + name + "_noise_off_task_rollout", ours(*probe, steps, 1, 1.0));
          keep("mujoco_" + name + "_noise_on_task_rollout", ours(*task_noisy, steps, 1, 1.0));
        }
      }
    }
    figure("mujoco_bench_load_average", load[0], "load");
    std::string table;
    char line[256];
    std::snprintf(line, sizeof(line), "%-13s %-12s %11s %11s %6s %11s %11s %6s %11s %11s %5s %5s\n", "task", "model",
                  "testspeed/s", "ours/s", "ratio", "ts/cpu-s", "ours/cpu-s", "ratio", "task/cpu-s", "ours2thr/s",
                  "gain", "tsgain");
    table += line;
    std::map<std::string, bool> printed_model;
    std::string noise_table;
    for (const std::string& name : o.tasks) {
      const std::string model = model_of[name];
      const std::string m = "mujoco_" + model + "_testspeed";
      const std::string t = "mujoco_" + name;
      const double ts1 = best[m + "_steps_per_s"];
      const double ts1c = best[m + "_steps_per_cpu_s"];
      const double ts2 = best[m + "_2_threads_steps_per_s"];
      const double us1 = best[t + "_rollout_steps_per_s"];
      const double us1c = best[t + "_rollout_steps_per_cpu_s"];
      const double us2 = best[t + "_rollout_2_threads_steps_per_s"];
      const double task_c = best[t + "_task_rollout_steps_per_cpu_s"];
      if (!printed_model[model]) {
        figure(m + "_steps_per_s", ts1, "steps/s");
        figure(m + "_steps_per_cpu_s", ts1c, "steps/s");
        figure(m + "_2_threads_steps_per_s", ts2, "steps/s");
        figure(m + "_thread_gain", ts2 / ts1, "x");
        printed_model[model] = true;
      }
      figure(t + "_rollout_steps_per_s", us1, "steps/s");
      figure(t + "_rollout_steps_per_cpu_s", us1c, "steps/s");
      figure(t + "_rollout_vs_testspeed_ratio", us1 / ts1, "x");
      figure(t + "_rollout_vs_testspeed_cpu_ratio", us1c / ts1c, "x");
      figure(t + "_rollout_2_threads_steps_per_s", us2, "steps/s");
      figure(t + "_rollout_thread_gain", us2 / us1, "x");
      figure(t + "_task_rollout_steps_per_s", best[t + "_task_rollout_steps_per_s"], "steps/s");
      figure(t + "_task_rollout_steps_per_cpu_s", task_c, "steps/s");
      // Sensor noise: cost of injection = 1 - (noise-on rate / noise-off rate) per CPU second.
      const double off_c = best[t + "_noise_off_rollout_steps_per_cpu_s"];
      const double on_c = best[t + "_noise_on_rollout_steps_per_cpu_s"];
      const double named_c = best[t + "_noise_named_rollout_steps_per_cpu_s"];
      const double off_task_c = best[t + "_noise_off_task_rollout_steps_per_cpu_s"];
      const double on_task_c = best[t + "_noise_on_task_rollout_steps_per_cpu_s"];
      figure(t + "_noise_off_steps_per_cpu_s", off_c, "steps/s");
      figure(t + "_noise_on_steps_per_cpu_s", on_c, "steps/s");
      figure(t + "_noise_overhead", 100.0 * (off_c / on_c - 1.0), "%");
      figure(t + "_noise_named_steps_per_cpu_s", named_c, "steps/s");
      figure(t + "_noise_named_overhead", 100.0 * (off_c / named_c - 1.0), "%");
      figure(t + "_noise_task_overhead", 100.0 * (off_task_c / on_task_c - 1.0), "%");
      std::snprintf(line, sizeof(line),
                    "  sensor noise: matched off %.0f, on %.0f (%+.1f %%), named %.0f (%+.1f %%); task off %.0f, on "
                    "%.0f (%+.1f %%) steps/cpu-s\n",
                    off_c, on_c, 100.0 * (off_c / on_c - 1.0), named_c, 100.0 * (off_c / named_c - 1.0), off_task_c,
                    on_task_c, 100.0 * (off_task_c / on_task_c - 1.0));
      noise_table += line;
      std::snprintf(line, sizeof(line),
                    "%-13s %-12s %11.0f %11.0f %6.3f %11.0f %11.0f %6.3f %11.0f %11.0f %5.2f %5.2f\n", name.c_str(),
                    model.c_str(), ts1, us1, us1 / ts1, ts1c, us1c, us1c / ts1c, task_c, us2, us2 / us1, ts2 / ts1);
      table += line;
      table += noise_table;
      noise_table.clear();
    }
    std::fflush(stdout);
    std::fprintf(stderr, "load average at start %.2f; best of %d round(s)\n%s", load[0], o.rounds, table.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mujoco_bench: %s\n", e.what());
    return 1;
  }
}
