#pragma once
#include <string>
#include <vector>

#include "extract_qd/core/random.hpp"
#include "extract_qd/core/types.hpp"

namespace eqd {

// Turns parents into one offspring genotype, clipped to the genotype bounds.
class Variation {
 public:
  virtual ~Variation() = default;
  virtual std::string name() const = 0;
  virtual std::size_t parents_per_offspring() const = 0;
  virtual Vector vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const = 0;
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
