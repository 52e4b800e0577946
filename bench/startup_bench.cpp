// eqd_run's start-up: wall time and peak resident memory of whole, tiny runs (issue 16), and the
// number of shared libraries it loads.
//
//   startup_bench [--eqd-run PATH] [--baseline PATH] [--repeats N]
//
// Each case is one eqd_run process with a budget so small that loading, configuration and
// writing the outputs are nearly all it does (the arm: one generation of 64 evaluations, ground
// truth for the correction; the walker: one generation of 8 rollouts, one re-evaluation each).
// A case runs N times (default 10); its time figures are the fastest run's wall time and the least
// CPU time (user + system; the steadier one when the cores are contended), its memory figure the
// largest peak RSS (ru_maxrss of the child). With
// --baseline, another build's eqd_run (e.g. main's) runs beside each run of ours, alternating, and
// `_vs_baseline_` figures give ours / baseline from the same minutes of the same machine.
// `pga_me` on the walker is there for comparison: the only preset family that loads libtorch.
// stdout gets `figure <name> <value> <unit>` lines (bench/README.md), stderr a table.
#include <limits.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

void figure(const std::string& name, double value, const char* unit) {
  std::printf("figure %s %.6g %s\n", name.c_str(), value, unit);
}

struct Case {
  std::string name;
  std::vector<std::string> arguments;  // after the eqd_run path; --output is appended
};

std::vector<Case> cases() {
  const std::vector<std::string> arm{
      "--task", "arm_fitness_noise", "--generations", "1", "--sampling-size", "64", "--threads", "1", "--quiet"};
  const std::vector<std::string> walker{"--task",          "walker", "--generations", "1", "--sampling-size", "8",
                                        "--reevaluations", "1",      "--threads",     "1", "--quiet"};
  auto with = [](std::vector<std::string> base, const std::string& preset) {
    base.insert(base.end(), {"--algorithm", preset});
    return base;
  };
  return {{"arm_me", with(arm, "me")},
          {"arm_eme", with(arm, "eme")},
          {"walker_me", with(walker, "me")},
          {"walker_pga_me", with(walker, "pga_me")}};
}

struct Sample {
  double wall_ms;
  double cpu_ms;  // user + system of the child: steadier than wall time when cores are contended
  double peak_rss_mb;
};

