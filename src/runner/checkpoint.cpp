// Checkpoint files: the optimiser's state (core/algorithm_state.cpp) between a header with the
// configuration's fingerprint and a trailing SHA-256 of every byte.
#include "extract_qd/runner/checkpoint.hpp"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "extract_qd/core/binary_io.hpp"
#include "extract_qd/runner/digest.hpp"

namespace eqd {

using binary::get;
using binary::put;

namespace {
constexpr char kMagic[8] = {'E', 'Q', 'D', 'C', 'K', 'P', 'T', '6'};  // last byte: format version
// Format 6 ends with the SHA-256 of every byte before it.
constexpr std::size_t kChecksumSize = 32;

// Forwards writes to a file and hashes them on the way.
class HashingWriter : public std::streambuf {
 public:
  explicit HashingWriter(std::streambuf* sink) : sink_(sink) {}
  Digest finish() { return hash_.finish(); }

 protected:
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    const char ch = traits_type::to_char_type(c);
    hash_.update(&ch, 1);
    return sink_->sputc(ch);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    hash_.update(s, static_cast<std::size_t>(n));
    return sink_->sputn(s, n);
  }

 private:
  std::streambuf* sink_;
  Sha256Stream hash_;
};

// SHA-256 of the first `size` bytes of `in`, read from its start, with byte `patch_at` (if any)
// read as `patch`.
Digest hash_prefix(std::istream& in, std::uint64_t size, std::uint64_t patch_at = ~0ULL, char patch = 0) {
  in.clear();
  in.seekg(0);
  Sha256Stream hash;
  std::vector<char> chunk(static_cast<std::size_t>(std::min<std::uint64_t>(size, 1 << 20)));
  for (std::uint64_t done = 0; done < size;) {
    const auto n = static_cast<std::size_t>(std::min<std::uint64_t>(chunk.size(), size - done));
    if (!in.read(chunk.data(), static_cast<std::streamsize>(n))) throw std::runtime_error("read error");
    if (patch_at >= done && patch_at < done + n) chunk[patch_at - done] = patch;
    hash.update(chunk.data(), n);
    done += n;
  }
  return hash.finish();
}
constexpr std::uint64_t kEndMarker = 0x454E44454E44454EULL;
}  // namespace

void save_checkpoint(const std::string& path, const ExtractQD& algorithm, const CheckpointHistory& history,
                     const std::string& fingerprint) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream file(tmp, std::ios::binary | std::ios::trunc);
    if (!file) throw std::runtime_error("cannot write checkpoint '" + tmp + "'");
    HashingWriter hashing(file.rdbuf());
    std::ostream out(&hashing);
    out.write(kMagic, sizeof(kMagic));
    binary::put_string(out, fingerprint);
    algorithm.write_state(out);
    put<std::uint64_t>(out, history.metrics.size());
    for (std::size_t i = 0; i < history.metrics.size(); ++i) {
      write_metrics_binary(out, history.metrics[i]);
      put(out, i < history.elapsed_s.size() ? history.elapsed_s[i] : 0.0);
    }
    put(out, history.rejected_results);
    put(out, kEndMarker);
    out.flush();
    const Digest checksum = hashing.finish();
    file.write(reinterpret_cast<const char*>(checksum.data()), static_cast<std::streamsize>(checksum.size()));
    file.flush();
    if (!out || !file) throw std::runtime_error("failed writing checkpoint '" + tmp + "'");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error("cannot move checkpoint into place at '" + path + "'");
}

void load_checkpoint(const std::string& path, ExtractQD& algorithm, CheckpointHistory& history,
                     const std::string& fingerprint) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw std::runtime_error("cannot open checkpoint '" + path + "'");
  const auto damaged = [&](const std::string& why) {
    return std::runtime_error("checkpoint '" + path + "' is damaged: " + why);
  };
  const std::streamoff end = in.tellg();
  if (end < 0) throw damaged("cannot read its size");
  const auto size = static_cast<std::uint64_t>(end);
  // The checksum covers every byte, so it is checked before anything is believed: a flipped bit
  // in a counter or in the fingerprint is damage, not another configuration.
  char magic[sizeof(kMagic)] = {};
  in.seekg(0);
  if (size < sizeof(kMagic) + kChecksumSize || !in.read(magic, sizeof(magic)) ||
      !std::equal(magic, magic + sizeof(magic) - 1, kMagic))
    throw damaged("not an extract_qd checkpoint (" + std::to_string(size) + " bytes, no checkpoint header)");
  const std::uint64_t body = size - kChecksumSize;
  Digest stored{};
  try {
    in.seekg(static_cast<std::streamoff>(body));
    if (!in.read(reinterpret_cast<char*>(stored.data()), static_cast<std::streamsize>(stored.size())))
      throw std::runtime_error("read error");
    const char version = magic[sizeof(magic) - 1];
    const char mine = kMagic[sizeof(kMagic) - 1];
    if (hash_prefix(in, body) != stored) {
      // A damaged version byte, or a file of another format version (which has no such checksum)?
      if (version != mine && hash_prefix(in, body, sizeof(kMagic) - 1, mine) != stored)
        throw std::invalid_argument("checkpoint '" + path + "' has format version " + std::string(1, version) +
                                    ", this build reads version " + std::string(1, mine) +
                                    " (written by another version of extract_qd, or damaged)");
      throw damaged(
          "its SHA-256 checksum does not match its contents (the file changed after it was written: "
          "a bad disk, an interrupted copy, an edit)");
    }
    if (version != mine)  // intact, but another format (a future one with the same trailer)
      throw std::invalid_argument("checkpoint '" + path + "' has format version " + std::string(1, version) +
                                  ", this build reads version " + std::string(1, mine) +
                                  " (written by another version of extract_qd)");
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (what.find("is damaged") != std::string::npos) throw;
    throw damaged(what);
  }
  in.clear();
  in.seekg(static_cast<std::streamoff>(sizeof(kMagic)));
  try {
    const std::string stored_fingerprint = binary::get_string(in);
    if (stored_fingerprint != fingerprint)
      throw std::invalid_argument("checkpoint '" + path +
                                  "' (intact: its checksum matches) was written by a different configuration:\n" +
                                  stored_fingerprint + "\nthis run:\n" + fingerprint);
    algorithm.read_state(in);
    const auto n = get<std::uint64_t>(in);
    if (n != algorithm.generation()) throw std::runtime_error("history length does not match the generation count");
    history = CheckpointHistory{};
    for (std::uint64_t i = 0; i < n; ++i) {
      history.metrics.push_back(read_metrics_binary(in));
      history.elapsed_s.push_back(get<double>(in));
    }
    history.rejected_results = get<std::uint64_t>(in);
    if (get<std::uint64_t>(in) != kEndMarker) throw std::runtime_error("missing end marker");
    if (static_cast<std::uint64_t>(in.tellg()) != body) throw std::runtime_error("bytes after the end marker");
  } catch (const std::runtime_error& e) {
    throw damaged(e.what());
  }
}

}  // namespace eqd
