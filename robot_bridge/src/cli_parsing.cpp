#include "hjarl/bridge/cli_parsing.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace hjarl::bridge {

std::vector<double> parse_numbers(const std::string& flag, const std::string& text, std::size_t count) {
  std::vector<double> out;
  std::stringstream in(text);
  std::string item;
  const auto bad = [&] {
    return std::invalid_argument(flag + " " + text + ": expected " + std::to_string(count) +
                                 " comma-separated finite numbers");
  };
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      throw bad();
    }
    while (used < item.size() && item[used] == ' ') ++used;
    if (used != item.size() || !std::isfinite(v)) throw bad();
    out.push_back(v);
  }
  if (out.size() != count) throw bad();
  return out;
}

std::vector<std::array<double, 6>> load_start_states(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("--starts " + path + ": cannot open");
  std::vector<std::array<double, 6>> out;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string where = path + ":" + std::to_string(n);
    std::vector<double> v;
    try {
      v = parse_numbers(where, line, 7);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(std::string(e.what()) + " (game,xA,yA,thA,xD,yD,thD)");
    }
    if (v[0] != static_cast<double>(out.size() + 1))
      throw std::runtime_error(where + ": game " + line.substr(0, line.find(',')) + ", expected " + std::to_string(out.size() + 1));
    out.push_back({v[1], v[2], v[3], v[4], v[5], v[6]});
  }
  if (out.empty()) throw std::runtime_error("--starts " + path + ": no start states");
  return out;
}

int resolve_domain_id(int flag_value) {
  if (flag_value >= 0) {
    if (flag_value > 232) throw std::invalid_argument("--domain " + std::to_string(flag_value) + ": must be 0..232");
    return flag_value;
  }
  const char* env = std::getenv("ROS_DOMAIN_ID");
  if (!env || !*env) return 0;
  char* end = nullptr;
  const long v = std::strtol(env, &end, 10);
  if (*end != '\0' || v < 0 || v > 232)
    throw std::invalid_argument(std::string("ROS_DOMAIN_ID=") + env + ": must be an integer 0..232");
  return static_cast<int>(v);
}

}  // namespace hjarl::bridge
