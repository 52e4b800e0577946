// An extract_qd task plugin: the noisy Rastrigin function. Everything a task needs is here; the
// last lines register the plugin so that `task.plugin: eqd_task_plugin_example` loads it.
#include <class_loader/register_macro.hpp>

#include <cmath>
#include <random>
#include <stdexcept>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/random.hpp"
#include "extract_qd/tasks/plugin.hpp"

namespace eqd_example {

struct RastriginConfig {
  std::uint64_t dofs = 6;
  double bound = 5.12;
  double fitness_noise = 1.0;
  std::uint64_t cells_per_dimension = 16;
};

// Fitness = -(10 n + sum x_i^2 - 10 cos(2 pi x_i)); descriptor = (x_0, x_1) mapped to [0, 1]^2.
void rastrigin(const eqd::Vector& x, double bound, double& fitness, eqd::Vector& descriptor) {
  double sum = 10.0 * static_cast<double>(x.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) sum += x[i] * x[i] - 10.0 * std::cos(2.0 * M_PI * x[i]);
  fitness = -sum;
  descriptor.resize(2);
  descriptor << 0.5 * (x[0] / bound + 1.0), 0.5 * (x[1] / bound + 1.0);
}

class RastriginTask final : public eqd::Task {
 public:
  explicit RastriginTask(RastriginConfig c) : config_(c) {
    if (c.dofs < 2) throw std::invalid_argument("config key 'task.dofs' must be >= 2 (two genes are the descriptor)");
    if (!(c.bound > 0)) throw std::invalid_argument("config key 'task.bound' must be > 0");
    const auto n = static_cast<Eigen::Index>(c.dofs);
    spec_.name = "noisy_rastrigin";
    spec_.genotype = {eqd::Vector::Constant(n, -c.bound), eqd::Vector::Constant(n, c.bound)};
    spec_.descriptor = {eqd::Vector::Zero(2), eqd::Vector::Ones(2)};
    spec_.cells_per_dimension = {static_cast<int>(c.cells_per_dimension), static_cast<int>(c.cells_per_dimension)};
    // QD-score offset: the worst value the function takes in the domain, plus two noise sds.
    spec_.fitness_offset = static_cast<double>(c.dofs) * (c.bound * c.bound + 20.0) + 2.0 * c.fitness_noise;
  }
  const eqd::TaskSpec& spec() const override { return spec_; }
  std::unique_ptr<eqd::TaskWorker> make_worker() const override;
  bool has_ground_truth() const override { return true; }
  void ground_truth(const eqd::Vector& genotype, double& fitness, eqd::Vector& descriptor) const override {
    rastrigin(spec_.genotype.clip(genotype), config_.bound, fitness, descriptor);
  }
  const RastriginConfig& config() const { return config_; }

 private:
  RastriginConfig config_;
  eqd::TaskSpec spec_;
};

class RastriginWorker final : public eqd::TaskWorker {
 public:
  explicit RastriginWorker(const RastriginTask& task) : task_(task) {}
  eqd::EvaluationResult evaluate(std::uint64_t job_id, const eqd::Vector& genotype, std::uint32_t samples,
                                 std::uint64_t noise_seed) override {
    eqd::EvaluationResult r;
    r.job_id = job_id;
    if (genotype.size() != static_cast<Eigen::Index>(task_.config().dofs) || !genotype.allFinite()) {
      r.ok = false;
      r.error = "noisy_rastrigin: the genotype needs " + std::to_string(task_.config().dofs) + " finite genes";
      return r;
    }
    double fitness = 0.0;
    eqd::Vector descriptor;
    task_.ground_truth(genotype, fitness, descriptor);
    eqd::NoiseRng rng(noise_seed);  // every draw from the job's seed: the same samples on any worker
    std::normal_distribution<double> normal(0.0, 1.0);
    for (std::uint32_t s = 0; s < samples; ++s) {
      r.fitness.push_back(fitness + task_.config().fitness_noise * normal(rng));
      r.descriptors.push_back(descriptor[0]);
      r.descriptors.push_back(descriptor[1]);
    }
    return r;
  }

 private:
  const RastriginTask& task_;
};

std::unique_ptr<eqd::TaskWorker> RastriginTask::make_worker() const { return std::make_unique<RastriginWorker>(*this); }

class ExamplePlugin final : public eqd::TaskPlugin {
 public:
  std::vector<std::string> task_names() const override { return {"noisy_rastrigin"}; }
  std::unique_ptr<eqd::Task> make_task(const YAML::Node& section, const std::string& prefix) const override {
    const eqd::ConfigReader r(section, prefix);
    r.reject_unknown({"name", "dofs", "bound", "fitness_noise", "cells_per_dimension"});
    RastriginConfig c;
    c.dofs = r.count("dofs", c.dofs, 2);
    c.bound = r.real_in("bound", c.bound, 1e-9, 1e9);
    c.fitness_noise = r.real_in("fitness_noise", c.fitness_noise, 0.0, 1e9);
    c.cells_per_dimension = r.count("cells_per_dimension", c.cells_per_dimension, 1);
    return std::make_unique<RastriginTask>(c);
  }
};

}  // namespace eqd_example

CLASS_LOADER_REGISTER_CLASS(eqd_example::ExamplePlugin, eqd::TaskPlugin)