// Runs `program arguments... --output DIR` with stdout and stderr discarded.
Sample run_once(const std::string& program, std::vector<std::string> arguments, const std::string& output) {
  arguments.insert(arguments.end(), {"--output", output});
  std::vector<char*> argv{const_cast<char*>(program.c_str())};
  for (std::string& a : arguments) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::fflush(nullptr);  // else the child's freopen writes our buffered figure lines a second time
  const auto start = std::chrono::steady_clock::now();
  const pid_t child = fork();
  if (child < 0) throw std::runtime_error("fork failed");
  if (child == 0) {
    if (!freopen("/dev/null", "w", stdout) || !freopen("/dev/null", "w", stderr)) _exit(126);
    execv(program.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  if (wait4(child, &status, 0, &usage) != child) throw std::runtime_error("wait4 failed");
  const double wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string line = program;
    for (const std::string& a : arguments) line += " " + a;
    throw std::runtime_error("failed (status " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                             "): " + line);
  }
  auto ms = [](const timeval& t) {
    return 1e3 * static_cast<double>(t.tv_sec) + 1e-3 * static_cast<double>(t.tv_usec);
  };
  return {wall_ms, ms(usage.ru_utime) + ms(usage.ru_stime), static_cast<double>(usage.ru_maxrss) / 1024.0};  // KiB
}

// Shared libraries the dynamic loader maps for `program` (ldd's lines with a library, the vDSO
// and the loader itself included, as `ldd | wc -l` counts them).
int shared_libraries(const std::string& program) {
  FILE* pipe = popen(("ldd '" + program + "' 2>/dev/null").c_str(), "r");
  if (!pipe) return -1;
  int count = 0;
  char line[4096];
  while (std::fgets(line, sizeof line, pipe)) ++count;
  return pclose(pipe) == 0 ? count : -1;
}

std::string beside_this_program(const std::string& name) {
  char self[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) return name;
  std::string path(self, static_cast<std::size_t>(n));
  return path.substr(0, path.rfind('/') + 1) + name;
}

struct Summary {
  double best_ms = 1e300;
  double best_cpu_ms = 1e300;
  double peak_mb = 0.0;
  void add(const Sample& s) {
    best_ms = std::min(best_ms, s.wall_ms);
    best_cpu_ms = std::min(best_cpu_ms, s.cpu_ms);
    peak_mb = std::max(peak_mb, s.peak_rss_mb);
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string ours = beside_this_program("eqd_run");
  std::string baseline;
  int repeats = 10;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(flag + " needs a value");
      return argv[++i];
    };
    if (flag == "--eqd-run")
      ours = value();
    else if (flag == "--baseline")
      baseline = value();
    else if (flag == "--repeats")
      repeats = std::max(1, std::atoi(value().c_str()));
    else {
      std::fprintf(stderr, "startup_bench: unknown option %s\n", flag.c_str());
      return 2;
    }
  }
  char scratch_template[] = "/tmp/eqd_startup_bench_XXXXXX";
  if (!mkdtemp(scratch_template)) {
    std::perror("startup_bench: mkdtemp");
    return 1;
  }
  const std::string scratch = scratch_template;
  int status = 0;
  try {
    const int libraries = shared_libraries(ours);
    figure("eqd_run_shared_libraries", libraries, "libraries");
    if (!baseline.empty()) figure("eqd_run_shared_libraries_baseline", shared_libraries(baseline), "libraries");
    std::fprintf(stderr, "%-16s %10s %10s %10s %12s %12s %12s\n", "case", "best ms", "cpu ms", "peak MB", "baseline ms",
                 "baseline cpu", "baseline MB");
    for (const Case& c : cases()) {
      Summary mine, theirs;
      for (int r = 0; r < repeats; ++r) {
        mine.add(run_once(ours, c.arguments, scratch + "/ours"));
        if (!baseline.empty()) theirs.add(run_once(baseline, c.arguments, scratch + "/baseline"));
      }
      std::fprintf(stderr, "%-16s %10.1f %10.1f %10.1f", c.name.c_str(), mine.best_ms, mine.best_cpu_ms, mine.peak_mb);
      if (!baseline.empty())
        std::fprintf(stderr, " %12.1f %12.1f %12.1f", theirs.best_ms, theirs.best_cpu_ms, theirs.peak_mb);
      std::fprintf(stderr, "\n");
      figure("startup_" + c.name + "_ms", mine.best_ms, "ms");
      figure("startup_" + c.name + "_cpu_ms", mine.best_cpu_ms, "ms");
      figure("startup_" + c.name + "_peak_rss_mb", mine.peak_mb, "MB");
      if (!baseline.empty()) {
        figure("startup_" + c.name + "_baseline_ms", theirs.best_ms, "ms");
        figure("startup_" + c.name + "_baseline_cpu_ms", theirs.best_cpu_ms, "ms");
        figure("startup_" + c.name + "_baseline_peak_rss_mb", theirs.peak_mb, "MB");
        figure("startup_" + c.name + "_vs_baseline_time_ratio", mine.best_ms / theirs.best_ms, "ratio");
        figure("startup_" + c.name + "_vs_baseline_cpu_ratio", mine.best_cpu_ms / theirs.best_cpu_ms, "ratio");
        figure("startup_" + c.name + "_vs_baseline_rss_ratio", mine.peak_mb / theirs.peak_mb, "ratio");
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "startup_bench: %s\n", e.what());
    status = 1;
  }
  std::error_code ignored;
  std::filesystem::remove_all(scratch, ignored);
  return status;
}
