#pragma once
// The algorithm's and the run's configuration as plain structs, free of YAML: reading them from
// YAML (every error naming the offending key) is core/config_yaml.hpp's.
#include <cstdint>
#include <string>
#include <vector>

#include "extract_qd/core/individual.hpp"

namespace eqd {

// PGA-ME's policy-gradient variation with TD3 (variation type `pga`). Defaults are QDax's
// PGAMEConfig (Chalumeau et al. 2023), which follow Nilsson & Cully 2021 and TD3 (Fujimoto et al.
// 2018); README.md "Configuration keys" lists them with their sources.
struct PolicyGradientConfig {
  double proportion_ga = 0.5;                       // share of offspring made by iso+line-DD
  bool inject_greedy_actor = true;                  // one offspring per generation is the greedy actor
  std::uint64_t replay_buffer_size = 1000000;       // transitions kept, oldest dropped
  std::uint64_t batch_size = 256;                   // transitions per gradient step
  std::vector<int> critic_hidden_layers{256, 256};  // ReLU layers of each critic
  double critic_learning_rate = 3e-4;               // Adam, both critics
  double greedy_learning_rate = 3e-4;               // Adam, the greedy actor
  double policy_learning_rate = 1e-3;               // Adam, each policy-gradient offspring (fresh moments)
  double discount = 0.99;
  double soft_tau_update = 0.005;             // target <- tau x online + (1 - tau) x target
  double policy_noise = 0.2;                  // target policy smoothing: sd of the action noise
  double noise_clip = 0.5;                    // ... clipped to +-noise_clip
  std::uint64_t policy_delay = 2;             // critic steps per greedy-actor and target update
  std::uint64_t critic_training_steps = 300;  // per generation
  std::uint64_t pg_training_steps = 100;      // per policy-gradient offspring
  double reward_scaling = 1.0;
  std::uint64_t threads = 1;  // torch/OpenBLAS threads (process-wide); bits differ per value
};

struct VariationConfig {
  std::string type = "iso_line_dd";      // gaussian | iso_line_dd | polynomial | aria_nes | pga
  double sigma = 0.05;                   // gaussian
  double sigma_iso = 0.005;              // iso_line_dd
  double sigma_line = 0.05;              // iso_line_dd
  double eta = 20.0;                     // polynomial: distribution index
  double proportion = 1.0;               // polynomial: probability that a gene mutates
  double perturbation = 0.02;            // aria_nes: standard deviation of the perturbation samples
  double learning_rate = 0.002;          // aria_nes: step size of the NES update
  PolicyGradientConfig policy_gradient;  // pga (its iso+line-DD share uses sigma_iso, sigma_line)
};

struct OrderingConfig {
  double fitness_weight = 1.0;                   // weighted
  double reproducibility_weight = 1.0;           // weighted
  double delta_fitness = 0.0;                    // delta
  double delta_reproducibility = 0.0;            // delta
  std::string seniority_replacement = "oldest";  // seniority: oldest (Deep-Grid) | random
  std::uint64_t gate = 4;                        // sample_gated: samples counted at most
  bool gate_descriptor_noise_only = false;       // sample_gated: gate only uncertain descriptors
};

struct ExtractionConfig {
  // none | random_exponential | whole_container | adaptive (Adapt-ME, parallel form) |
  // adaptive_sequential (Adapt-ME as Justesen et al. ran it, one decision after another)
  std::string type = "none";
  double proportion = 0.25;           // random_exponential, uncertainty: share of sampling_size
  double floor_weight = 0.05;         // uncertainty: weight every slot gets, however certain
  std::uint64_t max_extracts = 2048;  // random_exponential: cap on the share; adaptive: cap per generation
  // adaptive_sequential, departures of the authors' code from the paper (both off by default):
  bool emptied_slots_count_as_full = false;  // re-evaluated cells keep their emptied slots as full 500-sample slots
  bool resample_full_elites = true;          // false: an elite whose buffer is full is never re-sampled
};

struct AlgorithmConfig {
  std::string name = "custom";
  std::uint64_t sampling_size = 1024;
  std::uint64_t samples = 1;  // N, samples of a new offspring's first evaluation
  std::uint64_t depth = 1;
  std::string depth_ordering = "fitness";  // type; parameters in `ordering`
  OrderingConfig ordering;
  std::string selection = "uniform";
  VariationConfig variation;
  ExtractionConfig extraction;
  FitnessEstimator fitness_estimator = FitnessEstimator::kMean;  // authors' main.py default "Average"
  std::uint64_t sample_buffer_size = 500;
};

struct RunConfig {
  std::uint64_t seed = 0;
  std::uint64_t generations = 1000;
  std::uint64_t reevaluations = 512;
  std::uint64_t threads = 0;  // 0: every core
  std::string output = "output";
  std::uint64_t checkpoint_every = 0;  // generations between checkpoints; 0 = never
  std::string resume_from;             // checkpoint file to continue from; empty = fresh start
};

}  // namespace eqd
