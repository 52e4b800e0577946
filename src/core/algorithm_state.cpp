// The optimiser's state between generations, as bytes (what a checkpoint file holds; the file
// itself, with its checksum, is runner/checkpoint.cpp).
#include <sstream>
#include <stdexcept>

#include "extract_qd/core/algorithm.hpp"
#include "extract_qd/core/binary_io.hpp"
#include "extract_qd/core/metrics.hpp"

namespace eqd {

using binary::get;
using binary::put;

void write_metrics_binary(std::ostream& out, const GenerationMetrics& m) {
  put(out, m.generation);
  put(out, m.evaluations);
  put(out, m.illusory_qd_score);
  put(out, m.coverage);
  put(out, m.max_fitness);
  put(out, m.average_samples);
  put(out, m.average_samples_received);
  put(out, m.extracted);
  put(out, m.offspring);
  put(out, m.new_cells);
  put(out, m.new_tops);
}

GenerationMetrics read_metrics_binary(std::istream& in) {
  GenerationMetrics m;
  m.generation = get<std::uint64_t>(in);
  m.evaluations = get<std::uint64_t>(in);
  m.illusory_qd_score = get<double>(in);
  m.coverage = get<double>(in);
  m.max_fitness = get<double>(in);
  m.average_samples = get<double>(in);
  m.average_samples_received = get<double>(in);
  m.extracted = get<std::uint64_t>(in);
  m.offspring = get<std::uint64_t>(in);
  m.new_cells = get<std::uint64_t>(in);
  m.new_tops = get<std::uint64_t>(in);
  return m;
}

namespace {
// Field order must match ExtractQD::read_individual.
void write_individual(std::ostream& out, const Individual& who) {
  put(out, who.id);
  put(out, who.parent_id);
  put(out, who.birth_generation);
  put<std::uint8_t>(out, static_cast<std::uint8_t>((who.challenged ? 1 : 0) | (who.returning_elite ? 2 : 0)));
  put(out, who.required_samples);
  put(out, who.perturbation_seed);
  put(out, who.perturbation_sigma);
  binary::put_vector(out, who.genotype);
  who.samples.write(out);
}

}  // namespace

void SampleBuffer::write(std::ostream& out) const {
  put<std::uint64_t>(out, dimension_);
  put<std::uint64_t>(out, capacity_);
  put<std::uint64_t>(out, count_);
  put<std::uint64_t>(out, next_slot_);
  put<std::uint64_t>(out, received_);
  binary::put_doubles(out, fitness_.data(), fitness_.size());
  binary::put_doubles(out, descriptors_.data(), descriptors_.size());
}

void SampleBuffer::read(std::istream& in) {
  const auto dimension = get<std::uint64_t>(in);
  const auto capacity = get<std::uint64_t>(in);
  if (dimension != dimension_ || capacity != capacity_)
    throw std::invalid_argument("checkpoint sample buffers have dimension " + std::to_string(dimension) +
                                " and capacity " + std::to_string(capacity) + ", this run uses " +
                                std::to_string(dimension_) + " and " + std::to_string(capacity_));
  count_ = get<std::uint64_t>(in);
  next_slot_ = get<std::uint64_t>(in);
  received_ = get<std::uint64_t>(in);
  fitness_ = binary::get_doubles(in);
  descriptors_ = binary::get_doubles(in);
  if (count_ > capacity_ || fitness_.size() != count_ || descriptors_.size() != count_ * dimension_ ||
      next_slot_ >= capacity_ || received_ < count_)
    throw std::runtime_error("checkpoint is damaged (inconsistent sample buffer)");
}

void ExtractQD::write_state(std::ostream& out) const {
  if (open_) throw std::logic_error("cannot checkpoint while generation " + std::to_string(generation_) + " is open");
  put(out, generation_);
  put(out, next_job_id_);
  put(out, first_job_of_generation_);
  put(out, evaluations_);
  std::ostringstream rng_text;
  rng_text << rng_;
  binary::put_string(out, rng_text.str());
  put<std::uint64_t>(out, rejections_.size());
  for (const auto& [status, count] : rejections_) {
    put<std::int32_t>(out, static_cast<std::int32_t>(status));
    put(out, count);
  }
  write_metrics_binary(out, last_metrics_);
  const auto& cells = container_.cells();
  put<std::uint64_t>(out, cells.size());
  for (const auto& cell : cells) {
    put<std::uint64_t>(out, cell.size());
    for (const auto& who : cell) write_individual(out, *who);
  }
  put<std::uint64_t>(out, container_.pending().size());
  for (const auto& who : container_.pending()) write_individual(out, *who);
  write_sequential_state(out);
  put<std::uint8_t>(out, learner_ ? 1 : 0);
  if (learner_) learner_->write_state(out);
}

void ExtractQD::write_sequential_state(std::ostream& out) const {
  put<std::uint8_t>(out, sequential_ ? 1 : 0);
  if (!sequential_) return;
  const auto work = sequential_->carried_work();
  put<std::uint64_t>(out, work.size());
  for (const auto& [phase, who] : work) {
    put<std::uint8_t>(out, phase);
    write_individual(out, *who);
  }
  const auto& phantoms = sequential_->phantoms();
  std::uint64_t nonzero = 0;
  for (std::size_t n : phantoms) nonzero += n > 0 ? 1 : 0;
  put(out, nonzero);
  for (std::size_t c = 0; c < phantoms.size(); ++c) {
    if (phantoms[c] == 0) continue;
    put<std::uint64_t>(out, c);
    put<std::uint64_t>(out, phantoms[c]);
  }
}

void ExtractQD::read_sequential_state(std::istream& in, std::size_t dim) {
  const bool has = get<std::uint8_t>(in) != 0;
  if (has != (sequential_ != nullptr)) throw std::runtime_error("checkpoint is damaged (sequential Adapt-ME state)");
  if (!sequential_) return;
  const auto count = get<std::uint64_t>(in);
  if (count > (1ULL << 32)) throw std::runtime_error("checkpoint is damaged (carried Adapt-ME work)");
  std::vector<std::pair<std::uint8_t, std::unique_ptr<Individual>>> work;
  for (std::uint64_t k = 0; k < count; ++k) {
    const auto phase = get<std::uint8_t>(in);
    work.emplace_back(phase, read_individual(in, dim));
  }
  std::vector<std::size_t> phantoms(container_.cells().size(), 0);
  const auto nonzero = get<std::uint64_t>(in);
  if (nonzero > phantoms.size()) throw std::runtime_error("checkpoint is damaged (phantom slots)");
  for (std::uint64_t k = 0; k < nonzero; ++k) {
    const auto cell = get<std::uint64_t>(in);
    const auto n = get<std::uint64_t>(in);
    if (cell >= phantoms.size() || n == 0 || n + container_.cells()[cell].size() > container_.depth())
      throw std::runtime_error("checkpoint is damaged (phantom slots of cell " + std::to_string(cell) + ")");
    phantoms[cell] = n;
  }
  sequential_->restore(std::move(work), std::move(phantoms));
}

void ExtractQD::read_state(std::istream& in) {
  if (open_ || generation_ != 0 || container_.size() != 0)
    throw std::logic_error("read_state needs a freshly constructed optimiser");
  generation_ = get<std::uint64_t>(in);
  next_job_id_ = get<std::uint64_t>(in);
  first_job_of_generation_ = get<std::uint64_t>(in);
  evaluations_ = get<std::uint64_t>(in);
  std::istringstream rng_text(binary::get_string(in, 1 << 20));
  rng_text >> rng_;
  if (!rng_text) throw std::runtime_error("checkpoint is damaged (random generator state)");
  const auto statuses = get<std::uint64_t>(in);
  if (statuses > 64) throw std::runtime_error("checkpoint is damaged (rejection table)");
  for (std::uint64_t i = 0; i < statuses; ++i) {
    const auto status = static_cast<TellStatus>(get<std::int32_t>(in));
    rejections_[status] = get<std::uint64_t>(in);
  }
  last_metrics_ = read_metrics_binary(in);
  const auto cells = get<std::uint64_t>(in);
  if (cells != container_.cells().size())
    throw std::invalid_argument("checkpoint has " + std::to_string(cells) + " cells, this configuration has " +
                                std::to_string(container_.cells().size()));
  const std::size_t dim = task_.descriptor.dimension();
  for (std::uint64_t c = 0; c < cells; ++c) {
    const auto members = get<std::uint64_t>(in);
    if (members > container_.depth()) throw std::runtime_error("checkpoint is damaged (cell deeper than depth)");
    std::vector<std::unique_ptr<Individual>> cell;
    for (std::uint64_t k = 0; k < members; ++k) cell.push_back(read_individual(in, dim));
    container_.restore_cell(c, std::move(cell));
  }
  const auto pending = get<std::uint64_t>(in);
  if (pending > (1ULL << 32)) throw std::runtime_error("checkpoint is damaged (buffer size)");
  std::vector<std::unique_ptr<Individual>> buffer;
  for (std::uint64_t k = 0; k < pending; ++k) buffer.push_back(read_individual(in, dim));
  container_.restore_pending(std::move(buffer));
  read_sequential_state(in, dim);
  const bool has_learner = get<std::uint8_t>(in) != 0;
  if (has_learner != (learner_ != nullptr))
    throw std::runtime_error(std::string("checkpoint is damaged (") + (has_learner ? "has" : "lacks") +
                             " a policy-gradient learner, this configuration " + (learner_ ? "has" : "lacks") +
                             " one)");
  if (learner_) learner_->read_state(in);
}

std::unique_ptr<Individual> ExtractQD::read_individual(std::istream& in, std::size_t dim) const {
  const auto id = get<std::uint64_t>(in);
  const auto parent = get<std::uint64_t>(in);
  const auto birth = get<std::uint64_t>(in);
  const auto flags = get<std::uint8_t>(in);
  const auto required = get<std::uint64_t>(in);
  const auto perturbation_seed = get<std::uint64_t>(in);
  const auto perturbation_sigma = get<double>(in);
  Vector genotype = binary::get_vector(in);
  if (genotype.size() != task_.genotype.lower.size())
    throw std::invalid_argument("checkpoint genotypes have " + std::to_string(genotype.size()) +
                                " genes, this task has " + std::to_string(task_.genotype.lower.size()));
  auto who = std::make_unique<Individual>(id, std::move(genotype), dim, config_.sample_buffer_size, parent, birth);
  who->challenged = (flags & 1) != 0;
  who->returning_elite = (flags & 2) != 0;
  who->required_samples = required;
  who->perturbation_seed = perturbation_seed;
  who->perturbation_sigma = perturbation_sigma;
  who->samples.read(in);
  who->recompute_estimates(config_.fitness_estimator);
  return who;
}

}  // namespace eqd
