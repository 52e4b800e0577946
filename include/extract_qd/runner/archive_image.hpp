#pragma once
// Renders an archive's top layer as an image (one square of pixels per cell, fitness colour-mapped,
// empty cells black). ROS-free: the optimizer node only copies the bytes into a sensor_msgs/Image.
#include <cstdint>
#include <string>
#include <vector>

#include "extract_qd/core/grid.hpp"

namespace eqd {

struct ArchiveImageOptions {
  std::string encoding = "rgb8";  // "rgb8" (viridis colour map) or "mono8" (grey levels 1..255)
  std::uint32_t scale = 0;        // pixels per cell side; 0 = auto: the longer side near target_size (at least 1)
  std::uint32_t target_size = 256;
  // Colour range of the fitness; when !(fitness_upper > fitness_lower) the shown cells' own min..max.
  double fitness_lower = 0.0;
  double fitness_upper = 0.0;
};

struct ArchiveImage {
  std::uint32_t width = 0;   // pixels = cells_x * scale
  std::uint32_t height = 0;  // pixels = cells_y * scale
  std::uint32_t channels = 3;
  std::string encoding;       // sensor_msgs/image_encodings name: "rgb8" or "mono8"
  std::uint32_t cells_x = 0;  // cells along descriptor dimension 0 (left to right)
  std::uint32_t cells_y = 0;  // cells along descriptor dimension 1 (bottom to top); 1 for a 1-D grid
  std::uint32_t scale = 0;
  double fitness_lower = 0.0;  // the colour range used
  double fitness_upper = 0.0;
  std::vector<std::uint8_t> data;  // row-major, top row first, width * channels bytes per row
  std::uint32_t step() const { return width * channels; }
};

// viridis colour of t in [0, 1] (clamped): dark purple at 0, yellow at 1. Never pure black.
void viridis(double t, std::uint8_t rgb[3]);

// `values` holds one entry per cell in the grid's row-major cell order (GridGeometry::cell_of),
// NaN for an empty cell. Dimension 0 runs along x, dimension 1 along y with y up (the top image
// row is the highest bin); a grid of more than two dimensions is projected onto its first two, each
// pixel showing the best value over the other dimensions. Throws std::invalid_argument on a size
// mismatch, an unknown encoding or an image over 2^28 bytes.
ArchiveImage render_cells_image(const std::vector<double>& values, const std::vector<int>& cells_per_dimension,
                                const ArchiveImageOptions& options = {});

// The top layer's fitness estimates of `container`, rendered as above.
ArchiveImage render_archive_image(const GridContainer& container, const ArchiveImageOptions& options = {});

}  // namespace eqd
