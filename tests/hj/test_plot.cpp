#include "hjarl/hj/plot.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "hjarl/hj/grid.hpp"

namespace hjarl::hj {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A fresh, empty directory for one test's output files.
fs::path test_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path dir = fs::temp_directory_path() / "hjarl_test_plot" / (std::string(info->test_suite_name()) + "." + info->name());
  fs::remove_all(dir);
  return dir;
}

// Reads a whole file.
std::vector<unsigned char> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::uint32_t be32(const std::vector<unsigned char>& b, std::size_t at) {
  return (std::uint32_t(b[at]) << 24) | (std::uint32_t(b[at + 1]) << 16) | (std::uint32_t(b[at + 2]) << 8) |
         std::uint32_t(b[at + 3]);
}

// A valid PNG of the given size: signature, then an IHDR chunk with width and height (the test does not link
// OpenCV, so the header is checked by hand), and more than a trivial amount of image data.
void expect_png(const fs::path& p, int width, int height) {
  ASSERT_TRUE(fs::exists(p)) << p;
  const auto b = read_bytes(p);
  ASSERT_GT(b.size(), 33u);
  const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (int i = 0; i < 8; ++i) EXPECT_EQ(b[i], sig[i]) << "signature byte " << i;
  EXPECT_EQ(std::string(b.begin() + 12, b.begin() + 16), "IHDR");
  EXPECT_EQ(be32(b, 16), static_cast<std::uint32_t>(width));
  EXPECT_EQ(be32(b, 20), static_cast<std::uint32_t>(height));
  EXPECT_GT(b.size(), 5000u);  // a heat map with text is far from a blank image
}

// 3D grid: x0 in [-1, 1] (21 nodes), x1 in [0, 2] (11 nodes), x2 periodic over [-pi, pi) (16 nodes).
Grid grid3() {
  return Grid(GridSpec{{-1.0, 0.0, -std::numbers::pi}, {1.0, 2.0, std::numbers::pi}, {21, 11, 16}, {false, false, true}});
}

double affine3(const double* x) { return 0.7 * x[0] - 1.3 * x[1] + 0.4 * x[2] + 0.25; }

// ---------------------------------------------------------------------------------------------------------
// extract_slice
// ---------------------------------------------------------------------------------------------------------

TEST(ExtractSlice, AffineFunctionIsExactBetweenNodes) {
  const Grid g = grid3();
  const auto v = sample(g, affine3);
  const double x2 = 0.123;  // between nodes of the periodic dimension
  const Slice s = extract_slice(g, v, {0, 1, {99.0, -99.0, x2}});  // shown dims' entries are ignored
  ASSERT_EQ(s.nx, 21);
  ASSERT_EQ(s.ny, 11);
  EXPECT_DOUBLE_EQ(s.x_lo, -1.0);
  EXPECT_DOUBLE_EQ(s.x_hi, 1.0);
  EXPECT_DOUBLE_EQ(s.y_lo, 0.0);
  EXPECT_DOUBLE_EQ(s.y_hi, 2.0);
  ASSERT_EQ(s.values.size(), 21u * 11u);
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx; ++i) {
      const double x[3] = {g.coordinate(0, i), g.coordinate(1, j), x2};
      EXPECT_NEAR(s.values[j * s.nx + i], affine3(x), 2e-5) << i << "," << j;
    }
}

TEST(ExtractSlice, AffineFunctionIsExactAlongTwoFixedDimsInAnyOrder) {
  // 4D, showing (x3 horizontal, x1 vertical) with x0 and x2 fixed between nodes.
  const Grid g(GridSpec{{-1, -2, 0, -1}, {1, 2, 1, 3}, {9, 7, 5, 11}, {}});
  auto f = [](const double* x) { return 1.5 * x[0] + 0.5 * x[1] - 2.0 * x[2] + 0.3 * x[3] - 0.1; };
  const auto v = sample(g, f);
  const double x0 = 0.37, x2 = 0.81;
  const Slice s = extract_slice(g, v, {3, 1, {x0, 0.0, x2, 0.0}});
  ASSERT_EQ(s.nx, 11);
  ASSERT_EQ(s.ny, 7);
  EXPECT_DOUBLE_EQ(s.x_lo, -1.0);
  EXPECT_DOUBLE_EQ(s.x_hi, 3.0);
  EXPECT_DOUBLE_EQ(s.y_lo, -2.0);
  EXPECT_DOUBLE_EQ(s.y_hi, 2.0);
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx; ++i) {
      const double x[4] = {x0, g.coordinate(1, j), x2, g.coordinate(3, i)};
      EXPECT_NEAR(s.values[j * s.nx + i], f(x), 2e-5) << i << "," << j;
    }
}

