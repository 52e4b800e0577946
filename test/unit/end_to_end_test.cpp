// End to end: EME beats MAP-Elites in corrected QD-score on the arm with fitness noise.
//
// Budget: S = 1024, 300 generations, seeds 1-5, ground-truth corrected archive. Measured on the
// reference machine (Release): ME 238.2 235.5 240.5 234.2 242.9 (mean 238.3), EME 249.9 250.1
// 248.8 238.8 250.5 (mean 247.6); over seeds 0-9 EME won every pair and the means differed by 12.
// ME's illusory QD-score overstates its corrected one by ~70, EME's by ~22.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "extract_qd/runner/experiment.hpp"

namespace eqd {
namespace {

struct Outcome {
  double corrected = 0.0;
  double illusory = 0.0;
  double coverage = 0.0;
  double average_samples = 0.0;
};

Outcome run_one(const std::string& algorithm, std::uint64_t seed, std::uint64_t generations) {
  const Experiment e =
      compose_experiment({"arm_fitness_noise",
                          algorithm,
                          "",
                          {"run.seed=" + std::to_string(seed), "run.generations=" + std::to_string(generations)}});
  ExtractQD qd(e.algorithm, e.task->spec(), e.run.seed);
  Evaluator evaluator(e.task, 1);
  const RunOutput out = run_in_process(e, qd, evaluator);
  return {out.corrected.qd_score, out.history.back().illusory_qd_score, out.corrected.coverage,
          out.history.back().average_samples};
}

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

TEST(EndToEnd, EmeBeatsMeInCorrectedQdScoreOnArmFitnessNoise) {
  const std::vector<std::uint64_t> seeds{1, 2, 3, 4, 5};
  const std::uint64_t generations = 300;
  const std::size_t n = seeds.size();
  std::vector<Outcome> me(n);
  std::vector<Outcome> eme(n);
  // Ten independent runs on two threads (each takes half of the ME and half of the EME runs);
  // every run is deterministic on its own.
  auto work = [&](std::size_t parity) {
    for (std::size_t k = parity; k < 2 * n; k += 2) {
      if (k < n)
        me[k] = run_one("me", seeds[k], generations);
      else
        eme[k - n] = run_one("eme", seeds[k - n], generations);
    }
  };
  std::thread helper(work, 1);
  work(0);
  helper.join();

  std::vector<double> me_qd;
  std::vector<double> eme_qd;
  std::size_t eme_wins = 0;
  for (std::size_t i = 0; i < n; ++i) {
    me_qd.push_back(me[i].corrected);
    eme_qd.push_back(eme[i].corrected);
    eme_wins += eme[i].corrected > me[i].corrected;
    std::cout << "seed " << seeds[i] << ": corrected QD-score ME " << me[i].corrected << " (illusory " << me[i].illusory
              << "), EME " << eme[i].corrected << " (illusory " << eme[i].illusory << ", average samples "
              << eme[i].average_samples << ")\n";
    // Sanity: both runs cover most of the 256 cells, and EME's elites carry several samples.
    EXPECT_GT(me[i].coverage, 0.7);
    EXPECT_GT(eme[i].coverage, 0.7);
    EXPECT_DOUBLE_EQ(me[i].average_samples, 1.0);
    EXPECT_GT(eme[i].average_samples, 3.0);
    // The illusion: ME's single lucky samples inflate its archive far more than EME's medians.
    EXPECT_GT(me[i].illusory - me[i].corrected, 2.0 * (eme[i].illusory - eme[i].corrected));
  }
  std::cout << "mean ME " << mean(me_qd) << ", EME " << mean(eme_qd) << "; median ME " << median(me_qd) << ", EME "
            << median(eme_qd) << "; EME wins " << eme_wins << "/" << n << "\n";
  EXPECT_GT(eme_wins, n / 2) << "EME must win on the majority of seeds";
  EXPECT_GT(mean(eme_qd), mean(me_qd) + 3.0) << "EME must win in the mean by a clear margin";
  EXPECT_GT(median(eme_qd), median(me_qd));
}

}  // namespace
}  // namespace eqd
