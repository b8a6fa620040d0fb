#include "eval_test_support.hpp"

#include "../support/solve_from_yaml.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/solve_config.hpp"

namespace hjarl::eval::test {

namespace {
hj::ValueFunction solve_one(const std::string& yaml) { return testing::solve_from_yaml(yaml, "test_eval"); }
}  // namespace

const hj::ValueFunction& sig_1v1() {
  static const hj::ValueFunction vf = solve_one(R"(
value_functions:
  - name: sig_1v1
    system: sig_1v1
    parameters: {attacker_speed: 1.0, defender_speed: 1.5, capture_radius: 0.1, destinations: [[0.6, 0.8, 0.1, 0.3]]}
    grid: {lo: [-1, -1, -1, -1], hi: [1, 1, 1, 1], points: [21, 21, 21, 21]}
    mode: reach_avoid
    time: {horizon: 2.5}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
)");
  return vf;
}

const hj::ValueFunction& sig_1v0() {
  static const hj::ValueFunction vf = solve_one(R"(
value_functions:
  - name: sig_1v0
    system: sig_1v0
    parameters: {attacker_speed: 1.0, destinations: [[0.6, 0.8, 0.1, 0.3]]}
    grid: {lo: [-1, -1], hi: [1, 1], points: [41, 41]}
    mode: brt
    time: {horizon: 2.0}
    solver: {spatial_scheme: eno2, time_integrator: rk2, dissipation: local, cfl: 0.75}
)");
  return vf;
}

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("hjarl_test_eval_" + std::to_string(::getpid())) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::filesystem::path binary(const std::string& name) { return std::filesystem::path(HJARL_BINARY_DIR) / "bin" / name; }

int run_command(const std::string& command, std::string* out) {
  FILE* p = ::popen((command + (out ? "" : " > /dev/null")).c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  std::string text;
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) text.append(buf, n);
  const int rc = ::pclose(p);
  if (out) *out = text;
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

}  // namespace hjarl::eval::test
