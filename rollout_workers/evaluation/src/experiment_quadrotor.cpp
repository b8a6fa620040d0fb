#include "hjarl/eval/experiment_quadrotor.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

#include "figure_common.hpp"
#include "report_format.hpp"

namespace hjarl::eval {

namespace fs = std::filesystem;
using nlohmann::json;

LearningCurve read_learning_curve(const fs::path& stats_jsonl, const std::string& label) {
  std::ifstream in(stats_jsonl);
  if (!in) throw std::runtime_error("cannot read the training stats " + stats_jsonl.string());
  LearningCurve c;
  c.label = label;
  int line_number = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_number;
    if (line.empty()) continue;
    const std::string where = stats_jsonl.string() + ":" + std::to_string(line_number);
    json j;
    try {
      j = json::parse(line);
    } catch (const std::exception& e) {
      throw std::runtime_error(where + ": not JSON (" + e.what() + ")");
    }
    if (!j.is_object() || !j.contains("total_steps") || !j["total_steps"].is_number())
      throw std::runtime_error(where + ": no total_steps: not a line of a run's stats.jsonl");
    if (j.value("episodes", 0) <= 0) continue;
    if (!j.contains("episode_length_mean") || !j["episode_length_mean"].is_number() ||
        !j.contains("episode_return_mean") || !j["episode_return_mean"].is_number())
      throw std::runtime_error(where + ": episodes finished but no episode_length_mean / episode_return_mean");
    c.steps.push_back(j["total_steps"].get<double>());
    c.episode_length.push_back(j["episode_length_mean"].get<double>());
    c.episode_return.push_back(j["episode_return_mean"].get<double>());
  }
  return c;
}

cv::Scalar learning_curve_colour(std::size_t k) {
  static const cv::Scalar kColours[] = {{40, 40, 220}, {200, 120, 30}, {60, 160, 60}, {170, 60, 170}, {0, 150, 230},
                                        {120, 120, 120}};
  return kColours[k % (sizeof kColours / sizeof kColours[0])];
}

