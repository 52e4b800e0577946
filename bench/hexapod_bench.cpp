// Hexapod rollouts on Bullet and on MuJoCo in one run: speed per core, and how far the two
// simulators agree on the same gaits.
//
//   hexapod_bench [--rollouts N] [--rounds R] [--seed S]
//
// Default N = 30 random gaits (genes U(-1, 1), seeded) per simulator, plus five fixed gaits, and
// R = 3 rounds. Each simulator runs on this thread only, with the task's default configuration
// (20 s episodes of 1000 controller steps of 0.02 s, 1 ms physics step, the torso-height
// termination); a round runs Bullet then MuJoCo, and each speed figure comes from the round with
// the least CPU time for that simulator (the least disturbed on a shared machine). Speed figures
// use this thread's CPU time (rollouts per CPU-second = per core) and wall time. A linear fit of
// CPU time against the physics steps simulated (whole episodes, and episodes of one controller
// step) splits a rollout into a fixed cost (building the world or resetting mjData) and a cost
// per physics step. A table goes to stderr; stdout gets `figure <name> <value> <unit>` lines
// (bench/README.md).
//
// Sensor noise (docs/noise.md), in the same rounds right after each noise-free run: the gaits run
// as a worker runs a noisy sample (the noise started from the sample's seed, the rollout with its
// motor and physics draws and recorded states, then the odometry measurement of fitness and
// descriptor), once with every source at a negligible magnitude (1e-9: the same code paths on the
// same trajectory, so the CPU ratio is the cost of injection) and once with the magnitudes of
// hexapod_sensor_noise (the walks then differ a little). Compared per simulated controller step.
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "extract_qd/tasks/hexapod/hexapod.hpp"

namespace {

using eqd::HexapodOutcome;

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void figure(const std::string& name, double value, const char* unit) {
  std::printf("figure %s %.6g %s\n", name.c_str(), value, unit);
}

struct Gait {
  std::string name;
  std::vector<double> genes;
};

// Tripod: legs 0, 2, 4 (left front, left rear, right middle) in phase, the others half a cycle
// later; the femur lifts a quarter cycle ahead of the hip so feet swing forward in the air.
std::vector<double> tripod(double hip_amplitude, double lift_shift, double right_hip_sign) {
  std::vector<double> g(24, 0.0);
  for (int leg = 0; leg < 6; ++leg) {
    const double group = (leg == 0 || leg == 2 || leg == 4) ? 0.0 : 1.0;
    g[static_cast<std::size_t>(leg)] = hip_amplitude * (leg >= 3 ? right_hip_sign : 1.0);
    g[static_cast<std::size_t>(6 + leg)] = group;
    g[static_cast<std::size_t>(12 + leg)] = 0.5;
    double phase = group + lift_shift;
    if (phase > 1.0) phase -= 2.0;
    if (phase < -1.0) phase += 2.0;
    g[static_cast<std::size_t>(18 + leg)] = phase;
  }
  return g;
}

std::vector<Gait> gaits(std::size_t random, std::uint64_t seed) {
  std::vector<Gait> out{{"zero", std::vector<double>(24, 0.0)},
                        {"tripod_forward", tripod(1.0, 0.5, 1.0)},
                        {"tripod_backward", tripod(1.0, -0.5, 1.0)},
                        {"tripod_turn", tripod(1.0, 0.5, -1.0)},
                        {"tripod_short", tripod(0.4, 0.5, 1.0)}};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (std::size_t r = 0; r < random; ++r) {
    Gait g{"random_" + std::to_string(r), std::vector<double>(24)};
    for (double& v : g.genes) v = u(rng);
    out.push_back(g);
  }
  return out;
}

struct Run {
  std::vector<HexapodOutcome> outcomes;
  double cpu_s = 0, wall_s = 0;
  double controller_steps = 0;  // simulated, over all rollouts (terminated ones stop early)
};

Run run(const eqd::HexapodTask& task, const std::vector<Gait>& list) {
  auto sim = task.make_simulator();
  Run r;
  const double c0 = thread_cpu_s();
  const auto w0 = std::chrono::steady_clock::now();
  for (const Gait& g : list) r.outcomes.push_back(sim->rollout(g.genes.data()));
  r.cpu_s = thread_cpu_s() - c0;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (!r.outcomes[i].ok) throw std::runtime_error(list[i].name + ": " + r.outcomes[i].error);
    r.controller_steps += static_cast<double>(r.outcomes[i].steps);
  }
  return r;
}

