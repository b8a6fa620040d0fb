#include "hjarl/hj/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <system_error>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace hjarl::hj {
namespace {

namespace fs = std::filesystem;

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string dim_label(int d) { return "dimension " + std::to_string(d); }

// ---------------------------------------------------------------------------------------------------------
// Slice extraction
// ---------------------------------------------------------------------------------------------------------

// The fixed value of every dimension (the centre when spec.fixed is empty), validated.
std::vector<double> resolve_fixed(const Grid& grid, const std::vector<float>& values, const SliceSpec& spec) {
  const int nd = grid.ndim();
  if (nd < 2)
    throw std::invalid_argument("extract_slice: the grid has " + std::to_string(nd) +
                                " dimension(s); a 2D slice needs at least 2");
  if (spec.x_dim < 0 || spec.x_dim >= nd)
    throw std::invalid_argument("extract_slice: x_dim = " + std::to_string(spec.x_dim) + " is out of range [0, " +
                                std::to_string(nd) + ")");
  if (spec.y_dim < 0 || spec.y_dim >= nd)
    throw std::invalid_argument("extract_slice: y_dim = " + std::to_string(spec.y_dim) + " is out of range [0, " +
                                std::to_string(nd) + ")");
  if (spec.x_dim == spec.y_dim)
    throw std::invalid_argument("extract_slice: x_dim and y_dim are both " + std::to_string(spec.x_dim) +
                                "; they must differ");
  if (static_cast<Index>(values.size()) != grid.size())
    throw std::invalid_argument("extract_slice: values has " + std::to_string(values.size()) +
                                " entries but the grid (" + grid.describe() + ") has " +
                                std::to_string(grid.size()) + " nodes");
  if (!spec.fixed.empty() && static_cast<int>(spec.fixed.size()) != nd)
    throw std::invalid_argument("extract_slice: fixed has " + std::to_string(spec.fixed.size()) +
                                " values; expected none (grid centre) or " + std::to_string(nd) +
                                " (one per dimension)");
  std::vector<double> fixed(nd);
  for (int d = 0; d < nd; ++d) {
    if (d == spec.x_dim || d == spec.y_dim || spec.fixed.empty()) {
      fixed[d] = 0.5 * (grid.lo(d) + grid.hi(d));
      continue;
    }
    const double v = spec.fixed[d];
    if (!std::isfinite(v))
      throw std::invalid_argument("extract_slice: fixed value " + num(v) + " for " + dim_label(d) +
                                  " is not finite");
    if (!grid.periodic(d)) {
      const double eps = 1e-9 * (grid.hi(d) - grid.lo(d));
      if (v < grid.lo(d) - eps || v > grid.hi(d) + eps)
        throw std::invalid_argument("extract_slice: fixed value " + num(v) + " for " + dim_label(d) +
                                    " is outside its bounds [" + num(grid.lo(d)) + ", " + num(grid.hi(d)) + "]");
    }
    fixed[d] = v;
  }
  return fixed;
}

struct Bracket {
  int i0 = 0, i1 = 0;
  double t = 0.0;  // weight of i1
};

// The two nodes of dimension d around value v and the linear weight of the upper one.
Bracket bracket(const Grid& grid, int d, double v) {
  const int n = grid.points(d);
  const double h = grid.spacing(d);
  Bracket b;
  if (grid.periodic(d)) {
    double w = std::fmod(v - grid.lo(d), grid.period(d));
    if (w < 0) w += grid.period(d);
    const double u = w / h;
    const double f = std::floor(u);
    b.t = std::clamp(u - f, 0.0, 1.0);
    b.i0 = static_cast<int>(f) % n;  // f == n when w rounds up to the period
    if (b.i0 < 0) b.i0 += n;
    b.i1 = (b.i0 + 1) % n;
  } else {
    const double u = std::clamp((v - grid.lo(d)) / h, 0.0, static_cast<double>(n - 1));
    b.i0 = std::min(static_cast<int>(std::floor(u)), n - 2);
    b.i1 = b.i0 + 1;
    b.t = std::clamp(u - b.i0, 0.0, 1.0);
  }
  return b;
}

void check_slice(const Slice& s, const char* who) {
  const std::string w = who;
  if (s.nx < 2 || s.ny < 2)
    throw std::invalid_argument(w + ": slice must have at least 2x2 nodes, got " + std::to_string(s.nx) + "x" +
                                std::to_string(s.ny));
  if (s.values.size() != static_cast<std::size_t>(s.nx) * static_cast<std::size_t>(s.ny))
    throw std::invalid_argument(w + ": slice has " + std::to_string(s.values.size()) + " values, expected nx*ny = " +
                                std::to_string(static_cast<std::size_t>(s.nx) * s.ny));
  if (!std::isfinite(s.x_lo) || !std::isfinite(s.x_hi) || !(s.x_hi > s.x_lo))
    throw std::invalid_argument(w + ": slice x extent [" + num(s.x_lo) + ", " + num(s.x_hi) +
                                "] must be finite with x_lo < x_hi");
  if (!std::isfinite(s.y_lo) || !std::isfinite(s.y_hi) || !(s.y_hi > s.y_lo))
    throw std::invalid_argument(w + ": slice y extent [" + num(s.y_lo) + ", " + num(s.y_hi) +
                                "] must be finite with y_lo < y_hi");
}

// ---------------------------------------------------------------------------------------------------------
// Colours and ticks
// ---------------------------------------------------------------------------------------------------------

// ColorBrewer RdBu (11 classes), from blue (t = 0) through white (t = 0.5) to red (t = 1); RGB.
constexpr std::array<std::array<double, 3>, 11> kDiverging{{{5, 48, 97},
                                                            {33, 102, 172},
                                                            {67, 147, 195},
                                                            {146, 197, 222},
                                                            {209, 229, 240},
                                                            {247, 247, 247},
                                                            {253, 219, 199},
                                                            {244, 165, 130},
                                                            {214, 96, 77},
                                                            {178, 24, 43},
                                                            {103, 0, 31}}};
const cv::Vec3b kNanColour(170, 170, 170);

cv::Vec3b diverging(double t) {
  t = std::clamp(t, 0.0, 1.0) * (kDiverging.size() - 1);
  const int i = std::min(static_cast<int>(t), static_cast<int>(kDiverging.size()) - 2);
  const double f = t - i;
  const auto& a = kDiverging[i];
  const auto& b = kDiverging[i + 1];
  auto c = [&](int k) { return cv::saturate_cast<uchar>(a[k] + f * (b[k] - a[k])); };
  return {c(2), c(1), c(0)};  // BGR
}

// Maps values to [0, 1] with `level` at 0.5: below it linearly onto [0, 0.5] down to lo, above onto
// [0.5, 1] up to hi (a two-slope norm, linear when the range is symmetric about the level).
struct Norm {
  double lo, hi, level;
  double operator()(double v) const {
    if (v >= level) {
      const double up = hi - level;
      return up > 0 ? 0.5 + 0.5 * std::min(1.0, (v - level) / up) : 1.0;
    }
    const double dn = level - lo;
    return dn > 0 ? 0.5 - 0.5 * std::min(1.0, (level - v) / dn) : 0.0;
  }
};

// "Nice" ticks (1, 2, 2.5, 5 x 10^k steps) within [lo, hi], about max_n of them at most.
struct Ticks {
  std::vector<double> values;
  std::vector<std::string> labels;
  double step = 1.0;
};

Ticks nice_ticks(double lo, double hi, int max_n) {
  Ticks t;
  max_n = std::max(max_n, 1);
  const double span = hi - lo;
  if (!(span > 0) || !std::isfinite(span)) return t;
  const double raw = span / max_n;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double r = raw / mag;
  const double m = r <= 1.0 ? 1.0 : r <= 2.0 ? 2.0 : r <= 2.5 ? 2.5 : r <= 5.0 ? 5.0 : 10.0;
  t.step = m * mag;
  const double first = std::ceil(lo / t.step - 1e-9);
  const double last = std::floor(hi / t.step + 1e-9);
  if (!(last - first < 1000)) return t;
  int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(t.step) + 1e-9)));
  if (m == 2.5) ++decimals;
  const double biggest = std::max(std::abs(first), std::abs(last)) * t.step;
  const bool general = decimals > 6 || biggest >= 1e6;
  // In %g form, enough significant digits to tell neighbouring ticks apart (large offset, small step).
  const int digits = std::clamp(static_cast<int>(std::ceil(std::log10(std::max(biggest, t.step) / t.step) + 1e-9)) +
                                    1 + (m == 2.5 ? 1 : 0),
                                2, 15);
  for (double k = first; k <= last; k += 1.0) {
    double v = k * t.step;
    if (std::abs(v) < 1e-9 * t.step) v = 0.0;
    char buf[64];
    if (general)
      std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    else
      std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    t.values.push_back(v);
    t.labels.emplace_back(buf);
  }
  return t;
}

