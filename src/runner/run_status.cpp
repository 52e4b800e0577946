// status.json: how a run ended, for scripts (run_experiment exits with it).
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "extract_qd/runner/experiment.hpp"

namespace eqd {

namespace {
std::string quoted(const std::string& text) {
  std::string out = "\"";
  for (char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof(buffer), "\\u%04x", c);
      out += buffer;
    } else {
      out += c;
    }
  }
  return out + "\"";
}
}  // namespace

bool write_run_status(const std::string& directory, const RunStatus& s) {
  if (directory.empty()) return false;
  try {
    std::filesystem::create_directories(directory);
    const std::string path = directory + "/status.json";
    const std::string tmp = path + ".tmp";
    {
      std::ofstream out(tmp, std::ios::trunc);
      if (!out) return false;
      out << "{\n"
          << "  \"status\": " << quoted(s.status) << ",\n"
          << "  \"exit_code\": " << s.exit_code << ",\n"
          << "  \"reason\": " << quoted(s.reason) << ",\n"
          << "  \"generations_done\": " << s.generations_done << ",\n"
          << "  \"generations\": " << s.generations << ",\n"
          << "  \"program\": " << quoted(s.program) << "\n"
          << "}\n";
      if (!out) return false;
    }
    std::filesystem::rename(tmp, path);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace eqd