// The gaits as noisy samples: sample i draws from derive_seed(7, i).
Run run_noisy(const eqd::HexapodTask& task, const std::vector<Gait>& list) {
  auto sim = task.make_simulator();
  const eqd::HexapodConfig& c = task.setup().config;
  eqd::RolloutNoise noise(c.sensor_noise, eqd::hexapod_sensor_layout(task.setup().robot));
  eqd::PoseMeter meter(c.sensor_noise, false);
  Run r;
  const double c0 = thread_cpu_s();
  const auto w0 = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::uint64_t seed = eqd::derive_seed(7, i);
    noise.start(seed);
    HexapodOutcome o = sim->rollout(list[i].genes.data(), true, &noise);
    if (o.ok) eqd::hexapod_measure(c, o, noise, meter, seed, o.fitness, o.descriptor_x, o.descriptor_y);
    r.outcomes.push_back(std::move(o));
  }
  r.cpu_s = thread_cpu_s() - c0;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (!r.outcomes[i].ok) throw std::runtime_error(list[i].name + " (sensor noise): " + r.outcomes[i].error);
    r.controller_steps += static_cast<double>(r.outcomes[i].steps);
  }
  return r;
}

eqd::SensorNoiseConfig negligible_noise() {
  eqd::SensorNoiseConfig n;
  const double tiny = 1e-9;
  n.actuator_position = n.actuator_gain = tiny;
  n.pose_measurement = eqd::PoseMeasurement::kOdometry;
  n.linear_velocity = n.linear_velocity_bias = n.angular_velocity = n.angular_velocity_bias = tiny;
  n.friction_scale_max = n.mass_scale_max = 1.0 + tiny;
  return n;
}

double correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) ma += a[i] / n, mb += b[i] / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::size_t rollouts = 30, rounds = 3;
    std::uint64_t seed = 5;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if ((a == "--rollouts" || a == "--rounds" || a == "--seed") && i + 1 < argc) {
        const unsigned long long v = std::stoull(argv[++i]);
        if (a == "--rollouts")
          rollouts = std::max<std::size_t>(3, v);
        else if (a == "--rounds")
          rounds = std::max<std::size_t>(1, v);
        else
          seed = v;
      } else {
        throw std::invalid_argument("unknown option " + a +
                                    " (usage: hexapod_bench [--rollouts N] [--rounds R] [--seed S])");
      }
    }
    const std::vector<Gait> list = gaits(rollouts, seed);
    const char* simulators[2] = {"bullet", "mujoco"};
    std::vector<std::unique_ptr<eqd::HexapodTask>> tasks, short_tasks, noisy_tasks, named_tasks;
    for (const char* simulator : simulators) {
      eqd::HexapodConfig c;
      c.simulator = simulator;
      tasks.push_back(std::make_unique<eqd::HexapodTask>(c));
      eqd::HexapodConfig noisy = c;
      noisy.sensor_noise = negligible_noise();
      noisy_tasks.push_back(std::make_unique<eqd::HexapodTask>(noisy));
      eqd::HexapodConfig named = eqd::HexapodConfig::defaults_for("hexapod_sensor_noise");
      named.simulator = simulator;
      named_tasks.push_back(std::make_unique<eqd::HexapodTask>(named));
      c.episode_duration = c.control_step;  // one controller step: the fixed cost dominates
      short_tasks.push_back(std::make_unique<eqd::HexapodTask>(c));
    }
    const std::vector<Gait> few(list.begin() + 5, list.end());
    std::vector<Run> runs(2), briefs(2), noisy_runs(2), named_runs(2);
    const auto keep_best = [](Run& best, Run r, std::size_t round) {
      if (round == 0 || r.cpu_s < best.cpu_s) best = std::move(r);
    };
    for (std::size_t round = 0; round < rounds; ++round) {
      for (std::size_t k = 0; k < 2; ++k) {
        keep_best(runs[k], run(*tasks[k], list), round);
        keep_best(noisy_runs[k], run_noisy(*noisy_tasks[k], list), round);
        keep_best(named_runs[k], run_noisy(*named_tasks[k], list), round);
        keep_best(briefs[k], run(*short_tasks[k], few), round);
      }
    }
    for (std::size_t k = 0; k < 2; ++k) {
      // Per simulated controller step (a noisy walk may end at another step).
      const auto per_step = [](const Run& r) { return r.cpu_s / r.controller_steps; };
      const double off = per_step(runs[k]), on = per_step(noisy_runs[k]), named = per_step(named_runs[k]);
      const std::string base = std::string("hexapod_") + simulators[k];
      const double n = static_cast<double>(list.size());
      figure(base + "_noise_off_rollout_cpu_ms", 1e3 * runs[k].cpu_s / n, "ms");
      figure(base + "_noise_on_rollout_cpu_ms", 1e3 * noisy_runs[k].cpu_s / n, "ms");
      figure(base + "_noise_overhead", 100.0 * (on / off - 1.0), "%");
      figure(base + "_noise_named_rollout_cpu_ms", 1e3 * named_runs[k].cpu_s / n, "ms");
      figure(base + "_noise_named_overhead", 100.0 * (named / off - 1.0), "%");
      std::fprintf(stderr,
                   "%s sensor noise: off %.1f ms, negligible-magnitude %.1f ms (%+.2f %% per controller step), "
                   "hexapod_sensor_noise %.1f ms (%+.2f %%) per rollout\n",
                   simulators[k], 1e3 * runs[k].cpu_s / n, 1e3 * noisy_runs[k].cpu_s / n, 100.0 * (on / off - 1.0),
                   1e3 * named_runs[k].cpu_s / n, 100.0 * (named / off - 1.0));
    }
    for (std::size_t k = 0; k < 2; ++k) {
      const char* simulator = simulators[k];
      const eqd::HexapodConfig& c = tasks[k]->setup().config;
      const Run& full = runs[k];
      const Run& brief = briefs[k];
      const double n = static_cast<double>(list.size());
      const double m = static_cast<double>(few.size());
      const double sub = static_cast<double>(c.substeps());
      // cpu = rollouts x fixed + physics steps x per_step, for the full and the one-step runs.
      const double full_steps = full.controller_steps * sub, brief_steps = brief.controller_steps * sub;
      const double per_step = (full.cpu_s / n - brief.cpu_s / m) / (full_steps / n - brief_steps / m);
      const double fixed = brief.cpu_s / m - per_step * brief_steps / m;
      const double per_full = full.cpu_s / n;
      double terminated = 0;
      for (const HexapodOutcome& o : full.outcomes) terminated += o.terminated ? 1.0 : 0.0;
      const std::string base = std::string("hexapod_") + simulator;
      figure(base + "_rollouts_per_s_per_core", n / full.cpu_s, "rollouts/s");
      figure(base + "_rollouts_per_wall_s", n / full.wall_s, "rollouts/s");
      figure(base + "_rollout_cpu_ms", 1e3 * per_full, "ms");
      figure(base + "_physics_step_us", 1e6 * per_step, "us");
      figure(base + "_setup_per_rollout_us", 1e6 * fixed, "us");
      figure(base + "_realtime_factor", full.controller_steps * c.control_step / full.cpu_s, "x");
      figure(base + "_terminated_share", terminated / n, "share");
      figure(base + "_mean_episode_s", full.controller_steps * c.control_step / n, "s");
      std::fprintf(stderr,
                   "%s: %zu rollouts of up to %.1f s (mean %.2f s, %.0f terminated) in %.2f s CPU (%.2f s wall); "
                   "%.1f us per physics step, %.0f us setup\n",
                   simulator, list.size(), c.episode_duration, full.controller_steps * c.control_step / n, terminated,
                   full.cpu_s, full.wall_s, 1e6 * per_step, 1e6 * fixed);
    }
    figure("hexapod_mujoco_vs_bullet_speed_ratio", runs[0].cpu_s / runs[1].cpu_s, "x");
    std::fprintf(stderr, "(best of %zu rounds per simulator)\n", rounds);

    std::fprintf(stderr, "%-16s %9s %9s %8s %9s %6s   %9s %9s %8s %9s %6s\n", "gait", "bullet x", "y", "yaw", "fitness",
                 "steps", "mujoco x", "y", "yaw", "fitness", "steps");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const HexapodOutcome& b = runs[0].outcomes[i];
      const HexapodOutcome& m = runs[1].outcomes[i];
      if (i < 10)
        std::fprintf(stderr, "%-16s %+9.3f %+9.3f %+8.3f %+9.1f %6llu   %+9.3f %+9.3f %+8.3f %+9.1f %6llu\n",
                     list[i].name.c_str(), b.x, b.y, b.yaw, b.fitness, static_cast<unsigned long long>(b.steps), m.x,
                     m.y, m.yaw, m.fitness, static_cast<unsigned long long>(m.steps));
      if (i < 5)
        for (std::size_t s = 0; s < 2; ++s) {
          const HexapodOutcome& o = runs[s].outcomes[i];
          const std::string base = std::string("hexapod_") + (s ? "mujoco_" : "bullet_") + list[i].name;
          figure(base + "_x", o.x, "m");
          figure(base + "_y", o.y, "m");
          figure(base + "_yaw", o.yaw, "rad");
          figure(base + "_fitness", o.fitness, "rad");
        }
    }
    // Agreement over the random gaits.
    std::vector<double> bx, by, byaw, mx, my, myaw;
    double same_x_sign = 0, dist_sum = 0, err_diff = 0;
    for (std::size_t i = 5; i < list.size(); ++i) {
      const HexapodOutcome& b = runs[0].outcomes[i];
      const HexapodOutcome& m = runs[1].outcomes[i];
      bx.push_back(b.x), by.push_back(b.y), byaw.push_back(b.yaw), mx.push_back(m.x), my.push_back(m.y),
          myaw.push_back(m.yaw);
      same_x_sign += (b.x > 0) == (m.x > 0) ? 1 : 0;
      dist_sum += std::hypot(b.x - m.x, b.y - m.y);
      err_diff += std::abs(b.fitness - m.fitness);
    }
    const double k = static_cast<double>(bx.size());
    figure("hexapod_agreement_x_correlation", correlation(bx, mx), "r");
    figure("hexapod_agreement_y_correlation", correlation(by, my), "r");
    figure("hexapod_agreement_yaw_correlation", correlation(byaw, myaw), "r");
    figure("hexapod_agreement_same_x_direction_share", same_x_sign / k, "share");
    figure("hexapod_agreement_mean_final_position_distance", dist_sum / k, "m");
    figure("hexapod_agreement_mean_abs_fitness_difference", err_diff / k, "rad");
    double travel = 0;
    for (std::size_t i = 0; i < bx.size(); ++i) travel += std::hypot(bx[i], by[i]) / k;
    figure("hexapod_bullet_random_gait_mean_distance", travel, "m");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hexapod_bench: %s\n", e.what());
    return 1;
  }
}
