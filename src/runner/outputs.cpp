// metrics.csv, summary.json, corrected_archive.csv and archive.csv: the files every run leaves behind.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "extract_qd/runner/experiment.hpp"

namespace eqd {

namespace {

// JSON and CSV numbers at round-trip precision; JSON has no NaN, so non-finite values are null.
std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

// Round-trip precision: archives of two runs compare equal as text exactly when they are equal.
std::string exact(double v) {
  if (!std::isfinite(v)) return "nan";
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.17g", v);
  return buffer;
}

std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string int_list(const std::vector<int>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + std::to_string(values[i]);
  return out + "]";
}

std::string number_list(const Vector& values) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < values.size(); ++i) out += (i ? ", " : "") + number(values[i]);
  return out + "]";
}

std::ofstream open_for_write(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write '" + path + "'");
  return out;
}

}  // namespace

void write_archive_csv(const std::string& path, const GridContainer& container) {
  std::ofstream csv = open_for_write(path);
  const std::size_t ddim = container.geometry().dimension();
  csv << "cell,depth_rank,id,parent_id,birth_generation,fitness,fitness_median,fitness_mean";
  for (std::size_t d = 0; d < ddim; ++d) csv << ",descriptor_" << d;
  csv << ",descriptor_spread,samples,genotype\n";
  for (std::size_t c = 0; c < container.cells().size(); ++c) {
    const auto& cell = container.cells()[c];
    for (std::size_t rank = 0; rank < cell.size(); ++rank) {
      const Individual& who = *cell[rank];
      csv << c << ',' << rank << ',' << who.id << ',' << who.parent_id << ',' << who.birth_generation << ','
          << exact(who.estimates.fitness) << ',' << exact(who.estimates.fitness_median) << ','
          << exact(who.estimates.fitness_mean);
      for (Eigen::Index d = 0; d < who.estimates.descriptor.size(); ++d)
        csv << ',' << exact(who.estimates.descriptor[d]);
      csv << ',' << exact(who.estimates.descriptor_spread) << ',' << who.samples.total_received() << ',';
      for (Eigen::Index g = 0; g < who.genotype.size(); ++g) csv << (g ? " " : "") << exact(who.genotype[g]);
      csv << '\n';
    }
  }
}

void write_outputs(const std::string& directory, const Experiment& experiment, const ExtractQD& algorithm,
                   const RunOutput& output) {
  std::filesystem::create_directories(directory);
  {
    std::ofstream csv = open_for_write(directory + "/metrics.csv");
    csv << "generation,evaluations,illusory_qd_score,coverage,max_fitness,average_samples,average_samples_received,"
           "extracted,offspring,elapsed_s\n";
    for (std::size_t i = 0; i < output.history.size(); ++i) {
      const GenerationMetrics& m = output.history[i];
      csv << m.generation << ',' << m.evaluations << ',' << number(m.illusory_qd_score) << ',' << number(m.coverage)
          << ',' << number(m.max_fitness) << ',' << number(m.average_samples) << ','
          << number(m.average_samples_received) << ',' << m.extracted << ',' << m.offspring << ','
          << number(output.elapsed_s[i]) << '\n';
    }
  }
  {
    std::ofstream csv = open_for_write(directory + "/corrected_archive.csv");
    const std::size_t ddim = experiment.task->spec().descriptor.dimension();
    const std::size_t gdim = experiment.task->spec().genotype.dimension();
    csv << "cell,id,fitness";
    for (std::size_t d = 0; d < ddim; ++d) csv << ",descriptor_" << d;
    csv << ",illusory_fitness";
    for (std::size_t d = 0; d < ddim; ++d) csv << ",illusory_descriptor_" << d;
    csv << ",samples";
    for (std::size_t g = 0; g < gdim; ++g) csv << ",gene_" << g;
    csv << '\n';
    for (const CorrectedElite& e : output.corrected.elites) {
      csv << e.cell << ',' << e.id << ',' << number(e.fitness);
      for (Eigen::Index d = 0; d < e.descriptor.size(); ++d) csv << ',' << number(e.descriptor[d]);
      csv << ',' << number(e.illusory_fitness);
      for (Eigen::Index d = 0; d < e.illusory_descriptor.size(); ++d) csv << ',' << number(e.illusory_descriptor[d]);
      csv << ',' << e.samples;
      for (Eigen::Index g = 0; g < e.genotype.size(); ++g) csv << ',' << number(e.genotype[g]);
      csv << '\n';
    }
  }
  write_archive_csv(directory + "/archive.csv", algorithm.container());
  {
    const GenerationMetrics last = output.history.empty() ? GenerationMetrics{} : output.history.back();
    const Budget& b = algorithm.budget();
    const GridGeometry& geometry = algorithm.container().geometry();
    std::ofstream json = open_for_write(directory + "/summary.json");
    json << "{\n"
         << "  \"algorithm\": " << quoted(experiment.algorithm.name) << ",\n"
         << "  \"task\": " << quoted(experiment.task->spec().name) << ",\n"
         << "  \"seed\": " << experiment.run.seed << ",\n"
         << "  \"generations\": " << algorithm.generation() << ",\n"
         << "  \"evaluations\": " << algorithm.evaluations() << ",\n"
         << "  \"sampling_size\": " << b.sampling_size << ",\n"
         << "  \"samples_per_offspring\": " << b.samples_per_offspring << ",\n"
         << "  \"offspring_per_generation\": " << b.offspring << ",\n"
         << "  \"max_extracts_per_generation\": " << b.max_extracts << ",\n"
         << "  \"depth\": " << experiment.algorithm.depth << ",\n"
         << "  \"cells\": " << algorithm.container().geometry().num_cells() << ",\n"
         << "  \"cells_per_dimension\": " << int_list(geometry.cells_per_dimension()) << ",\n"
         << "  \"descriptor_lower\": " << number_list(geometry.bounds().lower) << ",\n"
         << "  \"descriptor_upper\": " << number_list(geometry.bounds().upper) << ",\n"
         << "  \"corrected_with\": "
         << quoted(experiment.task->has_ground_truth() || experiment.task->evaluators_have_ground_truth()
                       ? "ground_truth"
                       : std::to_string(experiment.run.reevaluations) + "_reevaluations")
         << ",\n"
         << "  \"corrected_qd_score\": " << number(output.corrected.qd_score) << ",\n"
         << "  \"corrected_coverage\": " << number(output.corrected.coverage) << ",\n"
         << "  \"corrected_max_fitness\": " << number(output.corrected.max_fitness) << ",\n"
         << "  \"illusory_qd_score\": " << number(last.illusory_qd_score) << ",\n"
         << "  \"illusory_coverage\": " << number(last.coverage) << ",\n"
         << "  \"illusory_max_fitness\": " << number(last.max_fitness) << ",\n"
         << "  \"average_samples\": " << number(last.average_samples) << ",\n"
         << "  \"average_samples_received\": " << number(last.average_samples_received) << ",\n"
         << "  \"fitness_offset\": " << number(experiment.task->spec().fitness_offset) << ",\n"
         << "  \"rejected_results\": " << output.rejected_results << ",\n"
         << "  \"optimisation_s\": " << number(output.optimisation_s) << ",\n";
    if (output.optimizer_busy_s >= 0.0) json << "  \"optimizer_busy_s\": " << number(output.optimizer_busy_s) << ",\n";
    if (output.optimizer_cpu_s >= 0.0) json << "  \"optimizer_cpu_s\": " << number(output.optimizer_cpu_s) << ",\n";
    json << "  \"correction_s\": " << number(output.correction_s) << "\n"
         << "}\n";
  }
}

}  // namespace eqd
