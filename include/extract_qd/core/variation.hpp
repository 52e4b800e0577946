#pragma once
#include <string>
#include <vector>

#include "extract_qd/core/random.hpp"
#include "extract_qd/core/types.hpp"

namespace eqd {

class GridContainer;
struct Individual;

// Turns parents into one offspring genotype, clipped to the genotype bounds.
class Variation {
 public:
  virtual ~Variation() = default;
  virtual std::string name() const = 0;
  virtual std::size_t parents_per_offspring() const = 0;
  virtual Vector vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const = 0;
  // What the algorithm calls: variations that need the parents' samples (ARIA) override it; the
  // others vary the genotypes.
  virtual Vector vary_individuals(const std::vector<const Individual*>& parents, const GridContainer& container,
                                  const Bounds& bounds, Rng& rng) const;
  // > 0: offspring are evaluated with perturbation sampling of this size (see Job).
  virtual double perturbation_sigma() const { return 0.0; }
};

// x + N(0, sigma^2 I)
class GaussianVariation final : public Variation {
 public:
  explicit GaussianVariation(double sigma);
  std::string name() const override { return "gaussian"; }
  std::size_t parents_per_offspring() const override { return 1; }
  Vector vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const override;
  double sigma() const { return sigma_; }

 private:
  double sigma_;
};

// Iso+line-DD (Vassiliades & Mouret 2018): x1 + sigma_iso N(0, I) + sigma_line N(0, 1) (x2 - x1)
class IsoLineDDVariation final : public Variation {
 public:
  IsoLineDDVariation(double sigma_iso, double sigma_line);
  std::string name() const override { return "iso_line_dd"; }
  std::size_t parents_per_offspring() const override { return 2; }
  Vector vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const override;

 private:
  double sigma_iso_;
  double sigma_line_;
};

// ARIA's natural-evolution-strategy step (Grillotti et al. 2023), in the Extract-QD form: each
// offspring is evaluated on N perturbations genotype + sigma * eps_s; the child of a parent moves
// along sum_s u_s eps_s, u_s the centred ranks of the parent's samples: samples landing in the
// target cell rank by fitness, above every sample outside it, which ranks by closeness to the
// cell's centre. The target is a random empty neighbour of the parent's cell when it has one
// (the edge of the archive grows), else its own cell (fitness under a reproducibility constraint).
class AriaNesVariation final : public Variation {
 public:
  AriaNesVariation(double perturbation, double learning_rate);
  std::string name() const override { return "aria_nes"; }
  std::size_t parents_per_offspring() const override { return 1; }
  Vector vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const override;
  Vector vary_individuals(const std::vector<const Individual*>& parents, const GridContainer& container,
                          const Bounds& bounds, Rng& rng) const override;
  double perturbation_sigma() const override { return sigma_; }
  // The step of one parent towards `target_cell`: learning_rate / (n sigma) * sum_s u_s eps_s.
  Vector step(const Individual& parent, const GridContainer& container, std::size_t target_cell) const;

 private:
  double sigma_;
  double learning_rate_;
};

// Bounded polynomial mutation (Deb & Goyal 1996): each gene mutates with probability
// `proportion`, with a spread set by the distribution index `eta` (larger = smaller steps).
class PolynomialVariation final : public Variation {
 public:
  PolynomialVariation(double eta, double proportion);
  std::string name() const override { return "polynomial"; }
  std::size_t parents_per_offspring() const override { return 1; }
  Vector vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const override;

 private:
  double eta_;
  double proportion_;
};

}  // namespace eqd