// ---------------------------------------------------------------------------------------------------------
// Drawing helpers
// ---------------------------------------------------------------------------------------------------------

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr int kShift = 4;  // sub-pixel bits of the anti-aliased drawing calls
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kRectColour(0, 150, 0);
const cv::Scalar kCircleColour(150, 0, 150);

struct Font {
  double scale;
  int thickness;
  cv::Size size(const std::string& s, int* baseline = nullptr) const {
    int b = 0;
    const cv::Size z = cv::getTextSize(s, kFont, scale, thickness, &b);
    if (baseline) *baseline = b;
    return z;
  }
  int height() const {  // ascent + descent of a typical label
    int b = 0;
    const cv::Size z = cv::getTextSize("0Ag", kFont, scale, thickness, &b);
    return z.height + b;
  }
  int ascent() const { return cv::getTextSize("0A", kFont, scale, thickness, nullptr).height; }
  int width(const std::string& s) const { return size(s).width; }
  void put(cv::Mat& img, const std::string& s, int x, int y_baseline, const cv::Scalar& colour = kBlack) const {
    cv::putText(img, s, {x, y_baseline}, kFont, scale, colour, thickness, cv::LINE_AA);
  }
};

int max_width(const Font& f, const std::vector<std::string>& labels) {
  int w = 0;
  for (const auto& s : labels) w = std::max(w, f.width(s));
  return w;
}

