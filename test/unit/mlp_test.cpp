// The MLP controller: genotype size formula and the paper's counts, layout, ReLU hidden layers
// with a tanh output (QDax's MLP, the authors' controllers) or tanh everywhere, initialisation.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "extract_qd/tasks/mlp.hpp"

namespace eqd {
namespace {

TEST(Mlp, ParameterCountIsSumOfInputsPlusOneTimesOutputs) {
  EXPECT_EQ(Mlp::parameter_count(3, {}, 2), 4u * 2u);
  EXPECT_EQ(Mlp::parameter_count(3, {5}, 2), 4u * 5u + 6u * 2u);
  EXPECT_EQ(Mlp::parameter_count(3, {5, 4}, 2), 4u * 5u + 6u * 4u + 5u * 2u);
}

TEST(Mlp, PaperGenotypeSizes) {
  EXPECT_EQ(Mlp::parameter_count(17, {8}, 6), 198u);     // walker, one hidden layer of 8 (authors' main.py)
  EXPECT_EQ(Mlp::parameter_count(17, {8, 8}, 6), 270u);  // the paper's walker count (our default)
  EXPECT_EQ(Mlp::parameter_count(29, {8}, 8), 312u);     // ant, 29 observations (paper main table)
  EXPECT_EQ(Mlp::parameter_count(27, {8}, 8), 296u);     // ant, 27 observations (paper appendix)
  EXPECT_EQ(Mlp::parameter_count(17, {64, 64}, 6), 5702u);
  EXPECT_EQ(Mlp::parameter_count(18, {64, 64}, 6), 5766u);
  EXPECT_EQ(Mlp::parameter_count(29, {64, 64}, 8), 6600u);
  EXPECT_EQ(Mlp::parameter_count(27, {64, 64}, 8), 6472u);  // Brax's ant without x, y
}

TEST(Mlp, LayoutIsWeightsRowMajorThenBiasesPerLayer) {
  // 2 inputs -> 2 hidden -> 1 output. Genes: W1 (2x2) row-major, b1, W2 (1x2), b2.
  Mlp mlp(2, {2}, 1);
  EXPECT_EQ(mlp.activation(), HiddenActivation::kRelu);  // the default, QDax's
  ASSERT_EQ(mlp.parameter_count(), 9u);
  Vector g(9);
  g << 0.5, -0.25, 1.0, 2.0, 0.1, -0.2, 0.3, -0.7, 0.05;
  mlp.set_parameters(g);
  const double x[2] = {0.4, -0.6};
  double y = 0.0;
  mlp.forward(x, &y);
  // By hand: hidden pre-activations 0.2 + 0.15 + 0.1 = 0.45 and 0.4 - 1.2 - 0.2 = -1.0.
  const double h0 = 0.45;  // ReLU keeps it
  const double h1 = 0.0;   // ReLU clips -1.0
  EXPECT_NEAR(y, std::tanh(0.3 * h0 - 0.7 * h1 + 0.05), 1e-15);
  EXPECT_NEAR(y, std::tanh(0.185), 1e-15);
  // The same genes with tanh hidden layers.
  Mlp tanh_mlp(2, {2}, 1, HiddenActivation::kTanh);
  tanh_mlp.set_parameters(g);
  tanh_mlp.forward(x, &y);
  EXPECT_NEAR(y, std::tanh(0.3 * std::tanh(0.45) - 0.7 * std::tanh(-1.0) + 0.05), 1e-15);
}

TEST(Mlp, TwoReluLayersThenTanhByHand) {
  // 1 input -> 2 -> 2 -> 1, every value chosen so each ReLU sees one positive and one negative unit.
  Mlp mlp(1, {2, 2}, 1);
  ASSERT_EQ(mlp.parameter_count(), 2u * 2u + 3u * 2u + 3u * 1u);
  Vector g(13);
  g << 1.0, -1.0, 0.0, 0.0,             // W1 = [1; -1], b1 = 0
      2.0, 3.0, -1.0, 1.0, 0.5, -0.25,  // W2 = [[2, 3], [-1, 1]], b2 = [0.5, -0.25]
      0.5, -2.0, 0.1;                   // W3 = [0.5, -2], b3 = 0.1
  mlp.set_parameters(g);
  for (double input : {0.7, -0.7}) {
    const double a1 = std::max(0.0, input), a2 = std::max(0.0, -input);
    const double b1 = std::max(0.0, 2 * a1 + 3 * a2 + 0.5), b2 = std::max(0.0, -a1 + a2 - 0.25);
    double y = 0.0;
    mlp.forward(&input, &y);
    EXPECT_NEAR(y, std::tanh(0.5 * b1 - 2.0 * b2 + 0.1), 1e-15) << input;
  }
  double input = 0.7, y = 0.0;  // a1 = 0.7, a2 = 0; b1 = 1.9, b2 = 0: tanh(1.05)
  mlp.forward(&input, &y);
  EXPECT_NEAR(y, std::tanh(1.05), 1e-15);
}

TEST(Mlp, OutputsStayInUnitIntervalAndZeroGenotypeGivesZero) {
  Mlp mlp(4, {3}, 2);
  const double x[4] = {100.0, -50.0, 3.0, 0.0};
  double y[2];
  mlp.set_parameters(Vector::Zero(static_cast<Eigen::Index>(mlp.parameter_count())));
  mlp.forward(x, y);
  EXPECT_EQ(y[0], 0.0);
  EXPECT_EQ(y[1], 0.0);
  mlp.set_parameters(Vector::Constant(static_cast<Eigen::Index>(mlp.parameter_count()), 1e6));
  mlp.forward(x, y);
  EXPECT_EQ(y[0], 1.0);  // saturated, finite (ReLU hidden units grow; the tanh output bounds them)
  EXPECT_EQ(y[1], 1.0);
  // Negative weights: ReLU hidden units are all 0, so the output is tanh(bias) = tanh(-1e6) = -1.
  mlp.set_parameters(Vector::Constant(static_cast<Eigen::Index>(mlp.parameter_count()), -1e6));
  mlp.forward(x, y);
  EXPECT_EQ(y[0], -1.0);
}

TEST(Mlp, LecunUniformBounds) {
  Mlp mlp(17, {8}, 6);
  const Bounds b = mlp.lecun_uniform_bounds();
  ASSERT_EQ(b.dimension(), 198u);
  const double first = std::sqrt(3.0 / 17.0);
  const double second = std::sqrt(3.0 / 8.0);
  for (Eigen::Index i = 0; i < 136; ++i) EXPECT_DOUBLE_EQ(b.upper[i], first) << i;
  for (Eigen::Index i = 136; i < 144; ++i) EXPECT_EQ(b.upper[i], 0.0) << i;  // hidden biases
  for (Eigen::Index i = 144; i < 192; ++i) EXPECT_DOUBLE_EQ(b.upper[i], second) << i;
  for (Eigen::Index i = 192; i < 198; ++i) EXPECT_EQ(b.upper[i], 0.0) << i;  // output biases
  EXPECT_TRUE((b.lower + b.upper).isZero());
}

TEST(Mlp, RejectsBadSizes) {
  EXPECT_THROW(Mlp(0, {8}, 6), std::invalid_argument);
  EXPECT_THROW(Mlp(17, {0}, 6), std::invalid_argument);
  Mlp mlp(2, {2}, 1);
  EXPECT_THROW(mlp.set_parameters(Vector::Zero(8)), std::invalid_argument);
}

}  // namespace
}  // namespace eqd
