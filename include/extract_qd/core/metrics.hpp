#pragma once
#include <cstdint>
#include <iosfwd>
#include <vector>

#include "extract_qd/core/grid.hpp"
#include "extract_qd/core/types.hpp"

namespace eqd {

struct GenerationMetrics {
  std::uint64_t generation = 0;
  std::uint64_t evaluations = 0;   // cumulative, samples counted one by one
  double illusory_qd_score = 0.0;  // sum over top layer of (fitness estimate + offset)
  double coverage = 0.0;           // filled cells / cells
  double max_fitness = 0.0;        // of the top layer (NaN when empty)
  // The paper's Average Samples as the authors' code counts it: samples held in the buffers of
  // top-layer elites (capped at the buffer size), mean (archive_sampling_metrics_manager.py).
  double average_samples = 0.0;
  double average_samples_received = 0.0;  // every sample the top-layer elites received, mean

  std::uint64_t extracted = 0;  // elites re-evaluated this generation
  std::uint64_t offspring = 0;
  std::uint64_t new_cells = 0;
  std::uint64_t new_tops = 0;
};

GenerationMetrics illusory_metrics(const GridContainer& container, double fitness_offset);

// Binary form of a generation's metrics (checkpoints).
void write_metrics_binary(std::ostream& out, const GenerationMetrics& m);
GenerationMetrics read_metrics_binary(std::istream& in);

// One top-layer elite: a copy of what the illusory archive says, plus its corrected
// (ground truth or re-evaluated median) fitness and descriptor.
struct CorrectedEntry {
  std::uint64_t id = 0;
  Vector genotype;
  double illusory_fitness = 0.0;
  Vector illusory_descriptor;
  std::uint64_t samples = 0;
  double fitness = 0.0;  // corrected
  Vector descriptor;     // corrected
};

// The top layer in ascending cell order, corrected values not yet filled in.
std::vector<CorrectedEntry> top_layer_entries(const GridContainer& container);

struct CorrectedElite {
  std::size_t cell;
  std::uint64_t id;
  double fitness;     // corrected
  Vector descriptor;  // corrected
  double illusory_fitness;
  Vector illusory_descriptor;
  std::uint64_t samples;
  Vector genotype;
};

struct CorrectedArchive {
  std::vector<CorrectedElite> elites;  // ascending cell
  double qd_score = 0.0;               // sum of (fitness + offset) over filled cells
  double coverage = 0.0;
  double max_fitness = 0.0;
};

// Inserts the entries into an empty depth-1 fitness-ranked grid of the same geometry.
CorrectedArchive build_corrected_archive(const std::vector<CorrectedEntry>& entries, const GridGeometry& geometry,
                                         double fitness_offset);

// Median over samples of fitness and of each descriptor dimension.
void median_estimate(const std::vector<double>& fitness, const std::vector<double>& descriptors, std::size_t dimension,
                     double& fitness_out, Vector& descriptor_out);

}  // namespace eqd
