#include "extract_qd/tasks/arm.hpp"

#include <cmath>
#include <stdexcept>

#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/random.hpp"

namespace eqd {

ArmConfig ArmConfig::defaults_for(const std::string& task_name) {
  ArmConfig c;
  c.name = task_name;
  if (task_name == "arm_fitness_noise") {
    c.fitness_noise = 0.1;
    c.descriptor_noise = 0.0;
    c.fitness_offset = 1.2;
  } else if (task_name == "arm_descriptor_noise") {
    c.fitness_noise = 0.0;
    c.descriptor_noise = 0.01;  // the paper's detailed task table
    c.fitness_offset = 1.0;
  } else if (task_name == "arm_descriptor_noise_005") {
    c.fitness_noise = 0.0;
    c.descriptor_noise = 0.05;  // the level an authors' plotting script labels "Arm Desc Noise"
    c.fitness_offset = 1.0;
  } else {
    throw std::invalid_argument("config key 'task.name': '" + task_name + "' is not an arm task");
  }
  return c;
}

ArmConfig ArmConfig::from_yaml(const YAML::Node& node, const std::string& prefix) {
  ConfigReader r(node, prefix);
  r.reject_unknown({"name", "dofs", "fitness_noise", "descriptor_noise", "cells_per_dimension", "fitness_offset"});
  ArmConfig c = defaults_for(r.string("name", "arm_fitness_noise"));
  c.dofs = r.count("dofs", c.dofs, 1);
  c.fitness_noise = r.real_in("fitness_noise", c.fitness_noise, 0.0, 1e6);
  c.descriptor_noise = r.real_in("descriptor_noise", c.descriptor_noise, 0.0, 1e6);
  c.cells_per_dimension = r.count("cells_per_dimension", c.cells_per_dimension, 1);
  c.fitness_offset = r.real("fitness_offset", c.fitness_offset);
  return c;
}

void arm_kinematics(const Vector& genes, double& fitness, Vector& descriptor) {
  const Eigen::Index n = genes.size();
  const double link = 1.0 / static_cast<double>(n);
  double angle = 0.0;
  double x = 0.0;
  double y = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    angle += 2.0 * M_PI * genes[i] - M_PI;
    x += link * std::cos(angle);
    y += link * std::sin(angle);
  }
  descriptor.resize(2);
  descriptor << 0.5 * (x + 1.0), 0.5 * (y + 1.0);
  const double mean = genes.mean();
  fitness = -std::sqrt((genes.array() - mean).square().mean());
}

namespace {

class ArmWorker final : public TaskWorker {
 public:
  explicit ArmWorker(const ArmTask& task) : task_(task) {}

  EvaluationResult evaluate(std::uint64_t job_id, const Vector& genotype, std::uint32_t samples,
                            std::uint64_t noise_seed) override {
    EvaluationResult r;
    r.job_id = job_id;
    const ArmConfig& c = task_.config();
    if (static_cast<std::uint64_t>(genotype.size()) != c.dofs) {
      r.ok = false;
      r.error = "arm genotype has " + std::to_string(genotype.size()) + " genes, expected " + std::to_string(c.dofs);
      return r;
    }
    if (!genotype.allFinite()) {
      r.ok = false;
      r.error = "arm genotype has non-finite genes";
      return r;
    }
    double fitness = 0.0;
    task_.spec().genotype.clip_into(genotype, genes_);
    arm_kinematics(genes_, fitness, descriptor_);
    const Vector& descriptor = descriptor_;
    NoiseRng rng(noise_seed);
    std::normal_distribution<double> normal(0.0, 1.0);
    r.fitness.reserve(samples);
    r.descriptors.reserve(static_cast<std::size_t>(samples) * 2);
    for (std::uint32_t s = 0; s < samples; ++s) {
      // Three draws per sample whatever the sigmas, so streams line up across task variants.
      const double nf = normal(rng);
      const double nx = normal(rng);
      const double ny = normal(rng);
      r.fitness.push_back(fitness + c.fitness_noise * nf);
      r.descriptors.push_back(descriptor[0] + c.descriptor_noise * nx);
      r.descriptors.push_back(descriptor[1] + c.descriptor_noise * ny);
    }
    return r;
  }

 private:
  const ArmTask& task_;
  Vector genes_;       // the clipped genotype; kept between jobs, so no allocation per job
  Vector descriptor_;  // noise-free descriptor, likewise
};

}  // namespace

ArmTask::ArmTask(ArmConfig config) : config_(std::move(config)) {
  if (config_.dofs < 1) throw std::invalid_argument("config key 'task.dofs' must be at least 1");
  if (config_.cells_per_dimension < 1)
    throw std::invalid_argument("config key 'task.cells_per_dimension' must be >= 1");
  const auto n = static_cast<Eigen::Index>(config_.dofs);
  spec_.name = config_.name;
  spec_.genotype = {Vector::Zero(n), Vector::Ones(n)};
  spec_.descriptor = {Vector::Zero(2), Vector::Ones(2)};
  spec_.cells_per_dimension = {static_cast<int>(config_.cells_per_dimension),
                               static_cast<int>(config_.cells_per_dimension)};
  spec_.fitness_offset = config_.fitness_offset;
}

namespace {
std::unique_ptr<Task> make_arm(const YAML::Node& section, const std::string& prefix) {
  return std::make_unique<ArmTask>(ArmConfig::from_yaml(section, prefix));
}
const TaskRegistration arm_registration({"arm_fitness_noise", "arm_descriptor_noise", "arm_descriptor_noise_005"},
                                        &make_arm);
}  // namespace

std::unique_ptr<TaskWorker> ArmTask::make_worker() const { return std::make_unique<ArmWorker>(*this); }

void ArmTask::ground_truth(const Vector& genotype, double& fitness, Vector& descriptor) const {
  if (static_cast<std::uint64_t>(genotype.size()) != config_.dofs)
    throw std::invalid_argument("arm genotype has " + std::to_string(genotype.size()) + " genes, expected " +
                                std::to_string(config_.dofs));
  arm_kinematics(spec_.genotype.clip(genotype), fitness, descriptor);
}

}  // namespace eqd
