#include "extract_qd/core/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace eqd {

GenerationMetrics illusory_metrics(const GridContainer& container, double fitness_offset) {
  GenerationMetrics m;
  double held = 0.0;
  double received = 0.0;
  double best = -std::numeric_limits<double>::infinity();
  std::size_t filled = 0;
  for (std::size_t c = 0; c < container.cells().size(); ++c) {
    const Individual* top = container.top(c);
    if (!top) continue;
    ++filled;
    m.illusory_qd_score += top->estimates.fitness + fitness_offset;
    best = std::max(best, top->estimates.fitness);
    held += static_cast<double>(top->samples.size());
    received += static_cast<double>(top->samples.total_received());
  }
  m.coverage = static_cast<double>(filled) / static_cast<double>(container.geometry().num_cells());
  m.max_fitness = filled ? best : std::nan("");
  m.average_samples = filled ? held / static_cast<double>(filled) : 0.0;
  m.average_samples_received = filled ? received / static_cast<double>(filled) : 0.0;
  return m;
}

void median_estimate(const std::vector<double>& fitness, const std::vector<double>& descriptors, std::size_t dimension,
                     double& fitness_out, Vector& descriptor_out) {
  fitness_out = median_of(fitness);
  const std::size_t n = fitness.size();
  descriptor_out.resize(static_cast<Eigen::Index>(dimension));
  std::vector<double> column(n);
  for (std::size_t d = 0; d < dimension; ++d) {
    for (std::size_t s = 0; s < n; ++s) column[s] = descriptors[s * dimension + d];
    descriptor_out[static_cast<Eigen::Index>(d)] = median_of(column);
  }
}

std::vector<CorrectedEntry> top_layer_entries(const GridContainer& container) {
  std::vector<CorrectedEntry> out;
  out.reserve(container.filled_cells());
  for (std::size_t c = 0; c < container.cells().size(); ++c) {
    const Individual* top = container.top(c);
    if (!top) continue;
    CorrectedEntry e;
    e.id = top->id;
    e.genotype = top->genotype;
    e.illusory_fitness = top->estimates.fitness;
    e.illusory_descriptor = top->estimates.descriptor;
    e.samples = top->samples.total_received();
    out.push_back(std::move(e));
  }
  return out;
}

CorrectedArchive build_corrected_archive(const std::vector<CorrectedEntry>& entries, const GridGeometry& geometry,
                                         double fitness_offset) {
  // Depth 1, fitness rank; ties keep the entry seen first (entries come in ascending cell order).
  std::vector<const CorrectedEntry*> best(geometry.num_cells(), nullptr);
  for (const CorrectedEntry& e : entries) {
    if (!std::isfinite(e.fitness) || !e.descriptor.allFinite()) continue;
    const std::size_t cell = geometry.cell_of(e.descriptor);
    if (!best[cell] || e.fitness > best[cell]->fitness) best[cell] = &e;
  }
  CorrectedArchive out;
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t cell = 0; cell < best.size(); ++cell) {
    const CorrectedEntry* e = best[cell];
    if (!e) continue;
    out.elites.push_back(
        {cell, e->id, e->fitness, e->descriptor, e->illusory_fitness, e->illusory_descriptor, e->samples, e->genotype});
    out.qd_score += e->fitness + fitness_offset;
    top = std::max(top, e->fitness);
  }
  out.coverage = static_cast<double>(out.elites.size()) / static_cast<double>(geometry.num_cells());
  out.max_fitness = out.elites.empty() ? std::nan("") : top;
  return out;
}

}  // namespace eqd
