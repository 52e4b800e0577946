#pragma once
// Checkpoints taken between generations: everything needed to continue a run to the same archive.
#include <cstdint>
#include <string>
#include <vector>

#include "extract_qd/core/algorithm.hpp"

namespace eqd {

struct CheckpointHistory {
  std::vector<GenerationMetrics> metrics;
  std::vector<double> elapsed_s;
  std::uint64_t rejected_results = 0;
};

// `fingerprint` identifies the configuration (algorithm + task sections); a checkpoint only
// loads into a run with the same fingerprint. Writes to path.tmp then renames, so a crash
// mid-write never leaves a truncated checkpoint under `path`. The file ends with the SHA-256 of
// every byte before it (format 6).
void save_checkpoint(const std::string& path, const ExtractQD& algorithm, const CheckpointHistory& history,
                     const std::string& fingerprint);
// `algorithm` must be freshly constructed from the same configuration. The checksum is verified
// before anything is read, so any damaged byte throws std::runtime_error "... is damaged: ..."
// (and leaves `algorithm` untouched); an intact file of another configuration or format version
// throws std::invalid_argument.
void load_checkpoint(const std::string& path, ExtractQD& algorithm, CheckpointHistory& history,
                     const std::string& fingerprint);

}  // namespace eqd
