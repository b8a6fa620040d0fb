#pragma once
// Drawing helpers of the evaluation figures (OpenCV), private to hjarl_eval. Lines are drawn anti-aliased with
// sub-pixel coordinates (fixed point, 4 fractional bits) so contours land where they are computed.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace hjarl::eval::figure {

inline constexpr int kShift = 4;
inline constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

inline cv::Point fixed(const cv::Point2d& p) {
  return {static_cast<int>(std::lround(p.x * (1 << kShift))), static_cast<int>(std::lround(p.y * (1 << kShift)))};
}

inline void draw_line(cv::Mat& img, cv::Point2d a, cv::Point2d b, const cv::Scalar& c, int thickness) {
  cv::line(img, fixed(a), fixed(b), c, thickness, cv::LINE_AA, kShift);
}
inline void draw_rectangle(cv::Mat& img, cv::Point2d a, cv::Point2d b, const cv::Scalar& c, int thickness) {
  cv::rectangle(img, fixed(a), fixed(b), c, thickness, cv::LINE_AA, kShift);
}
inline void draw_circle(cv::Mat& img, cv::Point2d centre, double radius, const cv::Scalar& c, int thickness) {
  cv::circle(img, fixed(centre), static_cast<int>(std::lround(radius * (1 << kShift))), c, thickness, cv::LINE_AA,
             kShift);
}

inline int text_width(const std::string& s, double scale, int thickness) {
  int baseline = 0;
  return cv::getTextSize(s, kFont, scale, thickness, &baseline).width;
}
inline void put_text(cv::Mat& img, const std::string& s, int x, int y_baseline, double scale, int thickness) {
  cv::putText(img, s, {x, y_baseline}, kFont, scale, cv::Scalar(0, 0, 0), thickness, cv::LINE_AA);
}
inline void put_text_centred(cv::Mat& img, const std::string& s, int x_centre, int y_baseline, double scale,
                             int thickness) {
  put_text(img, s, x_centre - text_width(s, scale, thickness) / 2, y_baseline, scale, thickness);
}

// A tick step of 1, 2, 2.5 or 5 x 10^k giving at most max_n + 1 ticks over [lo, hi].
inline double nice_step(double lo, double hi, int max_n) {
  const double raw = (hi - lo) / max_n;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    if (m * p >= raw) return m * p;
  }
  return 10 * p;
}

inline std::string tick_label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::fabs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

// Frame of the plot area (w x h pixels from (left, top)) over [x_lo, x_hi] x [y_lo, y_hi] (y up), ticks,
// tick labels and axis labels.
inline void draw_axes(cv::Mat& img, int left, int top, int w, int h, double x_lo, double x_hi, double y_lo,
                      double y_hi, const std::string& x_label, const std::string& y_label) {
  const cv::Scalar black(0, 0, 0);
  cv::rectangle(img, cv::Point(left, top), cv::Point(left + w, top + h), black, 1);
  const double xs = nice_step(x_lo, x_hi, 8), ys = nice_step(y_lo, y_hi, 8);
  for (double v = std::ceil(x_lo / xs - 1e-9) * xs; v <= x_hi + 1e-9 * xs; v += xs) {
    const int x = left + static_cast<int>(std::lround((v - x_lo) / (x_hi - x_lo) * w));
    cv::line(img, cv::Point(x, top + h), cv::Point(x, top + h + 6), black, 1);
    put_text_centred(img, tick_label(v), x, top + h + 24, 0.45, 1);
  }
  for (double v = std::ceil(y_lo / ys - 1e-9) * ys; v <= y_hi + 1e-9 * ys; v += ys) {
    const int y = top + static_cast<int>(std::lround((y_hi - v) / (y_hi - y_lo) * h));
    cv::line(img, cv::Point(left - 6, y), cv::Point(left, y), black, 1);
    const std::string s = tick_label(v);
    put_text(img, s, left - 10 - text_width(s, 0.45, 1), y + 5, 0.45, 1);
  }
  put_text_centred(img, x_label, left + w / 2, top + h + 48, 0.6, 1);
  // The y label horizontally, left of the tick labels: OpenCV cannot rotate text.
  put_text(img, y_label, 8, top + h / 2, 0.6, 1);
}

inline void write_png(const cv::Mat& img, const std::filesystem::path& png) {
  if (png.has_parent_path()) std::filesystem::create_directories(png.parent_path());
  bool ok = false;
  try {
    // Maximum zlib compression: the figures are committed, and they are flat colour fields that compress well.
    ok = cv::imwrite(png.string(), img, {cv::IMWRITE_PNG_COMPRESSION, 9});
  } catch (const cv::Exception& e) {
    throw std::runtime_error("cannot write the figure " + png.string() + ": " + e.what());
  }
  if (!ok) throw std::runtime_error("cannot write the figure " + png.string());
}

}  // namespace hjarl::eval::figure