TEST(ExtractSlice, EmptyFixedMeansGridCentreAndBoundsAreAccepted) {
  const Grid g = grid3();
  const auto v = sample(g, affine3);
  const Slice centre = extract_slice(g, v, {0, 2, {}});
  const Slice explicit_centre = extract_slice(g, v, {0, 2, {0.0, 1.0, 0.0}});
  EXPECT_EQ(centre.values, explicit_centre.values);
  // The ends of a non-periodic dimension (and a hair beyond, from round-off) are fine.
  for (double x1 : {0.0, 2.0, 2.0 + 1e-12}) {
    const Slice s = extract_slice(g, v, {0, 2, {0.0, x1, 0.0}});
    const double x[3] = {g.coordinate(0, 3), std::min(x1, 2.0), g.coordinate(2, 5)};
    EXPECT_NEAR(s.values[5 * s.nx + 3], affine3(x), 2e-5) << x1;
  }
}

TEST(ExtractSlice, FixedPeriodicValueWrapsAcrossTheSeam) {
  const Grid g = grid3();
  const auto v = sample(g, affine3);
  const int n = g.points(2);
  const double h = g.spacing(2), lo = g.lo(2), period = g.period(2);
  // Between the last node (lo + (n-1) h) and the image of the first (hi): the value blends those two nodes.
  const double t = 0.7;
  const double x2 = lo + (n - 1 + t) * h;
  const Slice s = extract_slice(g, v, {0, 1, {0.0, 0.0, x2}});
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx; ++i) {
      const double last[3] = {g.coordinate(0, i), g.coordinate(1, j), g.coordinate(2, n - 1)};
      const double first[3] = {g.coordinate(0, i), g.coordinate(1, j), lo};
      EXPECT_NEAR(s.values[j * s.nx + i], (1 - t) * affine3(last) + t * affine3(first), 2e-5) << i << "," << j;
    }
  // Any number of periods away gives the same slice; hi is the image of lo.
  for (double shift : {-period, period, 3 * period, -5 * period}) {
    const Slice w = extract_slice(g, v, {0, 1, {0.0, 0.0, x2 + shift}});
    for (std::size_t k = 0; k < s.values.size(); ++k) ASSERT_NEAR(w.values[k], s.values[k], 1e-5) << shift;
  }
  const Slice at_hi = extract_slice(g, v, {0, 1, {0.0, 0.0, g.hi(2)}});
  const Slice at_lo = extract_slice(g, v, {0, 1, {0.0, 0.0, lo}});
  for (std::size_t k = 0; k < at_lo.values.size(); ++k) ASSERT_NEAR(at_hi.values[k], at_lo.values[k], 1e-5);
  // Away from the seam the affine function is reproduced exactly, also for a value given a period off.
  const Slice inner = extract_slice(g, v, {0, 1, {0.0, 0.0, 1.1 + period}});
  const double x[3] = {g.coordinate(0, 4), g.coordinate(1, 6), 1.1};
  EXPECT_NEAR(inner.values[6 * inner.nx + 4], affine3(x), 2e-5);
}

TEST(ExtractSlice, ShownPeriodicDimensionGetsItsWrapNode) {
  const Grid g = grid3();
  const auto v = sample(g, affine3);
  const double x1 = 0.77;
  const Slice s = extract_slice(g, v, {2, 0, {0.0, x1, 0.0}});
  const int n = g.points(2);
  ASSERT_EQ(s.nx, n + 1);
  ASSERT_EQ(s.ny, 21);
  EXPECT_DOUBLE_EQ(s.x_lo, -std::numbers::pi);
  EXPECT_DOUBLE_EQ(s.x_hi, std::numbers::pi);
  for (int j = 0; j < s.ny; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x[3] = {g.coordinate(0, j), x1, g.coordinate(2, i)};
      EXPECT_NEAR(s.values[j * s.nx + i], affine3(x), 2e-5);
    }
    EXPECT_EQ(s.values[j * s.nx + n], s.values[j * s.nx]);  // the wrap node repeats node 0
  }
}

