// The archive heatmap of the live view (render_cells_image / render_archive_image): size, layout
// (dimension 0 along x, dimension 1 up), colour range, empty cells black, encodings, projection.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include "extract_qd/core/depth_ordering.hpp"
#include "extract_qd/core/grid.hpp"
#include "extract_qd/runner/archive_image.hpp"

namespace eqd {
namespace {

const double kEmpty = std::numeric_limits<double>::quiet_NaN();

struct Rgb {
  int r, g, b;
};

Rgb pixel(const ArchiveImage& im, std::uint32_t x, std::uint32_t y) {
  const std::uint8_t* p = im.data.data() + y * im.step() + x * im.channels;
  if (im.channels == 1) return {p[0], p[0], p[0]};
  return {p[0], p[1], p[2]};
}

bool black(const Rgb& c) { return c.r == 0 && c.g == 0 && c.b == 0; }

TEST(ArchiveImage, SizeAndStepFollowCellsAndScale) {
  ArchiveImageOptions o;
  o.scale = 4;
  const ArchiveImage im = render_cells_image(std::vector<double>(3 * 5, kEmpty), {3, 5}, o);
  EXPECT_EQ(im.width, 12u);
  EXPECT_EQ(im.height, 20u);
  EXPECT_EQ(im.cells_x, 3u);
  EXPECT_EQ(im.cells_y, 5u);
  EXPECT_EQ(im.channels, 3u);
  EXPECT_EQ(im.encoding, "rgb8");
  EXPECT_EQ(im.step(), 36u);
  EXPECT_EQ(im.data.size(), 36u * 20u);
  for (std::uint8_t b : im.data) EXPECT_EQ(b, 0);  // all empty: black
}

TEST(ArchiveImage, AutoScaleAimsAtTargetSize) {
  const ArchiveImage arm = render_cells_image(std::vector<double>(256, kEmpty), {16, 16});
  EXPECT_EQ(arm.scale, 16u);
  EXPECT_EQ(arm.width, 256u);
  ArchiveImageOptions o;
  o.target_size = 10;
  const ArchiveImage big = render_cells_image(std::vector<double>(32 * 32, kEmpty), {32, 32}, o);
  EXPECT_EQ(big.scale, 1u);  // never below one pixel per cell
  EXPECT_EQ(big.width, 32u);
}

TEST(ArchiveImage, DimensionZeroAlongXDimensionOneUp) {
  // Grid 2 x 3; cell = i0 * 3 + i1. Only cell (i0 = 1, i1 = 0) is filled: right column, bottom row.
  std::vector<double> v(6, kEmpty);
  v[1 * 3 + 0] = 5.0;
  ArchiveImageOptions o;
  o.scale = 2;
  const ArchiveImage im = render_cells_image(v, {2, 3}, o);
  ASSERT_EQ(im.width, 4u);
  ASSERT_EQ(im.height, 6u);
  for (std::uint32_t y = 0; y < im.height; ++y) {
    for (std::uint32_t x = 0; x < im.width; ++x) {
      const bool filled = x >= 2 && y >= 4;
      EXPECT_EQ(!black(pixel(im, x, y)), filled) << x << "," << y;
    }
  }
}

TEST(ArchiveImage, ColourRangeIsMinToMaxOfFilledCells) {
  std::vector<double> v = {-2.0, kEmpty, 0.0, -1.0};  // 2 x 2
  ArchiveImageOptions o;
  o.scale = 1;
  const ArchiveImage im = render_cells_image(v, {2, 2}, o);
  EXPECT_DOUBLE_EQ(im.fitness_lower, -2.0);
  EXPECT_DOUBLE_EQ(im.fitness_upper, 0.0);
  std::uint8_t low[3], high[3];
  viridis(0.0, low);
  viridis(1.0, high);
  // cell 0 = (0, 0): bottom-left; cell 2 = (1, 0): bottom-right; cell 1 = (0, 1): top-left, empty.
  const Rgb bl = pixel(im, 0, 1), br = pixel(im, 1, 1), tl = pixel(im, 0, 0);
  EXPECT_EQ(bl.r, low[0]);
  EXPECT_EQ(bl.g, low[1]);
  EXPECT_EQ(bl.b, low[2]);
  EXPECT_EQ(br.r, high[0]);
  EXPECT_EQ(br.g, high[1]);
  EXPECT_EQ(br.b, high[2]);
  EXPECT_TRUE(black(tl));
  EXPECT_FALSE(black(pixel(im, 1, 0)));  // cell 3, the middle colour
}

TEST(ArchiveImage, FixedRangeClampsValues) {
  ArchiveImageOptions o;
  o.scale = 1;
  o.fitness_lower = 0.0;
  o.fitness_upper = 1.0;
  const ArchiveImage im = render_cells_image({-5.0, 7.0}, {2}, o);
  EXPECT_EQ(im.height, 1u);  // a 1-D grid is one row
  EXPECT_DOUBLE_EQ(im.fitness_lower, 0.0);
  std::uint8_t low[3], high[3];
  viridis(0.0, low);
  viridis(1.0, high);
  EXPECT_EQ(pixel(im, 0, 0).r, low[0]);
  EXPECT_EQ(pixel(im, 1, 0).g, high[1]);
}

TEST(ArchiveImage, ViridisIsNeverBlackAndGoesDarkToBright) {
  std::uint8_t c[3];
  for (double t : {0.0, 0.1, 0.5, 0.9, 1.0, -3.0, 4.0, kEmpty}) {
    viridis(t, c);
    EXPECT_GT(c[0] + c[1] + c[2], 0) << t;
  }
  std::uint8_t a[3], b[3];
  viridis(0.0, a);
  viridis(1.0, b);
  EXPECT_LT(a[0] + a[1] + a[2], b[0] + b[1] + b[2]);
}

TEST(ArchiveImage, Mono8UsesOneChannelAndKeepsZeroForEmpty) {
  ArchiveImageOptions o;
  o.encoding = "mono8";
  o.scale = 3;
  const ArchiveImage im = render_cells_image({1.0, kEmpty, 3.0}, {3}, o);
  EXPECT_EQ(im.channels, 1u);
  EXPECT_EQ(im.step(), 9u);
  EXPECT_EQ(im.data.size(), 27u);
  EXPECT_EQ(im.data[0], 1);    // lowest: 1, not 0
  EXPECT_EQ(im.data[3], 0);    // empty
  EXPECT_EQ(im.data[6], 255);  // highest
}

TEST(ArchiveImage, HigherDimensionsAreProjectedOntoTheFirstTwoWithTheBest) {
  // 2 x 2 x 3 grid; cell = (i0 * 2 + i1) * 3 + i2. Cell (0, 0, *) holds 1, 9, empty.
  std::vector<double> v(12, kEmpty);
  v[0] = 1.0;
  v[1] = 9.0;
  v[(1 * 2 + 1) * 3 + 2] = 5.0;  // (1, 1, 2)
  ArchiveImageOptions o;
  o.scale = 1;
  const ArchiveImage im = render_cells_image(v, {2, 2, 3}, o);
  EXPECT_EQ(im.width, 2u);
  EXPECT_EQ(im.height, 2u);
  EXPECT_DOUBLE_EQ(im.fitness_upper, 9.0);  // the best of (0, 0, *)
  EXPECT_DOUBLE_EQ(im.fitness_lower, 5.0);
  EXPECT_FALSE(black(pixel(im, 0, 1)));  // (0, 0): bottom-left
  EXPECT_FALSE(black(pixel(im, 1, 0)));  // (1, 1): top-right
  EXPECT_TRUE(black(pixel(im, 1, 1)));   // (1, 0): empty
}

TEST(ArchiveImage, RefusesBadInput) {
  EXPECT_THROW(render_cells_image({1.0, 2.0}, {3}), std::invalid_argument);
  EXPECT_THROW(render_cells_image({}, {}), std::invalid_argument);
  ArchiveImageOptions o;
  o.encoding = "bgr16";
  EXPECT_THROW(render_cells_image({1.0}, {1}, o), std::invalid_argument);
  o.encoding = "rgb8";
  o.scale = 100000;
  EXPECT_THROW(render_cells_image({1.0}, {1}, o), std::invalid_argument);
}

TEST(ArchiveImage, RendersTheTopLayerOfAContainer) {
  GridContainer grid(GridGeometry({Vector::Zero(2), Vector::Ones(2)}, {4, 4}), 2,
                     std::make_shared<FitnessRankOrdering>());
  Rng rng(1);
  std::vector<GridContainer::Slot> batch;
  const double descriptor[2] = {0.9, 0.1};  // cell (3, 0): right column, bottom row
  for (std::uint64_t id = 1; id <= 2; ++id) {
    auto p = std::make_unique<Individual>(id, Vector::Zero(2), 2, 10, kNoParent, 0);
    p->samples.add(id == 1 ? -1.0 : -0.5, descriptor);
    p->recompute_estimates(FitnessEstimator::kMedian);
    batch.push_back(std::move(p));
  }
  grid.insert(std::move(batch), rng);
  ArchiveImageOptions o;
  o.scale = 2;
  const ArchiveImage im = render_archive_image(grid, o);
  EXPECT_EQ(im.width, 8u);
  EXPECT_EQ(im.height, 8u);
  EXPECT_DOUBLE_EQ(im.fitness_lower, -0.5);  // only the top of the cell is shown
  EXPECT_DOUBLE_EQ(im.fitness_upper, -0.5);
  std::size_t lit = 0;
  for (std::uint32_t y = 0; y < 8; ++y)
    for (std::uint32_t x = 0; x < 8; ++x) lit += !black(pixel(im, x, y));
  EXPECT_EQ(lit, 4u);
  EXPECT_FALSE(black(pixel(im, 7, 7)));
}

}  // namespace
}  // namespace eqd
