#pragma once
#include <cstdint>
#include <iosfwd>
#include <limits>
#include <vector>

#include "extract_qd/core/types.hpp"

namespace eqd {

enum class FitnessEstimator { kMedian, kMean };

// Every fitness and descriptor sample an individual received, newest kept up to a cap.
class SampleBuffer {
 public:
  SampleBuffer(std::size_t descriptor_dimension, std::size_t capacity);

  void add(double fitness, const double* descriptor);

  std::size_t size() const { return count_; }               // samples held
  std::size_t total_received() const { return received_; }  // including evicted ones
  std::size_t capacity() const { return capacity_; }
  std::size_t descriptor_dimension() const { return dimension_; }

  // Held samples, in no particular order (estimates are order-free).
  const std::vector<double>& fitness_values() const { return fitness_; }
  const double* descriptor_at(std::size_t slot) const { return &descriptors_[slot * dimension_]; }

  void clear();  // no samples, nothing received; keeps its memory

  void write(std::ostream& out) const;
  void read(std::istream& in);  // replaces the contents; dimension and capacity must match

 private:
  std::size_t dimension_;
  std::size_t capacity_;
  std::size_t count_ = 0;
  std::size_t next_slot_ = 0;  // oldest slot once full
  std::size_t received_ = 0;
  std::vector<double> fitness_;
  std::vector<double> descriptors_;  // count_ x dimension_, row-major
};

struct Estimates {
  double fitness = -std::numeric_limits<double>::infinity();  // the configured estimator
  double fitness_median = -std::numeric_limits<double>::infinity();
  double fitness_mean = -std::numeric_limits<double>::infinity();
  Vector descriptor;               // mean of descriptor samples
  double descriptor_spread = 0.0;  // RMS distance of samples to their mean (lower = more reproducible)
};

constexpr std::uint64_t kNoParent = 0;

struct Individual {
  Individual(std::uint64_t id, Vector genotype, std::size_t descriptor_dimension, std::size_t buffer_capacity,
             std::uint64_t parent_id, std::uint64_t birth_generation);

  // Makes this the individual the constructor would build, reusing its memory (the generation
  // loop recycles the members a container drops). A new field must be reset here too
  // (individual_test checks every field against a fresh one).
  void reset(std::uint64_t id, const Vector& genotype, std::size_t descriptor_dimension, std::size_t buffer_capacity,
             std::uint64_t parent_id, std::uint64_t birth_generation);

  std::uint64_t id;
  Vector genotype;
  SampleBuffer samples;
  Estimates estimates;
  std::uint64_t parent_id;
  std::uint64_t birth_generation;
  bool challenged = false;              // Adapt-ME: a newcomer with fewer samples claimed to beat it
  std::uint64_t required_samples = 0;   // Adapt-ME: a deferred challenger waits for this many samples
  bool returning_elite = false;         // Adapt-ME: re-evaluated grid elite, re-inserted before challengers
  std::uint64_t perturbation_seed = 0;  // ARIA: noise seed of the first evaluation (its directions)
  double perturbation_sigma = 0.0;      // ARIA: its perturbation size; 0 = unperturbed samples

  void recompute_estimates(FitnessEstimator estimator);
};

double median_of(const std::vector<double>& samples);

}  // namespace eqd
