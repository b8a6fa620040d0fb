#include "hjarl/eval/experiment_sig.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "figure_common.hpp"
#include "report_format.hpp"
#include "hjarl/eval/capture_map.hpp"
#include "hjarl/sim/game_attackers.hpp"

namespace hjarl::eval {

namespace fs = std::filesystem;

namespace {

using report::number;

void write_json_file(const nlohmann::json& j, const fs::path& path) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  std::ofstream out(path);
  out << j.dump(2) << '\n';
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

std::string relative_to_base(const fs::path& p, const fs::path& base) {
  return base.empty() ? p.string() : fs::path(p).lexically_relative(base).string();
}

// "0.942" or "n/a" for a missing / non-number entry.
std::string fmt3(const nlohmann::json& j, const char* key) { return report::fixed(j, key, 3); }

}  // namespace

std::string position_tag(std::array<double, 2> d) {
  char buf[80];
  std::snprintf(buf, sizeof buf, "%s_%s", number(d[0]).c_str(), number(d[1]).c_str());
  return buf;
}
std::string position_label(std::array<double, 2> d) {
  char buf[80];
  std::snprintf(buf, sizeof buf, "(%s, %s)", number(d[0]).c_str(), number(d[1]).c_str());
  return buf;
}

nlohmann::json evaluate_sig_position(Defender& defender, const CriticFunction* critic, const std::string& critic_name,
                                     const SigEvaluationSetup& setup, std::array<double, 2> position,
                                     const fs::path& capture_prefix, const fs::path& critic_prefix,
                                     const fs::path& relative_to) {
  auto vf_1v1 = setup.resolver(setup.vf_1v1);
  auto attacker_1v1 = setup.resolver(setup.vf_1v1);  // its own source: query buffers are per user
  auto attacker_1v0 = setup.resolver(setup.vf_1v0);
  sim::SigHjAttacker attacker(*attacker_1v1, *attacker_1v0, setup.env.destinations);
  CaptureMapConfig cfg;
  cfg.defender = position;
  cfg.env = setup.env;
  cfg.lattice.points = setup.lattice_points;
  cfg.lattice.step = setup.lattice_points > 1 ? 1.9 / (setup.lattice_points - 1) : 0.0;
  const auto capture = capture_map(defender, attacker, *vf_1v1, cfg);
  auto cj = to_json(capture);
  const fs::path cpng = capture_prefix.string() + ".png", cjson = capture_prefix.string() + ".json";
  write_capture_map_png(capture, cpng);
  cj["png"] = cpng.string();
  write_json_file(cj, cjson);

  nlohmann::json cell;
  cell["defender"] = {position[0], position[1]};
  cell["capture_fraction"] = capture.capture_fraction();
  cell["hj_defender_win_fraction"] = capture.hj_defender_win_fraction();
  cell["recall"] = capture.agreement.recall();
  cell["precision"] = capture.agreement.precision();
  cell["captured"] = capture.captured;
  cell["arrived"] = capture.arrived;
  cell["timeouts"] = capture.timeouts;
  cell["capture_png"] = relative_to_base(cpng, relative_to);
  cell["capture_json"] = relative_to_base(cjson, relative_to);
  if (critic) {
    // Every field given (the env's default destinations would trip GCC 12's false -Wmaybe-uninitialized).
    const CriticMapConfig ccfg{position, setup.env, cfg.lattice, critic_name};
    const auto map = critic_map(*critic, *vf_1v1, ccfg);
    auto mj = to_json(map);
    const fs::path mpng = critic_prefix.string() + ".png", mjson = critic_prefix.string() + ".json";
    write_critic_map_png(map, mpng, setup.env.destinations);
    mj["png"] = mpng.string();
    write_json_file(mj, mjson);
    cell["auc"] = std::isfinite(map.auc) ? nlohmann::json(map.auc) : nlohmann::json(nullptr);
    cell["critic_png"] = relative_to_base(mpng, relative_to);
    cell["critic_json"] = relative_to_base(mjson, relative_to);
  }
  return cell;
}

cv::Mat compose_grid(const std::string& title, const std::vector<std::string>& row_labels,
                     const std::vector<std::string>& column_labels, const std::vector<std::vector<fs::path>>& cells,
                     const GridLayout& layout) {
  const int rows = static_cast<int>(row_labels.size()), cols = static_cast<int>(column_labels.size());
  if (static_cast<int>(cells.size()) != rows) throw std::invalid_argument("compose_grid: one row of cells per row label");
  for (const auto& r : cells) {
    if (static_cast<int>(r.size()) != cols) throw std::invalid_argument("compose_grid: one cell per column label");
  }
  cv::Mat img(layout.height(rows), layout.width(cols), CV_8UC3, cv::Scalar(255, 255, 255));
  figure::put_text_centred(img, title, img.cols / 2, layout.title_height - 14, 0.7, 2);
  for (int c = 0; c < cols; ++c) {
    const auto o = layout.tile_origin(0, c);
    figure::put_text_centred(img, column_labels[c], o[0] + layout.tile_width / 2,
                             layout.title_height + layout.header_height - 12, 0.6, 1);
  }
  for (int r = 0; r < rows; ++r) {
    const auto o = layout.tile_origin(r, 0);
    // Row labels: words wrapped onto lines of at most ~16 characters, centred vertically beside the row.
    std::vector<std::string> lines;
    std::istringstream words(row_labels[r]);
    std::string w, line;
    while (words >> w) {
      if (!line.empty() && line.size() + 1 + w.size() > 16) {
        lines.push_back(line);
        line.clear();
      }
      line += (line.empty() ? "" : " ") + w;
    }
    if (!line.empty()) lines.push_back(line);
    const int y0 = o[1] + layout.tile_height / 2 - static_cast<int>(lines.size()) * 12 + 18;
    for (std::size_t k = 0; k < lines.size(); ++k) {
      figure::put_text(img, lines[k], 8, y0 + static_cast<int>(k) * 24, 0.6, 1);
    }
    for (int c = 0; c < cols; ++c) {
      const auto t = layout.tile_origin(r, c);
      cv::Mat tile = cells[r][c].empty() ? cv::Mat() : cv::imread(cells[r][c].string(), cv::IMREAD_COLOR);
      cv::Mat roi = img(cv::Rect(t[0], t[1], layout.tile_width, layout.tile_height));
      if (tile.empty()) {
        roi.setTo(cv::Scalar(225, 225, 225));
        figure::put_text_centred(roi, "not available", layout.tile_width / 2, layout.tile_height / 2, 0.6, 1);
      } else {
        cv::resize(tile, roi, roi.size(), 0, 0, cv::INTER_AREA);
      }
    }
  }
  return img;
}

void write_grid_png(const cv::Mat& grid, const fs::path& png) {
  if (png.has_parent_path()) fs::create_directories(png.parent_path());
  if (!cv::imwrite(png.string(), grid)) throw std::runtime_error("cannot write " + png.string());
}

nlohmann::json sig_acceptance(const nlohmann::json& e) {
  nlohmann::json a;
  a["goal"] = "HJARL captures >= " + number(100 * kAcceptanceRecall) +
              "% of the HJ defender-win starts and its critic scores AUC >= " + number(kAcceptanceAuc) +
              " at every defender position";
  a["hjarl_available"] = false;
  a["passed"] = false;
  for (const auto& m : e.value("methods", nlohmann::json::array())) {
    if (m.value("name", "") != "hjarl" || !m.value("available", false)) continue;
    a["hjarl_available"] = true;
    bool recall_ok = true, auc_ok = true;
    nlohmann::json recall = nlohmann::json::array(), auc = nlohmann::json::array();
    for (const auto& p : m.value("positions", nlohmann::json::array())) {
      const double r = p.contains("recall") && p["recall"].is_number() ? p["recall"].get<double>() : NAN;
      const double u = p.contains("auc") && p["auc"].is_number() ? p["auc"].get<double>() : NAN;
      recall.push_back(r);
      auc.push_back(u);
      recall_ok = recall_ok && r >= kAcceptanceRecall;  // NaN fails
      auc_ok = auc_ok && u >= kAcceptanceAuc;
    }
    a["recall"] = recall;
    a["auc"] = auc;
    a["recall_ok"] = recall_ok;
    a["auc_ok"] = auc_ok;
    a["passed"] = recall_ok && auc_ok && !recall.empty();
  }
  return a;
}

std::string render_sig_report(const nlohmann::json& e) {
  std::ostringstream md;
  const auto positions = e.value("defender_positions", nlohmann::json::array());
  std::vector<std::array<double, 2>> pos;
  for (const auto& p : positions) pos.push_back({p.at(0).get<double>(), p.at(1).get<double>()});
  const auto& methods = e.at("methods");
  const long long steps = e.value("steps", 0LL);

  md << "# Experiment reach-avoid-sig: the SIG reach-avoid game against the HJ attacker\n\n";
  md << "Each method trained for " << steps << " environment steps (seed " << e.value("seed", 0ULL)
     << "), then its deterministic policy played from the " << e.value("lattice_points", 39) << "x"
     << e.value("lattice_points", 39)
     << " attacker starts (-0.95 .. 0.95) at each defender position against the HJ attacker; the optimal HJ "
        "defender is the reference row. Produced by `"
     << e.value("command", std::string("hjarl experiment reach-avoid-sig")) << "`.\n\n";

  md << "## Results\n\n";
  md << "Cells: capture fraction of all starts / fraction of the starts the HJ value gives the defender that were "
        "captured (recall) / critic ROC AUC against the HJ labels (learned policies).\n\n";
  md << "| method |";
  for (const auto& p : pos) md << " " << position_label(p) << " |";
  md << "\n|---|";
  for (std::size_t k = 0; k < pos.size(); ++k) md << "---|";
  md << "\n";
  std::vector<std::string> unavailable;
  for (const auto& m : methods) {
    const std::string label = m.value("label", m.value("name", std::string("?")));
    if (!m.value("available", false)) {
      unavailable.push_back(report::not_available_line(label, m));
      md << "| " << label << " |";
      for (std::size_t k = 0; k < pos.size(); ++k) md << " not available |";
      md << "\n";
      continue;
    }
    md << "| " << label << (m.value("reference", false) ? " (reference)" : "") << " |";
    for (const auto& c : m.value("positions", nlohmann::json::array())) {
      md << " " << fmt3(c, "capture_fraction") << " / " << fmt3(c, "recall");
      if (c.contains("auc")) md << " / " << fmt3(c, "auc");
      md << " |";
    }
    md << "\n";
  }
  md << "\nThe authors' capture fractions (REFERENCE.md 5; their policies, Python, 1e7 steps):\n\n";
  md << "| method |";
  for (const auto& p : pos) md << " " << position_label(p) << " |";
  md << "\n|---|";
  for (std::size_t k = 0; k < pos.size(); ++k) md << "---|";
  md << "\n";
  for (const auto& row : kPaperCaptureFractions) {
    md << "| paper, " << row.label << " |";
    for (std::size_t k = 0; k < pos.size() && k < 3; ++k) {
      char buf[32];
      std::snprintf(buf, sizeof buf, " %.3f |", row.capture[k]);
      md << buf;
    }
    md << "\n";
  }
  md << "\n";

  const auto acc = e.contains("acceptance") ? e["acceptance"] : sig_acceptance(e);
  md << "## Acceptance\n\n" << acc.value("goal", std::string()) << ".\n\n";
  if (!acc.value("hjarl_available", false)) {
    md << "**Not checked**: HJARL was not part of this experiment or not available.\n\n";
  } else {
    md << "| check | ";
    for (const auto& p : pos) md << position_label(p) << " | ";
    md << "result |\n|---|";
    for (std::size_t k = 0; k <= pos.size(); ++k) md << "---|";
    md << "\n| HJARL recall >= " << number(kAcceptanceRecall) << " |";
    for (const auto& r : acc.at("recall")) md << " " << (r.is_number() ? fmt3(nlohmann::json{{"v", r}}, "v") : "n/a") << " |";
    md << " " << (acc.value("recall_ok", false) ? "pass" : "**FAIL**") << " |\n";
    md << "| HJARL critic AUC >= " << number(kAcceptanceAuc) << " |";
    for (const auto& r : acc.at("auc")) md << " " << (r.is_number() ? fmt3(nlohmann::json{{"v", r}}, "v") : "n/a") << " |";
    md << " " << (acc.value("auc_ok", false) ? "pass" : "**FAIL**") << " |\n\n";
    md << "Overall: " << (acc.value("passed", false) ? "**passed**" : "**not passed**") << ".\n\n";
  }

  const auto figs = e.value("figures", nlohmann::json::object());
  md << "## Figures\n\n";
  if (figs.contains("capture_grid")) {
    md << "Capture maps (peach: captured, blue: the attacker arrived, grey: time limit; purple: the HJ zero level, "
          "inside it the attacker wins whatever the defender does):\n\n![capture maps]("
       << figs["capture_grid"].get<std::string>() << ")\n\n";
  }
  if (figs.contains("critic_grid")) {
    md << "Critic maps (the learned critic over attacker positions, blue low, red high; black: the HJ zero level; "
          "a good critic is low inside it):\n\n![critic maps]("
       << figs["critic_grid"].get<std::string>() << ")\n\n";
  }
  md << "Per-map PNG and JSON (every start's outcome): `maps/`.\n\n";

  report::not_available_section(md, unavailable);

  report::record_heading(md, e);
  md << "\n";
  md << "- started: " << e.value("started", std::string("?")) << ", wall time " << fmt3(e, "wall_seconds") << " s\n";
  md << "- budget: " << steps << " steps per method, seed " << e.value("seed", 0ULL) << ", value functions `"
     << e.value("value_functions", std::string("?")) << "`\n\n";
  md << "| method | config | config SHA-256 | run | trained / reused | train s | eval s |\n|---|---|---|---|---|---|---|\n";
  for (const auto& m : methods) {
    if (m.value("reference", false)) {
      md << "| " << m.value("label", std::string()) << " | (value function) | | | | | " << fmt3(m, "eval_seconds")
         << " |\n";
      continue;
    }
    md << "| " << m.value("label", std::string()) << " | `" << m.value("config", std::string()) << "` | "
       << m.value("config_sha256", std::string()).substr(0, 12) << " | `" << m.value("run_dir", std::string()) << "` | "
       << (!m.value("available", false) ? "not available" : m.value("reused", false) ? "reused" : "trained") << " | "
       << fmt3(m, "train_seconds") << " | " << fmt3(m, "eval_seconds") << " |\n";
  }
  md << "\nEverything above is in `experiment.json` beside this file.\n";
  return md.str();
}

}  // namespace hjarl::eval