// Fixed-point coordinate for the kShift drawing calls, clamped so far-away overlays cannot overflow.
int fixed_point(double p) {
  p = std::clamp(p, -1e5, 1e5);
  return static_cast<int>(std::lround(p * (1 << kShift)));
}

// Text rotated by 90 degrees (reading bottom to top), its top-left corner at (x, y).
void put_vertical(cv::Mat& img, const Font& f, const std::string& s, int x, int y) {
  int base = 0;
  const cv::Size z = f.size(s, &base);
  cv::Mat tile(z.height + base + 4, z.width + 4, CV_8UC3, cv::Scalar::all(255));
  f.put(tile, s, 2, 2 + z.height);
  cv::Mat rotated;
  cv::rotate(tile, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const cv::Rect want(x, y, rotated.cols, rotated.rows);
  const cv::Rect inside = want & cv::Rect(0, 0, img.cols, img.rows);
  if (inside.empty()) return;
  cv::Mat dst = img(inside);
  cv::Mat src = rotated(cv::Rect(inside.x - want.x, inside.y - want.y, inside.width, inside.height));
  cv::min(dst, src, dst);  // dark text over the (white) margin
}

// Centres text horizontally on cx, keeping it inside [margin, cols - margin].
int centred_x(const cv::Mat& img, int text_width, double cx, int margin) {
  int x = static_cast<int>(std::lround(cx - 0.5 * text_width));
  x = std::min(x, img.cols - margin - text_width);
  return std::max(x, margin);
}

// The largest scale <= f.scale at which s fits in `width` pixels (not below 40 % of it).
Font fit(Font f, const std::string& s, int width) {
  const double min_scale = 0.4 * f.scale;
  while (f.width(s) > width && f.scale > min_scale) f.scale *= 0.92;
  return f;
}

double sample_bilinear(const Slice& s, double x, double y) {
  const double fx = std::clamp((x - s.x_lo) / (s.x_hi - s.x_lo) * (s.nx - 1), 0.0, double(s.nx - 1));
  const double fy = std::clamp((y - s.y_lo) / (s.y_hi - s.y_lo) * (s.ny - 1), 0.0, double(s.ny - 1));
  const int i = std::min(static_cast<int>(fx), s.nx - 2);
  const int j = std::min(static_cast<int>(fy), s.ny - 2);
  const double tx = fx - i, ty = fy - j;
  const std::size_t k = static_cast<std::size_t>(j) * s.nx + i;
  const double a = s.values[k], b = s.values[k + 1];
  const double c = s.values[k + s.nx], d = s.values[k + s.nx + 1];
  if (std::isfinite(a) && std::isfinite(b) && std::isfinite(c) && std::isfinite(d))
    return (1 - ty) * ((1 - tx) * a + tx * b) + ty * ((1 - tx) * c + tx * d);
  // Near a NaN (or an infinity) show the nearest node as it is.
  const int ni = static_cast<int>(std::lround(fx)), nj = static_cast<int>(std::lround(fy));
  return s.values[static_cast<std::size_t>(nj) * s.nx + ni];
}

std::pair<double, double> colour_range(const Slice& s, const PlotOptions& o) {
  double lo, hi;
  if (o.value_range) {
    lo = o.value_range->first;
    hi = o.value_range->second;
    if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi)
      throw std::invalid_argument("plot: value_range [" + num(lo) + ", " + num(hi) +
                                  "] must be finite with lo <= hi");
  } else {
    double mn = std::numeric_limits<double>::infinity(), mx = -mn;
    for (float v : s.values)
      if (std::isfinite(v)) {
        mn = std::min(mn, double(v));
        mx = std::max(mx, double(v));
      }
    if (!(mn <= mx)) {  // no finite value at all
      lo = o.level - 1.0;
      hi = o.level + 1.0;
    } else if (o.symmetric_colors) {
      const double m = std::max(std::abs(mn - o.level), std::abs(mx - o.level));
      lo = o.level - m;
      hi = o.level + m;
    } else {
      lo = mn;
      hi = mx;
    }
  }
  if (!(hi > lo)) {  // constant values: open a range around them so nothing divides by zero
    const double mid = 0.5 * (lo + hi);
    const double half = std::max(1.0, 1e-3 * std::abs(mid));
    lo = mid - half;
    hi = mid + half;
  }
  return {lo, hi};
}

