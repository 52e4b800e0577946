// Variation operators: offspring genotypes from parents.
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "extract_qd/core/algorithm.hpp"  // perturbation_direction
#include "extract_qd/core/variation.hpp"
#include "extract_qd/core/selection.hpp"  // empty_neighbours
#include "extract_qd/core/config_yaml.hpp"
#include "extract_qd/core/module_registry.hpp"

namespace eqd {

GaussianVariation::GaussianVariation(double sigma) : sigma_(sigma) {
  if (!(sigma_ >= 0.0) || !std::isfinite(sigma_))
    throw std::invalid_argument("algorithm.variation.sigma must be a finite value >= 0");
}

Vector GaussianVariation::vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const {
  std::normal_distribution<double> normal(0.0, 1.0);
  Vector child = *parents.at(0);
  for (Eigen::Index i = 0; i < child.size(); ++i) child[i] += sigma_ * normal(rng);
  return bounds.clip(std::move(child));
}

IsoLineDDVariation::IsoLineDDVariation(double sigma_iso, double sigma_line)
    : sigma_iso_(sigma_iso), sigma_line_(sigma_line) {
  if (!(sigma_iso_ >= 0.0) || !std::isfinite(sigma_iso_))
    throw std::invalid_argument("algorithm.variation.sigma_iso must be a finite value >= 0");
  if (!(sigma_line_ >= 0.0) || !std::isfinite(sigma_line_))
    throw std::invalid_argument("algorithm.variation.sigma_line must be a finite value >= 0");
}

Vector IsoLineDDVariation::vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const {
  std::normal_distribution<double> normal(0.0, 1.0);
  const Vector& x1 = *parents.at(0);
  const Vector& x2 = *parents.at(1);
  Vector child = x1;
  for (Eigen::Index i = 0; i < child.size(); ++i) child[i] += sigma_iso_ * normal(rng);
  child += sigma_line_ * normal(rng) * (x2 - x1);
  return bounds.clip(std::move(child));
}

PolynomialVariation::PolynomialVariation(double eta, double proportion) : eta_(eta), proportion_(proportion) {
  if (!(eta_ >= 0.0) || !std::isfinite(eta_))
    throw std::invalid_argument("algorithm.variation.eta must be a finite value >= 0");
  if (!(proportion_ >= 0.0 && proportion_ <= 1.0))
    throw std::invalid_argument("algorithm.variation.proportion must lie in [0, 1]");
}

Vector PolynomialVariation::vary(const std::vector<const Vector*>& parents, const Bounds& bounds, Rng& rng) const {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Vector child = *parents.at(0);
  const double power = 1.0 / (eta_ + 1.0);
  for (Eigen::Index i = 0; i < child.size(); ++i) {
    const double lo = bounds.lower[i];
    const double hi = bounds.upper[i];
    const double mutate = unit(rng);
    const double u = unit(rng);
    if (mutate >= proportion_ || !(hi > lo)) continue;
    const double x = std::clamp(child[i], lo, hi);
    const double d1 = (x - lo) / (hi - lo);
    const double d2 = (hi - x) / (hi - lo);
    double dq;
    if (u < 0.5) {
      const double v = 2.0 * u + (1.0 - 2.0 * u) * std::pow(1.0 - d1, eta_ + 1.0);
      dq = std::pow(v, power) - 1.0;
    } else {
      const double v = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * std::pow(1.0 - d2, eta_ + 1.0);
      dq = 1.0 - std::pow(v, power);
    }
    child[i] = x + dq * (hi - lo);
  }
  return bounds.clip(std::move(child));
}

Vector Variation::vary_individuals(const std::vector<const Individual*>& parents, const GridContainer&,
                                   const Bounds& bounds, Rng& rng) const {
  std::vector<const Vector*> genotypes;
  genotypes.reserve(parents.size());
  for (const Individual* p : parents) genotypes.push_back(&p->genotype);
  return vary(genotypes, bounds, rng);
}

AriaNesVariation::AriaNesVariation(double perturbation, double learning_rate)
    : sigma_(perturbation), learning_rate_(learning_rate) {
  if (!(sigma_ > 0.0) || !std::isfinite(sigma_))
    throw std::invalid_argument("algorithm.variation.perturbation must be a finite value > 0");
  if (!(learning_rate_ > 0.0) || !std::isfinite(learning_rate_))
    throw std::invalid_argument("algorithm.variation.learning_rate must be a finite value > 0");
}

Vector AriaNesVariation::vary(const std::vector<const Vector*>&, const Bounds&, Rng&) const {
  throw std::logic_error("aria_nes varies individuals (it needs their perturbation samples), not bare genotypes");
}

Vector AriaNesVariation::step(const Individual& parent, const GridContainer& container, std::size_t target) const {
  const std::size_t dim = static_cast<std::size_t>(parent.genotype.size());
  Vector direction = Vector::Zero(parent.genotype.size());
  const SampleBuffer& samples = parent.samples;
  const std::size_t n = samples.size();
  // Without its own perturbation samples kept in order, a parent gives no gradient.
  if (n < 2 || !(parent.perturbation_sigma > 0.0) || samples.total_received() != n) return direction;
  const GridGeometry& g = container.geometry();
  const Vector centre = g.cell_center(target);
  const std::size_t ddim = samples.descriptor_dimension();
  // A sample inside the target cell scores its fitness; one outside ranks below every inside
  // sample, by its distance to the cell's centre (closer is better).
  struct Key {
    bool inside;
    double value;  // fitness inside, minus the distance outside
    std::size_t sample;
  };
  std::vector<Key> keys(n);
  for (std::size_t s = 0; s < n; ++s) {
    const Vector d = Eigen::Map<const Vector>(samples.descriptor_at(s), static_cast<Eigen::Index>(ddim));
    const bool inside = g.cell_of(d) == target;
    keys[s] = {inside, inside ? samples.fitness_values()[s] : -(d - centre).norm(), s};
  }
  std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
    if (a.inside != b.inside) return !a.inside;
    return a.value != b.value ? a.value < b.value : a.sample < b.sample;
  });
  // Centred ranks in [-0.5, 0.5]; equal keys share their mean rank.
  std::vector<double> utility(n);
  for (std::size_t begin = 0; begin < n;) {
    std::size_t end = begin + 1;
    while (end < n && keys[end].inside == keys[begin].inside && keys[end].value == keys[begin].value) ++end;
    const double rank = 0.5 * static_cast<double>(begin + end - 1);
    for (std::size_t k = begin; k < end; ++k) utility[keys[k].sample] = rank / static_cast<double>(n - 1) - 0.5;
    begin = end;
  }
  for (std::size_t s = 0; s < n; ++s) {
    if (utility[s] == 0.0) continue;
    direction += utility[s] * perturbation_direction(dim, parent.perturbation_seed, static_cast<std::uint32_t>(s));
  }
  return learning_rate_ / (static_cast<double>(n) * parent.perturbation_sigma) * direction;
}

