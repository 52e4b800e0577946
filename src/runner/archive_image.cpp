#include "extract_qd/runner/archive_image.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace eqd {

void viridis(double t, std::uint8_t rgb[3]) {
  // Nine samples of matplotlib's viridis, linearly interpolated.
  static const double kAnchors[9][3] = {{68, 1, 84},    {71, 44, 122}, {59, 81, 139},  {44, 113, 142}, {33, 144, 141},
                                        {39, 173, 129}, {92, 200, 99}, {170, 220, 50}, {253, 231, 37}};
  if (!(t > 0.0)) t = 0.0;  // NaN too
  if (t > 1.0) t = 1.0;
  const double x = t * 8.0;
  const int i = std::min(7, static_cast<int>(x));
  const double w = x - i;
  for (int c = 0; c < 3; ++c)
    rgb[c] = static_cast<std::uint8_t>(std::lround(kAnchors[i][c] * (1.0 - w) + kAnchors[i + 1][c] * w));
}

ArchiveImage render_cells_image(const std::vector<double>& values, const std::vector<int>& cells_per_dimension,
                                const ArchiveImageOptions& options) {
  if (cells_per_dimension.empty()) throw std::invalid_argument("archive image: the grid has no dimension");
  std::size_t total = 1;
  for (int n : cells_per_dimension) {
    if (n < 1) throw std::invalid_argument("archive image: cells_per_dimension entries must be >= 1");
    total *= static_cast<std::size_t>(n);
  }
  if (values.size() != total)
    throw std::invalid_argument("archive image: " + std::to_string(values.size()) + " values for a grid of " +
                                std::to_string(total) + " cells");
  ArchiveImage image;
  image.encoding = options.encoding;
  if (options.encoding == "rgb8") {
    image.channels = 3;
  } else if (options.encoding == "mono8") {
    image.channels = 1;
  } else {
    throw std::invalid_argument("archive image: encoding '" + options.encoding + "' is neither rgb8 nor mono8");
  }
  const std::size_t nx = static_cast<std::size_t>(cells_per_dimension[0]);
  const std::size_t ny = cells_per_dimension.size() > 1 ? static_cast<std::size_t>(cells_per_dimension[1]) : 1;
  const std::size_t rest = total / (nx * ny);  // cells of the dimensions after the first two

  // Project onto (dimension 0, dimension 1): best value over the remaining dimensions.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> shown(nx * ny, nan);
  for (std::size_t cell = 0; cell < total; ++cell) {
    const double v = values[cell];
    if (std::isnan(v)) continue;
    const std::size_t xy = cell / rest;  // row-major: dimension 0 varies slowest
    if (std::isnan(shown[xy]) || v > shown[xy]) shown[xy] = v;
  }
  double lo = options.fitness_lower, hi = options.fitness_upper;
  if (!(hi > lo)) {
    lo = std::numeric_limits<double>::infinity();
    hi = -lo;
    for (double v : shown) {
      if (std::isnan(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    if (!(hi >= lo)) lo = hi = 0.0;  // nothing filled
  }
  image.fitness_lower = lo;
  image.fitness_upper = hi;

  std::uint32_t scale = options.scale;
  if (scale == 0) scale = static_cast<std::uint32_t>(std::max<std::size_t>(1, options.target_size / std::max(nx, ny)));
  const double bytes = static_cast<double>(nx) * ny * scale * scale * image.channels;
  if (bytes > static_cast<double>(1u << 28))
    throw std::invalid_argument("archive image: " + std::to_string(nx) + " x " + std::to_string(ny) +
                                " cells at scale " + std::to_string(scale) + " exceed 256 MiB");
  image.cells_x = static_cast<std::uint32_t>(nx);
  image.cells_y = static_cast<std::uint32_t>(ny);
  image.scale = scale;
  image.width = image.cells_x * scale;
  image.height = image.cells_y * scale;
  image.data.assign(static_cast<std::size_t>(image.step()) * image.height, 0);

  for (std::size_t ix = 0; ix < nx; ++ix) {
    for (std::size_t iy = 0; iy < ny; ++iy) {
      const double v = shown[ix * ny + iy];
      if (std::isnan(v)) continue;  // empty: stays black
      const double t = hi > lo ? (v - lo) / (hi - lo) : 1.0;
      std::uint8_t colour[3];
      if (image.channels == 3) {
        viridis(t, colour);
      } else {
        const double c = std::min(1.0, std::max(0.0, t));
        colour[0] = static_cast<std::uint8_t>(1 + std::lround(c * 254.0));
      }
      const std::size_t row0 = (ny - 1 - iy) * scale;  // y up
      for (std::size_t r = row0; r < row0 + scale; ++r) {
        std::uint8_t* p = image.data.data() + r * image.step() + ix * scale * image.channels;
        for (std::uint32_t k = 0; k < scale; ++k)
          for (std::uint32_t c = 0; c < image.channels; ++c) *p++ = colour[c];
      }
    }
  }
  return image;
}

ArchiveImage render_archive_image(const GridContainer& container, const ArchiveImageOptions& options) {
  std::vector<double> values(container.geometry().num_cells(), std::numeric_limits<double>::quiet_NaN());
  for (std::size_t cell = 0; cell < values.size(); ++cell)
    if (const Individual* top = container.top(cell)) values[cell] = top->estimates.fitness;
  return render_cells_image(values, container.geometry().cells_per_dimension(), options);
}

}  // namespace eqd
