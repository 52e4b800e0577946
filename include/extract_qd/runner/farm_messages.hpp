#pragma once
// The evaluation traffic between the optimiser and its workers as plain C++ types (the ROS layer
// converts messages to and from these, nothing else), and its optional authentication: an
// HMAC-SHA256 tag over a canonical encoding of each message's contents under a shared key.
#include <cstdint>
#include <string>
#include <vector>

#include "extract_qd/core/algorithm.hpp"

namespace eqd {

// The version of the evaluation protocol (docs/protocol.md) this optimiser speaks. Workers announce
// theirs in every heartbeat; a worker announcing another version gets no work. Version 2: each
// worker hears its batches on its own topic (request_topic), not on the shared one.
constexpr std::uint32_t kProtocolVersion = 2;

// The topic a worker hears its batches on: `evaluation_requests` under its node name (the worker's
// private `~evaluation_requests`), e.g. /run_a/simulator_1/evaluation_requests. `worker_id` is the
// fully resolved node name the worker announces.
std::string request_topic(const std::string& worker_id);

enum class BatchPurpose : std::uint8_t {
  kWork = 0,   // jobs for the algorithm or a correction
  kCopy = 1,   // extra copies of jobs another worker also has: audits, second opinions
  kProbe = 2,  // a copy for a quarantined worker, to see whether it answers well again (never counted)
};

struct RequestBatch {
  std::string run_id;
  std::string worker;
  std::uint64_t batch_id = 0;
  std::uint64_t generation = 0;
  std::string task;
  BatchPurpose purpose = BatchPurpose::kWork;
  std::vector<Job> jobs;
  std::string signature;  // 32-byte tag, empty when unsigned
};

constexpr std::uint8_t kResultOk = 0;
constexpr std::uint8_t kResultFailed = 1;

struct ReceivedResult {
  std::uint8_t status = kResultOk;  // as sent: anything but kResultOk and kResultFailed is malformed
  EvaluationResult result;          // result.ok mirrors status == kResultOk
};

struct ResultBatch {
  std::string run_id;
  std::string worker;
  std::uint64_t batch_id = 0;
  double compute_time_s = 0.0;
  std::vector<ReceivedResult> results;
  std::string signature;
};

struct Heartbeat {
  std::string worker;
  std::string task;
  double stamp = 0.0;  // the sender's clock (s): a signed heartbeat older than the last one is refused
  std::uint32_t threads = 0;
  std::uint64_t jobs_done = 0;
  std::uint64_t batches_pending = 0;
  std::uint32_t protocol_version = 0;  // 0: not announced (refused)
  std::uint32_t genotype_size = 0;     // genes the worker evaluates; must equal the task's
  std::uint32_t descriptor_size = 0;   // descriptor dimensions it returns; must equal the task's
  std::uint64_t progress_batch = 0;    // the batch it is evaluating now; 0: none
  std::uint64_t progress = 0;          // grows while it makes progress on that batch
  std::string signature;
};

// The bytes a tag covers: every field but the tag, in a fixed order, lengths and values in
// little-endian fixed width, doubles by their bits (so any change of a sample changes the tag).
std::string canonical_bytes(const RequestBatch& request);
std::string canonical_bytes(const ResultBatch& results);
std::string canonical_bytes(const Heartbeat& heartbeat);

// A warning when others than the file's owner may read a key file (empty when only they may).
std::string key_file_warning(const std::string& path);

// A shared secret for HMAC-SHA256 tags. Empty (the default): nothing is signed or checked.
class MessageKey {
 public:
  MessageKey() = default;
  // Reads the key from a file (its bytes, trailing whitespace removed; at least 16 bytes).
  // Throws std::invalid_argument naming `what` (the parameter) and the file.
  static MessageKey from_file(const std::string& path, const std::string& what);
  static MessageKey from_secret(std::string secret);  // tests and benchmarks

  bool enabled() const { return !secret_.empty(); }
  std::string tag(const std::string& bytes) const;  // 32 raw bytes; empty when not enabled
  bool verify(const std::string& bytes, const std::string& tag) const;

  // Without a key nothing is signed or checked, so the canonical bytes are not even built (they
  // copy every genotype and sample of a batch).
  template <typename Message>
  void sign(Message& m) const {
    m.signature.clear();
    if (enabled()) m.signature = tag(canonical_bytes(m));
  }
  template <typename Message>
  bool verify(const Message& m) const {
    return !enabled() || verify(canonical_bytes(m), m.signature);
  }

 private:
  explicit MessageKey(std::string secret) : secret_(std::move(secret)) {}
  std::string secret_;
};

}  // namespace eqd