void validate_options(const PlotOptions& o) {
  if (o.width < 200 || o.height < 150 || o.width > 20000 || o.height > 20000)
    throw std::invalid_argument("plot: image size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
                                " must be between 200x150 and 20000x20000");
  if (!std::isfinite(o.level)) throw std::invalid_argument("plot: level " + num(o.level) + " is not finite");
  for (const auto& r : o.rectangles)
    for (double v : r)
      if (!std::isfinite(v)) throw std::invalid_argument("plot: rectangle overlay with a non-finite coordinate");
  for (const auto& c : o.circles) {
    for (double v : c)
      if (!std::isfinite(v)) throw std::invalid_argument("plot: circle overlay with a non-finite value");
    if (c[2] < 0) throw std::invalid_argument("plot: circle overlay with negative radius " + num(c[2]));
  }
}

// ---------------------------------------------------------------------------------------------------------
// The figure
// ---------------------------------------------------------------------------------------------------------

cv::Mat render(const Slice& heat, const PlotOptions& o, const std::string& xlabel, const std::string& ylabel,
               const std::string& subtitle, const Slice& contour) {
  const int W = o.width, H = o.height;
  const double s = std::clamp(std::min(W / 800.0, H / 700.0), 0.7, 3.0);  // small images keep legible text
  const int line = std::max(1, static_cast<int>(std::lround(s)));
  const Font tick_font{0.45 * s, line};
  const Font label_font{0.6 * s, line};
  const Font title_font_full{0.75 * s, std::max(1, static_cast<int>(std::lround(2 * s)))};
  const Font sub_font_full{0.5 * s, line};
  const int pad = static_cast<int>(std::lround(12 * s));
  const int gap = static_cast<int>(std::lround(6 * s));
  const int tick_len = static_cast<int>(std::lround(5 * s));
  const int cb_w = static_cast<int>(std::lround(18 * s));
  const int cb_gap = static_cast<int>(std::lround(16 * s));

  const Font title_font = fit(title_font_full, o.title, W - 2 * pad);
  const Font sub_font = fit(sub_font_full, subtitle, W - 2 * pad);

  const auto [vlo, vhi] = colour_range(heat, o);
  const Norm norm{vlo, vhi, o.level};
  const double xs = heat.x_hi - heat.x_lo, ys = heat.y_hi - heat.y_lo;

  // Margins. The top one holds the title lines, the colour-bar label and half a tick label.
  int top = pad;
  if (!o.title.empty()) top += title_font.height() + gap;
  if (!subtitle.empty()) top += sub_font.height() + gap;
  if (!o.colorbar_label.empty()) top += label_font.height() + gap;
  top += tick_font.height() / 2 + gap;
  const int bottom = tick_len + gap + tick_font.height() + 2 * gap + label_font.height() + pad;
  const int ylabel_w = ylabel.empty() ? 0 : label_font.height() + 4 + gap;

  // Plot area and ticks depend on each other through the tick-label widths: iterate to a fixed point.
  int y_label_w = tick_font.width("-0.00"), cb_label_w = tick_font.width("-0.00");
  int px0 = 0, py0 = 0, pw = 0, ph = 0;
  Ticks xt, yt, ct;
  for (int iter = 0; iter < 4; ++iter) {
    const int left = pad + ylabel_w + y_label_w + gap + tick_len;
    const int right = cb_gap + cb_w + tick_len + gap + cb_label_w + pad;
    const int aw = W - left - right, ah = H - top - bottom;
    if (aw < 40 || ah < 40)
      throw std::invalid_argument("plot: image " + std::to_string(W) + "x" + std::to_string(H) +
                                  " is too small for the labels");
    pw = aw;
    ph = ah;
    const double ratio = xs / ys;
    if (o.equal_aspect && ratio >= 0.5 && ratio <= 2.0) {
      const double ppu = std::min(aw / xs, ah / ys);
      pw = std::clamp(static_cast<int>(std::lround(xs * ppu)), 1, aw);
      ph = std::clamp(static_cast<int>(std::lround(ys * ppu)), 1, ah);
    }
    px0 = left + (aw - pw) / 2;
    py0 = top + (ah - ph) / 2;

    // x ticks: as many as fit without the labels touching.
    for (int n = std::max(2, static_cast<int>(pw / (45 * s))); n >= 2; --n) {
      xt = nice_ticks(heat.x_lo, heat.x_hi, n);
      if (xt.step / xs * pw >= max_width(tick_font, xt.labels) + 2 * gap) break;
    }
    const int ny_ticks = std::max(2, static_cast<int>(ph / (50 * s)));
    yt = nice_ticks(heat.y_lo, heat.y_hi, ny_ticks);
    ct = nice_ticks(vlo, vhi, ny_ticks);
    const int new_y = max_width(tick_font, yt.labels), new_c = max_width(tick_font, ct.labels);
    if (new_y <= y_label_w && new_c <= cb_label_w && iter > 0) break;
    y_label_w = std::max(new_y, iter == 0 ? 0 : y_label_w);
    cb_label_w = std::max(new_c, iter == 0 ? 0 : cb_label_w);
  }

  cv::Mat img(H, W, CV_8UC3, cv::Scalar::all(255));

  // Heat map: each pixel centre samples the slice bilinearly.
  cv::Mat plot = img(cv::Rect(px0, py0, pw, ph));
  for (int r = 0; r < ph; ++r) {
    const double y = heat.y_hi - (r + 0.5) / ph * ys;
    auto* row = plot.ptr<cv::Vec3b>(r);
    for (int c = 0; c < pw; ++c) {
      const double x = heat.x_lo + (c + 0.5) / pw * xs;
      const double v = sample_bilinear(heat, x, y);
      row[c] = std::isnan(v) ? kNanColour : diverging(norm(v));
    }
  }

  // Plot coordinates -> pixel coordinates inside `plot` (pixel centres at integers).
  auto to_px = [&](double x) { return (x - heat.x_lo) / xs * pw - 0.5; };
  auto to_py = [&](double y) { return (heat.y_hi - y) / ys * ph - 0.5; };

  // The level contour: thick, anti-aliased, with sub-pixel end points.
  const int contour_th = std::max(2, static_cast<int>(std::lround(2.5 * s)));
  for (const auto& g : level_segments(contour, o.level))
    cv::line(plot, {fixed_point(to_px(g[0])), fixed_point(to_py(g[1]))},
             {fixed_point(to_px(g[2])), fixed_point(to_py(g[3]))}, kBlack, contour_th, cv::LINE_AA, kShift);

  // Overlays.
  const int overlay_th = std::max(2, static_cast<int>(std::lround(2 * s)));
  for (const auto& q : o.rectangles) {
    const double x0 = std::min(q[0], q[1]), x1 = std::max(q[0], q[1]);
    const double y0 = std::min(q[2], q[3]), y1 = std::max(q[2], q[3]);
    cv::rectangle(plot, cv::Point(fixed_point(to_px(x0)), fixed_point(to_py(y1))),
                  cv::Point(fixed_point(to_px(x1)), fixed_point(to_py(y0))), kRectColour, overlay_th, cv::LINE_AA,
                  kShift);
  }
  for (const auto& q : o.circles) {
    const int ax = std::max(0, fixed_point(q[2] / xs * pw)), ay = std::max(0, fixed_point(q[2] / ys * ph));
    cv::ellipse(plot, cv::Point(fixed_point(to_px(q[0])), fixed_point(to_py(q[1]))), cv::Size(ax, ay), 0, 0, 360,
                kCircleColour, overlay_th, cv::LINE_AA, kShift);
  }

  // Frame, ticks and tick labels.
  cv::rectangle(img, cv::Point(px0 - 1, py0 - 1), cv::Point(px0 + pw, py0 + ph), kBlack, 1);
  const int tick_asc = tick_font.ascent();
  for (std::size_t k = 0; k < xt.values.size(); ++k) {
    const int x = px0 + static_cast<int>(std::lround(to_px(xt.values[k])));
    cv::line(img, {x, py0 + ph}, {x, py0 + ph + tick_len}, kBlack, 1);
    const int w = tick_font.width(xt.labels[k]);
    tick_font.put(img, xt.labels[k], centred_x(img, w, x, 2), py0 + ph + tick_len + gap + tick_asc);
  }
  for (std::size_t k = 0; k < yt.values.size(); ++k) {
    const int y = py0 + static_cast<int>(std::lround(to_py(yt.values[k])));
    cv::line(img, {px0 - 1 - tick_len, y}, {px0 - 1, y}, kBlack, 1);
    const int w = tick_font.width(yt.labels[k]);
    tick_font.put(img, yt.labels[k], px0 - 1 - tick_len - gap - w, y + tick_asc / 2);
  }

  // Axis labels.
  if (!xlabel.empty()) {
    const Font f = fit(label_font, xlabel, W - 2 * pad);
    const int w = f.width(xlabel);
    f.put(img, xlabel, centred_x(img, w, px0 + 0.5 * pw, pad),
          py0 + ph + tick_len + gap + tick_font.height() + 2 * gap + f.ascent());
  }
  if (!ylabel.empty()) {
    const Font f = fit(label_font, ylabel, H - 2 * pad);
    const int w = f.width(ylabel);
    const int x = px0 - 1 - tick_len - gap - y_label_w - gap - (label_font.height() + 4);
    put_vertical(img, f, ylabel, std::max(0, x), static_cast<int>(py0 + 0.5 * ph - 0.5 * (w + 4)));
  }

  // Colour bar, linear in value; the contour level is marked on it.
  const int cbx = px0 + pw + cb_gap;
  cv::Mat bar = img(cv::Rect(cbx, py0, cb_w, ph));
  for (int r = 0; r < ph; ++r) {
    const double v = vhi - (r + 0.5) / ph * (vhi - vlo);
    bar.row(r).setTo(cv::Scalar(diverging(norm(v))));
  }
  if (o.level >= vlo && o.level <= vhi) {
    const double yl = (vhi - o.level) / (vhi - vlo) * ph - 0.5;
    cv::line(bar, {0, fixed_point(yl)}, {fixed_point(cb_w - 1.0), fixed_point(yl)}, kBlack, std::max(1, line + 1),
             cv::LINE_AA, kShift);
  }
  cv::rectangle(img, cv::Point(cbx - 1, py0 - 1), cv::Point(cbx + cb_w, py0 + ph), kBlack, 1);
  for (std::size_t k = 0; k < ct.values.size(); ++k) {
    const int y = py0 + static_cast<int>(std::lround((vhi - ct.values[k]) / (vhi - vlo) * ph - 0.5));
    cv::line(img, {cbx + cb_w, y}, {cbx + cb_w + tick_len, y}, kBlack, 1);
    tick_font.put(img, ct.labels[k], cbx + cb_w + tick_len + gap, y + tick_asc / 2);
  }
  if (!o.colorbar_label.empty()) {
    const Font f = fit(label_font, o.colorbar_label, W - cbx - pad);
    const int w = f.width(o.colorbar_label);
    f.put(img, o.colorbar_label, centred_x(img, w, cbx + 0.5 * cb_w, 2),
          py0 - tick_font.height() / 2 - gap - (f.height() - f.ascent()));
  }

  // Title and subtitle, centred over the plot.
  int y = pad;
  if (!o.title.empty()) {
    const int w = title_font.width(o.title);
    title_font.put(img, o.title, centred_x(img, w, px0 + 0.5 * pw, pad), y + title_font.ascent());
    y += title_font.height() + gap;
  }
  if (!subtitle.empty()) {
    const int w = sub_font.width(subtitle);
    sub_font.put(img, subtitle, centred_x(img, w, px0 + 0.5 * pw, pad), y + sub_font.ascent());
  }
  return img;
}