TEST(ExtractSlice, NaNNodesOnlyAffectTheirNeighbourhood) {
  const Grid g = grid3();
  auto v = sample(g, affine3);
  // Poison every node with x2 index 9; fixed x2 exactly on node 8 never touches them.
  for (Index k = 0; k < g.size(); ++k) {
    int m[kMaxDims] = {};
    g.unflatten(k, m);
    if (m[2] == 9) v[k] = std::numeric_limits<float>::quiet_NaN();
  }
  const Slice on_node = extract_slice(g, v, {0, 1, {0.0, 0.0, g.coordinate(2, 8)}});
  for (float x : on_node.values) EXPECT_TRUE(std::isfinite(x));
  const Slice between = extract_slice(g, v, {0, 1, {0.0, 0.0, g.coordinate(2, 8) + 0.5 * g.spacing(2)}});
  for (float x : between.values) EXPECT_TRUE(std::isnan(x));
}

TEST(ExtractSlice, BadSpecsAreRejectedWithClearMessages) {
  const Grid g = grid3();
  const auto v = sample(g, affine3);
  auto message = [&](const SliceSpec& spec, const std::vector<float>& values) -> std::string {
    try {
      extract_slice(g, values, spec);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "<no exception>";
  };
  EXPECT_THAT(message({1, 1, {}}, v), HasSubstr("x_dim and y_dim are both 1"));
  EXPECT_THAT(message({3, 1, {}}, v), HasSubstr("x_dim = 3 is out of range [0, 3)"));
  EXPECT_THAT(message({0, -1, {}}, v), HasSubstr("y_dim = -1 is out of range"));
  EXPECT_THAT(message({0, 1, {0.0, 0.0}}, v), HasSubstr("fixed has 2 values"));
  EXPECT_THAT(message({0, 1, {0.0, 0.0, std::nan("")}}, v), HasSubstr("dimension 2 is not finite"));
  EXPECT_THAT(message({0, 1, {0.0, 0.0, INFINITY}}, v), HasSubstr("dimension 2 is not finite"));
  EXPECT_THAT(message({0, 2, {0.0, 2.5, 0.0}}, v), HasSubstr("fixed value 2.5 for dimension 1 is outside its bounds [0, 2]"));
  EXPECT_THAT(message({1, 2, {-1.01, 0.0, 0.0}}, v), HasSubstr("dimension 0 is outside its bounds [-1, 1]"));
  EXPECT_THAT(message({0, 1, {}}, std::vector<float>(10)), HasSubstr("values has 10 entries"));
  // A NaN in a shown dimension's entry is ignored.
  EXPECT_NO_THROW(extract_slice(g, v, {0, 1, {std::nan(""), std::nan(""), 0.0}}));

  const Grid g1(GridSpec{{0.0}, {1.0}, {5}, {}});
  EXPECT_THAT([&] {
    try {
      extract_slice(g1, std::vector<float>(5), {});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  }(), HasSubstr("needs at least 2"));
  EXPECT_THROW(extract_slice(Grid(), {}, {}), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------------
// level_segments
// ---------------------------------------------------------------------------------------------------------

Slice radial_slice(int n, double radius) {
  Slice s;
  s.nx = s.ny = n;
  s.x_lo = s.y_lo = -1.0;
  s.x_hi = s.y_hi = 1.0;
  s.values.resize(static_cast<std::size_t>(n) * n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double x = -1.0 + 2.0 * i / (n - 1), y = -1.0 + 2.0 * j / (n - 1);
      s.values[j * n + i] = static_cast<float>(std::hypot(x, y) - radius);
    }
  return s;
}

TEST(LevelSegments, CircleContourLiesOnTheCircle) {
  const Slice s = radial_slice(201, 0.5);
  const auto segs = level_segments(s, 0.0);
  ASSERT_GT(segs.size(), 200u);
  double length = 0.0, worst = 0.0;
  for (const auto& g : segs) {
    for (int e = 0; e < 2; ++e) worst = std::max(worst, std::abs(std::hypot(g[2 * e], g[2 * e + 1]) - 0.5));
    // The midpoint too: the chord may not stray from the circle either.
    worst = std::max(worst, std::abs(std::hypot(0.5 * (g[0] + g[2]), 0.5 * (g[1] + g[3])) - 0.5));
    length += std::hypot(g[2] - g[0], g[3] - g[1]);
  }
  EXPECT_LT(worst, 2e-3);
  EXPECT_NEAR(length, std::numbers::pi, 2e-3);  // circumference 2 pi r
}

TEST(LevelSegments, ContourIsClosedAndFollowsTheLevel) {
  // Radius off the node lattice; level 0.1 is the circle of radius 0.537.
  const Slice s = radial_slice(101, 0.437);
  const auto segs = level_segments(s, 0.1);
  std::map<std::pair<double, double>, int> ends;
  for (const auto& g : segs) {
    EXPECT_NEAR(std::hypot(g[0], g[1]), 0.537, 2e-3);
    ++ends[{g[0], g[1]}];
    ++ends[{g[2], g[3]}];
  }
  ASSERT_FALSE(ends.empty());
  for (const auto& [p, count] : ends) EXPECT_EQ(count, 2) << p.first << "," << p.second;  // no loose ends
}

TEST(LevelSegments, SaddleCellsAndDegenerateInputs) {
  // One cell, corners a=(0,0)=+1, b=(1,0)=-1, c=(1,1)=+1, d=(0,1)=-1: a saddle.
  Slice s{2, 2, 0.0, 1.0, 0.0, 1.0, {1.0f, -1.0f, -1.0f, 1.0f}};
  // Centre average 0 >= level 0 -> a and c connect: corners b and d are cut off.
  auto segs = level_segments(s, 0.0);
  ASSERT_EQ(segs.size(), 2u);
  for (const auto& g : segs) {
    const double mx = 0.5 * (g[0] + g[2]), my = 0.5 * (g[1] + g[3]);
    EXPECT_TRUE((mx > 0.5 && my < 0.5) || (mx < 0.5 && my > 0.5)) << mx << "," << my;
  }
  // Raising the level so the centre is below: b and d connect, a and c are cut off.
  segs = level_segments(s, 0.5);
  ASSERT_EQ(segs.size(), 2u);
  for (const auto& g : segs) {
    const double mx = 0.5 * (g[0] + g[2]), my = 0.5 * (g[1] + g[3]);
    EXPECT_TRUE((mx < 0.5 && my < 0.5) || (mx > 0.5 && my > 0.5)) << mx << "," << my;
  }

  Slice constant{3, 3, 0, 1, 0, 1, std::vector<float>(9, 0.25f)};
  EXPECT_TRUE(level_segments(constant, 0.0).empty());
  Slice nan{3, 3, 0, 1, 0, 1, std::vector<float>(9, std::numeric_limits<float>::quiet_NaN())};
  EXPECT_TRUE(level_segments(nan, 0.0).empty());

  EXPECT_THROW(level_segments(Slice{1, 3, 0, 1, 0, 1, std::vector<float>(3)}, 0.0), std::invalid_argument);
  EXPECT_THROW(level_segments(Slice{3, 3, 0, 1, 0, 1, std::vector<float>(8)}, 0.0), std::invalid_argument);
  EXPECT_THROW(level_segments(Slice{3, 3, 1, 1, 0, 1, std::vector<float>(9)}, 0.0), std::invalid_argument);
  EXPECT_THROW(level_segments(constant, std::nan("")), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------------
// plot_slice / plot_heatmap
// ---------------------------------------------------------------------------------------------------------

TEST(PlotSlice, WritesAPngIntoNewDirectories) {
  const Grid g(GridSpec{{-1, -1, -1, -1}, {1, 1, 1, 1}, {21, 21, 11, 11}, {}});
  const auto v = sample(g, [](const double* x) { return std::hypot(x[0] - x[2], x[1] - x[3]) - 0.3; });
  PlotOptions o;
  o.title = "capture set";
  o.axis_names = {"x_A", "y_A", "x_D", "y_D"};
  o.rectangles = {{0.5, 0.9, 0.5, 0.9}};
  o.circles = {{0.2, -0.1, 0.3}};
  const fs::path dir = test_dir();
  const fs::path png = dir / "nested" / "deeper" / "slice.png";
  plot_slice(g, v, {0, 1, {0, 0, 0.2, -0.1}}, o, png);
  expect_png(png, 800, 700);

  o.width = 420;
  o.height = 300;
  const fs::path small = dir / "small.png";
  plot_slice(g, v, {2, 3, {}}, o, small);
  expect_png(small, 420, 300);
}

TEST(PlotSlice, DegenerateValuesStillPlot) {
  const Grid g(GridSpec{{-1, 0}, {1, 2 * std::numbers::pi}, {11, 12}, {false, true}});
  const fs::path dir = test_dir();
  const std::vector<float> constant(static_cast<std::size_t>(g.size()), 3.0f);
  EXPECT_NO_THROW(plot_slice(g, constant, {}, {}, dir / "constant.png"));
  expect_png(dir / "constant.png", 800, 700);
  const std::vector<float> zero(static_cast<std::size_t>(g.size()), 0.0f);
  EXPECT_NO_THROW(plot_slice(g, zero, {1, 0, {}}, {}, dir / "zero.png"));
  const std::vector<float> nan(static_cast<std::size_t>(g.size()), std::numeric_limits<float>::quiet_NaN());
  EXPECT_NO_THROW(plot_slice(g, nan, {}, {}, dir / "nan.png"));
  expect_png(dir / "nan.png", 800, 700);
  auto mixed = sample(g, [](const double* x) { return x[0]; });
  mixed[3] = std::numeric_limits<float>::quiet_NaN();
  mixed[7] = std::numeric_limits<float>::infinity();
  mixed[8] = -std::numeric_limits<float>::infinity();
  PlotOptions asym;
  asym.symmetric_colors = false;
  asym.level = 0.25;
  EXPECT_NO_THROW(plot_slice(g, mixed, {}, asym, dir / "mixed.png"));
  PlotOptions fixed_range;
  fixed_range.value_range = std::pair{0.5, 0.5};  // empty range: widened, no division by zero
  EXPECT_NO_THROW(plot_slice(g, mixed, {}, fixed_range, dir / "fixed_range.png"));
  expect_png(dir / "fixed_range.png", 800, 700);
}

TEST(PlotSlice, BadArgumentsThrow) {
  const Grid g(GridSpec{{-1, -1}, {1, 1}, {11, 11}, {}});
  const auto v = sample(g, [](const double* x) { return x[0]; });
  const fs::path dir = test_dir();
  EXPECT_THROW(plot_slice(g, v, {0, 0, {}}, {}, dir / "a.png"), std::invalid_argument);
  PlotOptions tiny;
  tiny.width = 50;
  EXPECT_THROW(plot_slice(g, v, {}, tiny, dir / "a.png"), std::invalid_argument);
  PlotOptions bad_range;
  bad_range.value_range = std::pair{1.0, -1.0};
  EXPECT_THROW(plot_slice(g, v, {}, bad_range, dir / "a.png"), std::invalid_argument);
  PlotOptions bad_level;
  bad_level.level = std::nan("");
  EXPECT_THROW(plot_slice(g, v, {}, bad_level, dir / "a.png"), std::invalid_argument);
  PlotOptions bad_overlay;
  bad_overlay.circles = {{0, 0, -1}};
  EXPECT_THROW(plot_slice(g, v, {}, bad_overlay, dir / "a.png"), std::invalid_argument);
  EXPECT_FALSE(fs::exists(dir / "a.png"));
}

TEST(PlotSlice, UnwritablePathThrowsNamingIt) {
  const fs::path dir = test_dir();
  fs::create_directories(dir);
  const fs::path file = dir / "not_a_directory";
  std::ofstream(file) << "x";
  const Grid g(GridSpec{{-1, -1}, {1, 1}, {11, 11}, {}});
  const auto v = sample(g, [](const double* x) { return x[0]; });
  const fs::path png = file / "plot.png";
  try {
    plot_slice(g, v, {}, {}, png);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(png.string()));
  }
}

TEST(PlotHeatmap, DrawsAnotherSlicesContour) {
  const Slice heat = radial_slice(61, 0.2);
  Slice other = radial_slice(121, 0.6);
  other.x_lo = other.y_lo = -1.5;  // a different extent and resolution
  other.x_hi = other.y_hi = 1.5;
  PlotOptions o;
  o.title = "critic";
  o.axis_names = {"x_rel", "y_rel"};
  o.colorbar_label = "Q";
  const fs::path dir = test_dir();
  plot_heatmap(heat, o, dir / "heat.png", &other);
  expect_png(dir / "heat.png", 800, 700);
  plot_heatmap(heat, o, dir / "own.png");
  expect_png(dir / "own.png", 800, 700);
  EXPECT_NE(read_bytes(dir / "heat.png"), read_bytes(dir / "own.png"));
  EXPECT_THROW(plot_heatmap(Slice{}, o, dir / "bad.png"), std::invalid_argument);
  Slice broken = other;
  broken.values.pop_back();
  EXPECT_THROW(plot_heatmap(heat, o, dir / "bad.png", &broken), std::invalid_argument);
}

}  // namespace
}  // namespace hjarl::hj
