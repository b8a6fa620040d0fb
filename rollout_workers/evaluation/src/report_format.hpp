#pragma once
// Number formatting of the experiments' REPORT.md files, private to hjarl_eval.
#include <cmath>
#include <cstdio>
#include <string>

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

}  // namespace hjarl::eval::report