Vector AriaNesVariation::vary_individuals(const std::vector<const Individual*>& parents, const GridContainer& container,
                                          const Bounds& bounds, Rng& rng) const {
  const Individual& parent = *parents.at(0);
  // An edge parent aims at one of its empty neighbours (exploration); an inner one at its own cell.
  const std::size_t own = container.geometry().cell_of(parent.estimates.descriptor);
  const std::vector<std::size_t> empty = empty_neighbours(container, own);
  std::size_t target = own;
  if (!empty.empty()) target = empty[std::uniform_int_distribution<std::size_t>(0, empty.size() - 1)(rng)];
  return bounds.clip(parent.genotype + step(parent, container, target));
}

// ---------- registration: each variation's keys, reader and factory ----------

namespace {
void read_iso_line(const ConfigReader& r, AlgorithmConfig& c) {
  c.variation.sigma_iso = r.real_in("sigma_iso", c.variation.sigma_iso, 0.0, 1e9);
  c.variation.sigma_line = r.real_in("sigma_line", c.variation.sigma_line, 0.0, 1e9);
}
std::shared_ptr<const Variation> make_iso_line(const AlgorithmConfig& c) {
  return std::make_shared<IsoLineDDVariation>(c.variation.sigma_iso, c.variation.sigma_line);
}

const RegisterModule<Variation> kGaussian("gaussian", {{"sigma"},
                                                       [](const ConfigReader& r, AlgorithmConfig& c) {
                                                         c.variation.sigma =
                                                             r.real_in("sigma", c.variation.sigma, 0.0, 1e9);
                                                       },
                                                       [](const AlgorithmConfig& c) {
                                                         return std::make_shared<GaussianVariation>(c.variation.sigma);
                                                       }});
const RegisterModule<Variation> kIsoLineDD("iso_line_dd", {{"sigma_iso", "sigma_line"}, read_iso_line, make_iso_line});
// pga: the genetic share is iso+line-DD; the policy-gradient share is ExtractQD's learner, which
// reads its own keys (policy_gradient.cpp).
const RegisterModule<Variation> kPga("pga", {{"sigma_iso", "sigma_line", "policy_gradient"},
                                             [](const ConfigReader& r, AlgorithmConfig& c) {
                                               read_iso_line(r, c);
                                               c.variation.policy_gradient =
                                                   read_policy_gradient_config(r.child("policy_gradient"));
                                             },
                                             make_iso_line});
const RegisterModule<Variation> kPolynomial("polynomial", {{"eta", "proportion"},
                                                           [](const ConfigReader& r, AlgorithmConfig& c) {
                                                             c.variation.eta =
                                                                 r.real_in("eta", c.variation.eta, 0.0, 1e9);
                                                             c.variation.proportion = r.real_in(
                                                                 "proportion", c.variation.proportion, 0.0, 1.0);
                                                           },
                                                           [](const AlgorithmConfig& c) {
                                                             return std::make_shared<PolynomialVariation>(
                                                                 c.variation.eta, c.variation.proportion);
                                                           }});
const RegisterModule<Variation> kAriaNes(
    "aria_nes", {{"perturbation", "learning_rate"},
                 [](const ConfigReader& r, AlgorithmConfig& c) {
                   c.variation.perturbation = r.real_in("perturbation", c.variation.perturbation, 1e-12, 1e9);
                   c.variation.learning_rate = r.real_in("learning_rate", c.variation.learning_rate, 1e-12, 1e9);
                 },
                 [](const AlgorithmConfig& c) {
                   return std::make_shared<AriaNesVariation>(c.variation.perturbation, c.variation.learning_rate);
                 }});
}  // namespace

}  // namespace eqd