namespace {

struct Range {
  double lo = std::numeric_limits<double>::infinity(), hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (std::isfinite(v)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  // A non-empty interval with a little room, or [0, 1] when nothing was added.
  Range padded() const {
    if (!(lo <= hi)) return {0.0, 1.0};
    const double span = hi - lo > 0 ? hi - lo : std::max(1.0, std::fabs(hi));
    return {lo - 0.05 * span, hi + 0.05 * span};
  }
};

void draw_panel(cv::Mat& img, int left, int top, int w, int h, const std::vector<LearningCurve>& curves,
                bool lengths, const std::string& y_label) {
  Range xr, yr;
  xr.add(0.0);
  for (const auto& c : curves) {
    for (double s : c.steps) xr.add(s);
    for (double v : lengths ? c.episode_length : c.episode_return) yr.add(v);
  }
  if (!(xr.hi > xr.lo)) xr.hi = xr.lo + 1.0;
  const Range y = yr.padded();
  // The panel's quantity as its title: draw_axes puts y labels at the image's left edge, which two panels share.
  figure::draw_axes(img, left, top, w, h, xr.lo, xr.hi, y.lo, y.hi, "environment steps", "");
  figure::put_text_centred(img, y_label, left + w / 2, top - 8, 0.6, 1);
  for (std::size_t k = 0; k < curves.size(); ++k) {
    const auto& c = curves[k];
    const auto& v = lengths ? c.episode_length : c.episode_return;
    auto at = [&](std::size_t i) {
      return cv::Point2d(left + (c.steps[i] - xr.lo) / (xr.hi - xr.lo) * w, top + (y.hi - v[i]) / (y.hi - y.lo) * h);
    };
    for (std::size_t i = 1; i < v.size(); ++i) figure::draw_line(img, at(i - 1), at(i), learning_curve_colour(k), 2);
    if (v.size() == 1) figure::draw_circle(img, at(0), 3, learning_curve_colour(k), -1);
  }
}

}  // namespace

cv::Mat plot_learning_curves(const std::vector<LearningCurve>& curves, const std::string& title) {
  constexpr int kPanelW = 560, kPanelH = 380, kLeft = 90, kTop = 110, kGap = 110;
  cv::Mat img(kTop + kPanelH + 80, kLeft + 2 * kPanelW + kGap + 30, CV_8UC3, cv::Scalar(255, 255, 255));
  figure::put_text(img, title, 20, 34, 0.75, 2);
  // Legend: one swatch per curve along the top.
  int x = kLeft;
  for (std::size_t k = 0; k < curves.size(); ++k) {
    cv::rectangle(img, cv::Point(x, 52), cv::Point(x + 28, 64), learning_curve_colour(k), cv::FILLED);
    figure::put_text(img, curves[k].label, x + 36, 64, 0.55, 1);
    x += 60 + figure::text_width(curves[k].label, 0.55, 1);
  }
  draw_panel(img, kLeft, kTop, kPanelW, kPanelH, curves, true, "mean episode length");
  draw_panel(img, kLeft + kPanelW + kGap, kTop, kPanelW, kPanelH, curves, false, "mean episode return");
  return img;
}

void write_learning_curves_png(const std::vector<LearningCurve>& curves, const std::string& title, const fs::path& png) {
  figure::write_png(plot_learning_curves(curves, title), png);
}

json quadrotor_acceptance(const json& e) {
  json a;
  a["goal"] = "HJARL's mean episode length >= " + report::number(kAcceptanceMeanLength) +
              " under each disturbance, and >= RARL's and RAP's in every column";
  const json methods = e.value("methods", json::array());
  const json* hjarl = nullptr;
  for (const auto& m : methods)
    if (m.value("name", std::string()) == "hjarl" && m.value("available", false)) hjarl = &m;
  a["hjarl_available"] = hjarl != nullptr;
  if (!hjarl) {
    a["passed"] = false;
    return a;
  }
  auto mean_of = [](const json& m, const char* d) {
    const auto r = m.value("results", json::object());
    return r.contains(d) && r[d].contains("length_mean") && r[d]["length_mean"].is_number()
               ? r[d]["length_mean"].get<double>()
               : std::numeric_limits<double>::quiet_NaN();
  };
  bool length_ok = true;
  a["hjarl"] = json::array();
  for (const char* d : kQuadrotorDisturbances) {
    const double v = mean_of(*hjarl, d);
    a["hjarl"].push_back(std::isfinite(v) ? json(v) : json(nullptr));
    length_ok = length_ok && v >= kAcceptanceMeanLength;  // NaN fails
  }
  bool versus_ok = true;
  a["versus"] = json::object();
  for (const auto& m : methods) {
    const std::string name = m.value("name", std::string());
    if ((name != "rarl" && name != "rap") || !m.value("available", false)) continue;
    json cols = json::array();
    for (const char* d : kQuadrotorDisturbances) {
      const bool ok = mean_of(*hjarl, d) >= mean_of(m, d);
      cols.push_back(ok);
      versus_ok = versus_ok && ok;
    }
    a["versus"][name] = cols;
  }
  a["length_ok"] = length_ok;
  a["versus_ok"] = versus_ok;
  a["passed"] = length_ok && versus_ok;
  return a;
}

std::string render_quadrotor_report(const json& e) {
  std::ostringstream md;
  const auto& methods = e.at("methods");
  const long long steps = e.value("steps", 0LL);
  md << "# Experiment quadrotor: episode lengths under the paper's disturbances\n\n";
  md << "Each method trained for " << steps << " environment steps (seed " << e.value("seed", 0ULL)
     << "), then its deterministic policy flew " << e.value("episodes", 10) << " episodes x " << e.value("eval_seeds", 3)
     << " seeds (first seed " << e.value("first_eval_seed", 0ULL)
     << ") under each disturbance (REFERENCE.md 3): random HJ = a level drawn uniformly per episode from the HJ levels (the paper: 21), then "
        "the HJ worst case; random = uniform roll and pitch torques +-1.2 x 5.3e-3 N m, fresh each physics step; "
        "constant = the wind (0.003, 0.003, 0) N m. An episode lasts at most 1000 control steps (10 s); shorter means "
        "a crash. Produced by `"
     << e.value("command", std::string("hjarl experiment quadrotor")) << "`.\n\n";

  auto header = [&](const char* first) {
    md << "| " << first << " |";
    for (const char* l : kQuadrotorDisturbanceLabels) md << " " << l << " |";
    md << "\n|---|---|---|---|\n";
  };
  md << "## Results\n\nMean +- std episode length (population std over every episode of every seed):\n\n";
  header("method");
  std::vector<std::string> unavailable;
  for (const auto& m : methods) {
    const std::string label = m.value("label", m.value("name", std::string("?")));
    md << "| " << label << " |";
    if (!m.value("available", false)) {
      unavailable.push_back(report::not_available_line(label, m));
      for (std::size_t k = 0; k < kQuadrotorDisturbances.size(); ++k) md << " not available |";
      md << "\n";
      continue;
    }
    const auto results = m.value("results", json::object());
    for (const char* d : kQuadrotorDisturbances) {
      if (!results.contains(d)) {
        md << " n/a |";
        continue;
      }
      md << " " << report::fixed(results[d], "length_mean", 0) << " +- " << report::fixed(results[d], "length_std", 0)
         << " |";
    }
    md << "\n";
  }
  md << "\nThe paper's table (REFERENCE.md 3; the authors' policies):\n\n";
  header("method");
  for (const auto& row : kPaperQuadrotorLengths) {
    md << "| paper, " << row.label << " |";
    for (const auto& c : row.length) md << " " << report::number(c.mean) << " +- " << report::number(c.std) << " |";
    md << "\n";
  }
  md << "\n";

  const auto acc = e.contains("acceptance") ? e["acceptance"] : quadrotor_acceptance(e);
  md << "## Acceptance\n\n" << acc.value("goal", std::string()) << ".\n\n";
  if (!acc.value("hjarl_available", false)) {
    md << "**Not checked**: HJARL was not part of this experiment or not available.\n\n";
  } else {
    header("check");
    md << "| HJARL mean >= " << report::number(kAcceptanceMeanLength) << " |";
    for (const auto& v : acc.at("hjarl")) md << " " << (v.is_number() ? report::number(std::round(v.get<double>())) : "n/a") << " |";
    md << "\n";
    const json versus = acc.value("versus", json::object());
    for (const auto& [name, cols] : versus.items()) {
      md << "| HJARL >= " << (name == "rarl" ? "RARL" : "RAP") << " |";
      for (const auto& ok : cols) md << " " << (ok.get<bool>() ? "yes" : "**no**") << " |";
      md << "\n";
    }
    md << "\nLengths: " << (acc.value("length_ok", false) ? "pass" : "**FAIL**") << "; against the baselines: "
       << (acc.value("versus_ok", false) ? "pass" : "**FAIL**") << ". Overall: "
       << (acc.value("passed", false) ? "**passed**" : "**not passed**") << ".\n\n";
  }

  const auto figs = e.value("figures", json::object());
  md << "## Figures\n\n";
  if (figs.contains("learning_curves"))
    md << "Learning curves (mean length and return of the training episodes, which HJARL, RARL and RAP fly under "
          "their own training disturbances):\n\n![learning curves]("
       << figs["learning_curves"].get<std::string>() << ")\n\n";
  md << "Every episode (seed, length, return, outcome, level): `episodes/`.\n\n";
  report::not_available_section(md, unavailable);

  report::record_heading(md, e);
  md << "\n- started: " << e.value("started", std::string("?")) << ", wall time " << report::fixed(e, "wall_seconds", 1)
     << " s\n- budget: " << steps << " steps per method, seed " << e.value("seed", 0ULL) << ", value functions `"
     << e.value("value_functions", std::string("?")) << "`\n\n";
  md << "| method | config | config SHA-256 | run | trained / reused | train s | eval s |\n|---|---|---|---|---|---|---|\n";
  for (const auto& m : methods) {
    md << "| " << m.value("label", std::string()) << " | `" << m.value("config", std::string()) << "` | "
       << m.value("config_sha256", std::string()).substr(0, 12) << " | `" << m.value("run_dir", std::string()) << "` | "
       << (!m.value("available", false) ? "not available" : m.value("reused", false) ? "reused" : "trained") << " | "
       << report::fixed(m, "train_seconds", 1) << " | " << report::fixed(m, "eval_seconds", 1) << " |\n";
  }
  md << "\nEverything above is in `experiment.json` beside this file.\n";
  return md.str();
}

}  // namespace hjarl::eval
