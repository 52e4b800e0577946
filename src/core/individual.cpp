#include "extract_qd/core/individual.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace eqd {

SampleBuffer::SampleBuffer(std::size_t descriptor_dimension, std::size_t capacity)
    : dimension_(descriptor_dimension), capacity_(capacity) {
  if (capacity_ == 0) throw std::invalid_argument("sample buffer capacity must be at least 1");
}

void SampleBuffer::add(double fitness, const double* descriptor) {
  ++received_;
  if (count_ < capacity_) {
    fitness_.push_back(fitness);
    descriptors_.insert(descriptors_.end(), descriptor, descriptor + dimension_);
    ++count_;
    return;
  }
  // Full: overwrite the oldest sample.
  fitness_[next_slot_] = fitness;
  std::copy(descriptor, descriptor + dimension_, descriptors_.begin() + next_slot_ * dimension_);
  next_slot_ = (next_slot_ + 1) % capacity_;
}

void SampleBuffer::clear() {
  count_ = 0;
  next_slot_ = 0;
  received_ = 0;
  fitness_.clear();
  descriptors_.clear();
}

Individual::Individual(std::uint64_t id_, Vector genotype_, std::size_t descriptor_dimension,
                       std::size_t buffer_capacity, std::uint64_t parent_id_, std::uint64_t birth_generation_)
    : id(id_),
      genotype(std::move(genotype_)),
      samples(descriptor_dimension, buffer_capacity),
      parent_id(parent_id_),
      birth_generation(birth_generation_) {
  estimates.descriptor = Vector::Zero(static_cast<Eigen::Index>(descriptor_dimension));
}

void Individual::reset(std::uint64_t id_, const Vector& genotype_, std::size_t descriptor_dimension,
                       std::size_t buffer_capacity, std::uint64_t parent_id_, std::uint64_t birth_generation_) {
  id = id_;
  genotype = genotype_;  // same length: no allocation
  if (samples.descriptor_dimension() == descriptor_dimension && samples.capacity() == buffer_capacity)
    samples.clear();
  else
    samples = SampleBuffer(descriptor_dimension, buffer_capacity);
  Vector descriptor = std::move(estimates.descriptor);  // keeps its memory
  estimates = Estimates{};
  estimates.descriptor = std::move(descriptor);
  estimates.descriptor.setZero(static_cast<Eigen::Index>(descriptor_dimension));
  parent_id = parent_id_;
  birth_generation = birth_generation_;
  challenged = false;
  required_samples = 0;
  returning_elite = false;
  perturbation_seed = 0;
  perturbation_sigma = 0.0;
}

double median_of(const std::vector<double>& samples) {
  // One or two values (most jobs): no copy; the same arithmetic as the general case below.
  if (samples.size() == 1) return samples[0];
  if (samples.size() == 2) return 0.5 * (std::min(samples[0], samples[1]) + std::max(samples[0], samples[1]));
  if (samples.empty()) return std::nan("");
  std::vector<double> values = samples;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  const double lower = *std::max_element(values.begin(), values.begin() + static_cast<long>(mid));
  return 0.5 * (lower + upper);
}

void Individual::recompute_estimates(FitnessEstimator estimator) {
  const std::size_t n = samples.size();
  if (n == 0) return;
  const auto& f = samples.fitness_values();
  double sum = 0.0;
  for (double v : f) sum += v;
  estimates.fitness_mean = sum / static_cast<double>(n);
  estimates.fitness_median = median_of(f);
  estimates.fitness = estimator == FitnessEstimator::kMedian ? estimates.fitness_median : estimates.fitness_mean;

  const std::size_t dim = samples.descriptor_dimension();
  // Mean taken relative to the first sample: identical samples then give their value exactly and
  // a spread of exactly 0, so reproducibility orderings never decide on rounding noise.
  // Computed in place in estimates.descriptor (no temporary vectors: this runs once per job).
  const Eigen::Map<const Vector> first(samples.descriptor_at(0), static_cast<Eigen::Index>(dim));
  Vector& mean = estimates.descriptor;
  mean.setZero(static_cast<Eigen::Index>(dim));  // the offset from the first sample, summed
  for (std::size_t s = 1; s < n; ++s) {
    mean += Eigen::Map<const Vector>(samples.descriptor_at(s), static_cast<Eigen::Index>(dim)) - first;
  }
  mean = first + mean / static_cast<double>(n);
  double squared = 0.0;
  for (std::size_t s = 0; s < n; ++s) {
    squared +=
        (Eigen::Map<const Vector>(samples.descriptor_at(s), static_cast<Eigen::Index>(dim)) - mean).squaredNorm();
  }
  estimates.descriptor_spread = std::sqrt(squared / static_cast<double>(n));
}

}  // namespace eqd
