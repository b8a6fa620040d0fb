#pragma once
// Figures of value functions: 2D slices of a grid's values drawn as a heat map with the level contour,
// axes, a colour bar and optional overlays, written as PNG. OpenCV is used inside plot.cpp only; nothing
// here needs its headers.
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hjarl/hj/grid.hpp"

namespace hjarl::hj {

// Which 2D slice of a grid to show.
struct SliceSpec {
  int x_dim = 0, y_dim = 1;  // the two grid dimensions shown (x horizontal, y vertical, y up)
  // A value for every grid dimension (the entries of x_dim and y_dim are ignored); empty = the centre
  // (lo + hi) / 2 of every dimension. The values are multilinearly interpolated along the fixed
  // dimensions, so they need not fall on nodes. A periodic dimension accepts any finite value (it is
  // wrapped); a non-periodic one must lie within [lo, hi].
  std::vector<double> fixed;
};

struct PlotOptions {
  int width = 800, height = 700;  // image size in pixels, margins included (at least 200 x 150)
  std::string title;              // drawn at the top
  // plot_slice: one name per grid dimension, e.g. {"x_A","y_A","x_D","y_D"}; missing or empty entries
  // default to "x0", "x1", ... plot_heatmap: {x axis label, y axis label}.
  std::vector<std::string> axis_names;
  std::string colorbar_label;  // drawn above the colour bar, e.g. "V"; empty = none
  double level = 0.0;          // the contour level drawn (the zero level of V); must be finite
  // Diverging colour map: blue below `level`, white at `level`, red above. With symmetric_colors the
  // colour range is level +- max|v - level|; otherwise it is [min v, max v] with white still at `level`.
  bool symmetric_colors = true;
  std::optional<std::pair<double, double>> value_range;  // overrides the colour range (finite, lo <= hi)
  // Keep one plot unit the same number of pixels along x and y (circles look round). When the two ranges
  // differ by more than a factor 2 the plot area is filled instead, so the figure never becomes a sliver.
  bool equal_aspect = true;
  std::vector<std::array<double, 4>> rectangles;  // overlays (xmin, xmax, ymin, ymax) in plot coordinates
  std::vector<std::array<double, 3>> circles;     // overlays (cx, cy, r) in plot coordinates
};

// A 2D array of values on a uniform node lattice: node (i, j) is at
//   x = x_lo + i * (x_hi - x_lo) / (nx - 1),  y = y_lo + j * (y_hi - y_lo) / (ny - 1),
// and its value is values[j * nx + i] (ny rows, row 0 at y_lo). nx, ny >= 2; NaN marks "no value".
struct Slice {
  int nx = 0, ny = 0;
  double x_lo = 0.0, x_hi = 1.0, y_lo = 0.0, y_hi = 1.0;
  std::vector<float> values;
};

// The 2D slice of `values` (values.size() == grid.size()) over dimensions spec.x_dim and spec.y_dim.
// A non-periodic shown dimension gives its n nodes over [lo, hi]. A periodic shown dimension gives n + 1
// nodes over [lo, hi]: the last one is the periodic image of the first (same values), so the picture and
// the contour close across the seam. Throws std::invalid_argument naming the bad dimension / value.
Slice extract_slice(const Grid& grid, const std::vector<float>& values, const SliceSpec& spec);

// Segments (x0, y0, x1, y1), in plot coordinates, of the `level` contour of a slice by marching squares
// with linear interpolation along the cell edges (saddles resolved by the cell-centre average). Cells with
// a NaN corner are skipped; zero-length segments are dropped. Throws std::invalid_argument on a malformed
// slice or a non-finite level.
std::vector<std::array<double, 4>> level_segments(const Slice& slice, double level);

// Extracts the slice and renders it (see plot_heatmap); the fixed values of the other dimensions are
// printed under the title. Throws std::invalid_argument on bad arguments, std::runtime_error naming the
// path when the PNG cannot be written (missing parent directories are created).
void plot_slice(const Grid& grid, const std::vector<float>& values, const SliceSpec& spec,
                const PlotOptions& options, const std::filesystem::path& png);

// Renders an already-extracted slice: heat map, the options.level contour as a thick black line, axes with
// numeric ticks, axis labels, title, colour bar and overlays. When contour_of is given, its level contour
// is drawn instead of the heat map's own (e.g. a value function's zero level over a critic heat map); it
// may cover a different extent or resolution. Same exceptions as plot_slice.
void plot_heatmap(const Slice& slice, const PlotOptions& options, const std::filesystem::path& png,
                  const Slice* contour_of = nullptr);

}  // namespace hjarl::hj