void write_png(const cv::Mat& img, const fs::path& png) {
  if (png.empty()) throw std::invalid_argument("plot: empty output path");
  const fs::path parent = png.parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec)
      throw std::runtime_error("plot: cannot create directory '" + parent.string() + "' for '" + png.string() +
                               "': " + ec.message());
  }
  bool ok = false;
  try {
    ok = cv::imwrite(png.string(), img);
  } catch (const cv::Exception& e) {
    throw std::runtime_error("plot: cannot write '" + png.string() + "': " + e.err);
  }
  if (!ok) throw std::runtime_error("plot: cannot write '" + png.string() + "'");
}

std::string axis_name(const std::vector<std::string>& names, std::size_t i, const std::string& fallback) {
  return i < names.size() && !names[i].empty() ? names[i] : fallback;
}

// "x0", "x1", ... (built by appending: GCC 12 -O3 warns falsely (-Wrestrict) on "x" + std::to_string(d)).
std::string default_dim_name(int d) {
  std::string s = "x";
  s += std::to_string(d);
  return s;
}

}  // namespace

Slice extract_slice(const Grid& grid, const std::vector<float>& values, const SliceSpec& spec) {
  const std::vector<double> fixed = resolve_fixed(grid, values, spec);
  const int nd = grid.ndim();
  const int dx = spec.x_dim, dy = spec.y_dim;

  // The 2^k corners of the fixed dimensions around the fixed point (only those with a positive weight,
  // so a NaN at a node the point does not touch cannot leak in).
  std::vector<std::pair<Index, double>> corners{{0, 1.0}};
  for (int d = 0; d < nd; ++d) {
    if (d == dx || d == dy) continue;
    const Bracket b = bracket(grid, d, fixed[d]);
    std::vector<std::pair<Index, double>> next;
    for (const auto& [off, w] : corners) {
      if (1.0 - b.t > 0) next.emplace_back(off + b.i0 * grid.stride(d), w * (1.0 - b.t));
      if (b.t > 0) next.emplace_back(off + b.i1 * grid.stride(d), w * b.t);
    }
    corners = std::move(next);
  }

  const int nxg = grid.points(dx), nyg = grid.points(dy);
  Slice s;
  s.nx = nxg + (grid.periodic(dx) ? 1 : 0);
  s.ny = nyg + (grid.periodic(dy) ? 1 : 0);
  s.x_lo = grid.lo(dx);
  s.x_hi = grid.hi(dx);
  s.y_lo = grid.lo(dy);
  s.y_hi = grid.hi(dy);
  s.values.resize(static_cast<std::size_t>(s.nx) * s.ny);
  for (int j = 0; j < s.ny; ++j) {
    const Index by = static_cast<Index>(j % nyg) * grid.stride(dy);
    for (int i = 0; i < s.nx; ++i) {
      const Index base = by + static_cast<Index>(i % nxg) * grid.stride(dx);
      double v = 0.0;
      for (const auto& [off, w] : corners) v += w * values[static_cast<std::size_t>(base + off)];
      s.values[static_cast<std::size_t>(j) * s.nx + i] = static_cast<float>(v);
    }
  }
  return s;
}

