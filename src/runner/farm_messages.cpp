#include "extract_qd/runner/farm_messages.hpp"

#include <sys/stat.h>

#include <cstring>
#include <fstream>
#include <stdexcept>

#include "extract_qd/runner/digest.hpp"

namespace eqd {

namespace {

class Encoder {
 public:
  explicit Encoder(const char* domain) { text(domain); }
  void u8(std::uint8_t v) { out_.push_back(static_cast<char>(v)); }
  void u32(std::uint32_t v) { fixed(v); }
  void u64(std::uint64_t v) { fixed(v); }
  void f64(double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    fixed(bits);
  }
  void text(const std::string& s) {
    u64(s.size());
    out_.append(s);
  }
  void doubles(const double* v, std::size_t n) {
    u64(n);
    for (std::size_t i = 0; i < n; ++i) f64(v[i]);
  }
  void floats(const std::vector<float>& v) {
    u64(v.size());
    for (float f : v) {
      std::uint32_t bits = 0;
      std::memcpy(&bits, &f, sizeof bits);
      u32(bits);
    }
  }
  std::string take() { return std::move(out_); }

 private:
  template <typename T>
  void fixed(T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i) out_.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
  }
  std::string out_;
};

}  // namespace

std::string canonical_bytes(const RequestBatch& r) {
  Encoder e("extract_qd/EvaluationRequest/2");
  e.text(r.run_id);
  e.text(r.worker);
  e.u64(r.batch_id);
  e.u64(r.generation);
  e.text(r.task);
  e.u8(static_cast<std::uint8_t>(r.purpose));
  e.u64(r.jobs.size());
  for (const Job& j : r.jobs) {
    e.u64(j.id);
    e.u64(j.generation);
    e.doubles(j.genotype.data(), static_cast<std::size_t>(j.genotype.size()));
    e.u32(j.samples);
    e.u64(j.noise_seed);
    e.f64(j.perturbation_sigma);
    e.u8(j.record_transitions ? 1 : 0);
    e.u8(j.noise_free ? 1 : 0);
  }
  return e.take();
}

std::string canonical_bytes(const ResultBatch& b) {
  Encoder e("extract_qd/EvaluationResults/1");
  e.text(b.run_id);
  e.text(b.worker);
  e.u64(b.batch_id);
  e.f64(b.compute_time_s);
  e.u64(b.results.size());
  for (const ReceivedResult& rr : b.results) {
    const EvaluationResult& r = rr.result;
    e.u64(r.job_id);
    e.u8(rr.status);
    e.text(r.error);
    e.doubles(r.fitness.data(), r.fitness.size());
    e.doubles(r.descriptors.data(), r.descriptors.size());
    e.u64(r.trajectories.size());
    for (const Trajectory& t : r.trajectories) {
      e.u32(t.steps);
      e.floats(t.observations);
      e.floats(t.actions);
      e.floats(t.rewards);
      e.u8(t.terminated ? 1 : 0);
    }
  }
  return e.take();
}

std::string request_topic(const std::string& worker_id) { return worker_id + "/evaluation_requests"; }

std::string canonical_bytes(const Heartbeat& h) {
  Encoder e("extract_qd/WorkerStatus/2");
  e.text(h.worker);
  e.text(h.task);
  e.f64(h.stamp);
  e.u32(h.threads);
  e.u64(h.jobs_done);
  e.u64(h.batches_pending);
  e.u32(h.protocol_version);
  e.u32(h.genotype_size);
  e.u32(h.descriptor_size);
  e.u64(h.progress_batch);
  e.u64(h.progress);
  return e.take();
}

std::string key_file_warning(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return {};
  if ((st.st_mode & (S_IRWXG | S_IRWXO)) == 0) return {};
  return "key file '" + path + "' is readable by other users (chmod 600 it): anyone who reads it can sign results";
}

MessageKey MessageKey::from_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument("parameter '" + what + "': cannot read the key file '" + path + "'");
  std::string secret((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!secret.empty() &&
         (secret.back() == '\n' || secret.back() == '\r' || secret.back() == ' ' || secret.back() == '\t'))
    secret.pop_back();
  if (secret.size() < 16)
    throw std::invalid_argument("parameter '" + what + "': the key in '" + path + "' has " +
                                std::to_string(secret.size()) +
                                " bytes; use at least 16 (e.g. head -c 32 /dev/urandom | base64 > " + path + ")");
  return MessageKey(std::move(secret));
}

MessageKey MessageKey::from_secret(std::string secret) {
  if (secret.empty()) throw std::invalid_argument("MessageKey::from_secret: empty key");
  return MessageKey(std::move(secret));
}

std::string MessageKey::tag(const std::string& bytes) const {
  if (!enabled()) return {};
  const Digest d = hmac_sha256(secret_, bytes);
  return std::string(reinterpret_cast<const char*>(d.data()), d.size());
}

bool MessageKey::verify(const std::string& bytes, const std::string& tag) const {
  if (!enabled()) return true;
  if (tag.size() != 32) return false;
  const Digest d = hmac_sha256(secret_, bytes);
  return constant_time_equal(d.data(), d.size(), reinterpret_cast<const std::uint8_t*>(tag.data()), tag.size());
}

}  // namespace eqd
