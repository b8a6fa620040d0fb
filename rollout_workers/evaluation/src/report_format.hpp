#pragma once
// Number formatting and shared sections of the experiments' REPORT.md files, private to hjarl_eval.
#include <cmath>
#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace hjarl::eval::report {

// Shortest "%g" form, with -0 and round-off dust shown as 0.
inline std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", std::fabs(v) < 1e-12 ? 0.0 : v);
  return buf;
}

// j[key] with `decimals` decimals, or "n/a" for a missing / non-number entry.
inline std::string fixed(const nlohmann::json& j, const char* key, int decimals = 3) {
  if (!j.contains(key) || !j[key].is_number()) return "n/a";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, j[key].get<double>());
  return buf;
}

// "- <label>: not available (<reason>)" for a method record {"label", "reason"} that did not run.
inline std::string not_available_line(const std::string& label, const nlohmann::json& method) {
  return "- " + label + ": not available (" + method.value("reason", std::string("no reason recorded")) + ")";
}

// The "## Not available" section listing `lines`; nothing when every method ran.
inline void not_available_section(std::ostream& md, const std::vector<std::string>& lines) {
  if (lines.empty()) return;
  md << "## Not available\n\n";
  for (const auto& line : lines) md << line << "\n";
  md << "\n";
}

// "## Record" and its first line, the git revision of experiment.json `e` and whether the tree was clean; the
// caller goes on with "\n- ...".
inline void record_heading(std::ostream& md, const nlohmann::json& e) {
  md << "## Record\n\n";
  md << "- git revision: `" << e.value("git_revision", std::string("unknown")) << "`";
  if (e.contains("git_dirty") && e["git_dirty"].is_boolean())
    md << (e["git_dirty"].get<bool>() ? " (with uncommitted changes to tracked files in the working tree)" : " (clean)");
}

}  // namespace hjarl::eval::report