std::vector<std::array<double, 4>> level_segments(const Slice& s, double level) {
  check_slice(s, "level_segments");
  if (!std::isfinite(level)) throw std::invalid_argument("level_segments: level " + num(level) + " is not finite");
  const double dx = (s.x_hi - s.x_lo) / (s.nx - 1), dy = (s.y_hi - s.y_lo) / (s.ny - 1);
  auto at = [&](int i, int j) { return static_cast<double>(s.values[static_cast<std::size_t>(j) * s.nx + i]); };
  // Crossing on the edge from node (i0, j0) to (i1, j1); every edge is always taken in the same direction
  // (increasing index), so neighbouring cells compute bit-identical shared end points.
  auto cross = [&](int i0, int j0, double v0, int i1, int j1, double v1) {
    const double t = std::clamp((level - v0) / (v1 - v0), 0.0, 1.0);
    return std::array<double, 2>{s.x_lo + (i0 + t * (i1 - i0)) * dx, s.y_lo + (j0 + t * (j1 - j0)) * dy};
  };
  std::vector<std::array<double, 4>> out;
  auto emit = [&](const std::array<double, 2>& p, const std::array<double, 2>& q) {
    if (p[0] != q[0] || p[1] != q[1]) out.push_back({p[0], p[1], q[0], q[1]});
  };
  for (int j = 0; j + 1 < s.ny; ++j) {
    for (int i = 0; i + 1 < s.nx; ++i) {
      const double a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      if (std::isnan(a) || std::isnan(b) || std::isnan(c) || std::isnan(d)) continue;
      const bool A = a >= level, B = b >= level, C = c >= level, D = d >= level;
      if (A == B && B == C && C == D) continue;
      // Edges: 0 bottom (a-b), 1 right (b-c), 2 top (d-c), 3 left (a-d).
      std::array<std::array<double, 2>, 4> p{};
      std::array<bool, 4> has{A != B, B != C, D != C, A != D};
      if (has[0]) p[0] = cross(i, j, a, i + 1, j, b);
      if (has[1]) p[1] = cross(i + 1, j, b, i + 1, j + 1, c);
      if (has[2]) p[2] = cross(i, j + 1, d, i + 1, j + 1, c);
      if (has[3]) p[3] = cross(i, j, a, i, j + 1, d);
      const int count = has[0] + has[1] + has[2] + has[3];
      if (count == 2) {
        int e[2] = {0, 0}, n = 0;
        for (int k = 0; k < 4; ++k)
          if (has[k]) e[n++] = k;
        emit(p[e[0]], p[e[1]]);
      } else if (count == 4) {  // saddle: A == C != B == D
        const bool centre = 0.25 * (a + b + c + d) >= level;
        if (centre == A) {  // a and c connect through the centre: cut off corners b and d
          emit(p[0], p[1]);
          emit(p[2], p[3]);
        } else {  // b and d connect: cut off corners a and c
          emit(p[3], p[0]);
          emit(p[1], p[2]);
        }
      }
    }
  }
  return out;
}

void plot_heatmap(const Slice& slice, const PlotOptions& options, const std::filesystem::path& png,
                  const Slice* contour_of) {
  check_slice(slice, "plot_heatmap");
  if (contour_of) check_slice(*contour_of, "plot_heatmap (contour_of)");
  validate_options(options);
  const cv::Mat img = render(slice, options, axis_name(options.axis_names, 0, "x"),
                             axis_name(options.axis_names, 1, "y"), "", contour_of ? *contour_of : slice);
  write_png(img, png);
}

void plot_slice(const Grid& grid, const std::vector<float>& values, const SliceSpec& spec,
                const PlotOptions& options, const std::filesystem::path& png) {
  const Slice slice = extract_slice(grid, values, spec);
  validate_options(options);
  const std::vector<double> fixed = resolve_fixed(grid, values, spec);
  std::string subtitle;
  for (int d = 0; d < grid.ndim(); ++d) {
    if (d == spec.x_dim || d == spec.y_dim) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.4g", fixed[d]);
    subtitle += subtitle.empty() ? "slice at " : ", ";
    subtitle += axis_name(options.axis_names, d, default_dim_name(d));
    subtitle += " = ";
    subtitle += buf;
  }
  const cv::Mat img =
      render(slice, options, axis_name(options.axis_names, spec.x_dim, default_dim_name(spec.x_dim)),
             axis_name(options.axis_names, spec.y_dim, default_dim_name(spec.y_dim)), subtitle, slice);
  write_png(img, png);
}

}  // namespace hjarl::hj
