// The hjarl-solver binary end to end, in a temporary folder: solve (and reuse, and --force), query (single
// states, CSV batches, bad input), plot, info, bad configs and damaged files. stdout must carry only the JSON
// results (scripts parse it); logs and error messages go to stderr.
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hjarl/hj/interpolation.hpp"
#include "hjarl/hj/value_function_file.hpp"

namespace hjarl::hj {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

const fs::path kBinary = fs::path(HJARL_BINARY_DIR) / "bin" / "hjarl-solver";

const char* kConfig = R"(output_dir: results
value_functions:
  - name: sig
    system: sig_1v0
    parameters: {attacker_speed: 1.0, destinations: [[0.6, 0.8, 0.1, 0.3]]}
    grid: {lo: [-1, -1], hi: [1, 1], points: [31, 31]}
    mode: brt
    time: {horizon: 0.5}
    solver: {spatial_scheme: eno2, time_integrator: rk2}
  - name: iso
    system: isotropic_2d
    parameters: {speed: 1.0, radius: 0.5}
    grid: {lo: [-1, -1], hi: [1, 1], points: [31, 31]}
    mode: brs
    time: {horizon: 0.3}
  - name: big
    system: isotropic_2d
    grid: {lo: [-1, -1], hi: [1, 1], points: [301, 301]}
    mode: brt
    time: {horizon: 0.5}
)";

std::string quote(const fs::path& p) { return "'" + p.string() + "'"; }

struct Result {
  int code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
  double seconds = 0.0;
  std::string all() const { return "exit " + std::to_string(code) + "\nstdout:\n" + out + "\nstderr:\n" + err; }
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
}

// Runs hjarl-solver with `args` (shell syntax) in `dir`, capturing stdout and stderr separately. One OpenMP
// thread: on a loaded machine barrier latency, not work, would dominate these tiny solves and the timings.
Result run(const fs::path& dir, const std::string& args) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd =
      "cd " + quote(dir) + " && OMP_NUM_THREADS=1 " + quote(kBinary) + " " + args + " 2>" + quote(err);
  Result r;
  const auto start = std::chrono::steady_clock::now();
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) {
    ADD_FAILURE() << "popen failed for " << cmd;
    return r;
  }
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, pipe)) > 0) r.out.append(buf, n);
  const int status = pclose(pipe);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.err = read_text(err);
  return r;
}

// Every non-empty stdout line parsed as JSON (a line that is not JSON is a failure: logs belong on stderr).
std::vector<json> json_lines(const Result& r) {
  std::vector<json> out;
  std::istringstream in(r.out);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      out.push_back(json::parse(line));
    } catch (const json::exception& e) {
      ADD_FAILURE() << "stdout line is not JSON: " << line;
    }
  }
  return out;
}

struct FileStamp {
  std::int64_t mtime_ns = 0;
  ino_t inode = 0;
  bool operator==(const FileStamp&) const = default;
};
FileStamp stamp(const fs::path& p) {
  struct stat st {};
  if (::stat(p.c_str(), &st) != 0) return {};
  return {static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec, st.st_ino};
}

class SolverCli : public ::testing::Test {
 protected:
  // One solve shared by the suite (tests that damage or re-solve files work on copies or re-solve themselves).
  static void SetUpTestSuite() {
    char tmpl[] = "/tmp/hjarl_cli_test_XXXXXX";
    ASSERT_NE(mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    write_text(dir_ / "tiny.yaml", kConfig);
    if (!fs::exists(kBinary)) return;
    first_ = run(dir_, "solve --config tiny.yaml");
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kBinary)) << kBinary << " is missing: build the hjarl-solver target";
    ASSERT_EQ(first_.code, 0) << first_.all();
  }
  static fs::path results() { return dir_ / "results"; }

  static inline fs::path dir_;
  static inline Result first_;
};

TEST_F(SolverCli, SolvePrintsOneJsonLinePerValueFunction) {
  const auto lines = json_lines(first_);
  ASSERT_EQ(lines.size(), 3u) << first_.all();
  const char* names[] = {"sig", "iso", "big"};
  const int points[] = {31, 31, 301};
  for (int i = 0; i < 3; ++i) {
    const json& j = lines[i];
    SCOPED_TRACE(j.dump());
    EXPECT_EQ(j.at("name"), names[i]);
    EXPECT_EQ(j.at("grid"), json::array({points[i], points[i]}));
    ASSERT_TRUE(j.at("seconds").is_number());
    EXPECT_GT(j.at("seconds").get<double>(), 0.0);
    ASSERT_TRUE(j.at("steps").is_number_integer());
    EXPECT_GT(j.at("steps").get<int>(), 0);
    ASSERT_TRUE(j.at("node_updates_per_s").is_number());
    EXPECT_NEAR(j.at("node_updates_per_s").get<double>(),
                double(points[i]) * points[i] * j.at("steps").get<double>() / j.at("seconds").get<double>(),
                1e-6 * j.at("node_updates_per_s").get<double>());
    ASSERT_TRUE(j.at("converged").is_boolean());
    EXPECT_FALSE(j.at("converged").get<bool>());
    EXPECT_EQ(j.value("reused", true), false);
    EXPECT_TRUE(fs::exists(results() / (std::string(names[i]) + ".npy")));
    EXPECT_TRUE(fs::exists(results() / (std::string(names[i]) + ".json")));
  }
  // The logs went to stderr.
  EXPECT_THAT(first_.err, HasSubstr("sig"));
}

TEST_F(SolverCli, SecondRunReusesTheFilesWithoutRewritingThem) {
  const auto before_npy = stamp(results() / "sig.npy"), before_json = stamp(results() / "sig.json");
  const auto before_big = stamp(results() / "big.npy");
  ASSERT_NE(before_npy.inode, 0u);
  const auto again = run(dir_, "solve --config tiny.yaml");
  ASSERT_EQ(again.code, 0) << again.all();
  const auto lines = json_lines(again);
  ASSERT_EQ(lines.size(), 3u) << again.all();
  for (const auto& j : lines) {
    SCOPED_TRACE(j.dump());
    EXPECT_EQ(j.value("reused", false), true);
    EXPECT_GT(j.at("steps").get<int>(), 0);
    EXPECT_TRUE(j.contains("seconds"));
    EXPECT_TRUE(j.contains("node_updates_per_s"));
    EXPECT_TRUE(j.contains("converged"));
  }
  EXPECT_EQ(stamp(results() / "sig.npy"), before_npy) << "sig.npy was rewritten";
  EXPECT_EQ(stamp(results() / "sig.json"), before_json) << "sig.json was rewritten";
  EXPECT_EQ(stamp(results() / "big.npy"), before_big) << "big.npy was rewritten";
  EXPECT_LT(again.seconds, first_.seconds) << "reusing took longer than solving";
  // The reused line reports the stored solve.
  const auto info = read_value_function_info(results() / "sig");
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(lines[0].at("steps").get<std::int64_t>(), info->steps);
  EXPECT_EQ(lines[0].at("seconds").get<double>(), info->seconds);
}

TEST_F(SolverCli, ForceSolvesAgainAndOnlySelects) {
  const auto before = stamp(results() / "iso.npy");
  const auto forced = run(dir_, "solve --config tiny.yaml --force --only iso");
  ASSERT_EQ(forced.code, 0) << forced.all();
  const auto lines = json_lines(forced);
  ASSERT_EQ(lines.size(), 1u) << forced.all();
  EXPECT_EQ(lines[0].at("name"), "iso");
  EXPECT_EQ(lines[0].value("reused", true), false);
  EXPECT_NE(stamp(results() / "iso.npy"), before) << "--force did not rewrite iso.npy";
  // A changed problem (another horizon) is solved again without --force.
  const auto changed = run(dir_, "solve --config tiny.yaml --only iso --set 'value_functions[1].time.horizon=0.2'");
  ASSERT_EQ(changed.code, 0) << changed.all();
  const auto cl = json_lines(changed);
  ASSERT_EQ(cl.size(), 1u);
  EXPECT_EQ(cl[0].value("reused", true), false);
  // Back to the config's problem for the other tests.
  ASSERT_EQ(run(dir_, "solve --config tiny.yaml --only iso").code, 0);
  const auto unknown = run(dir_, "solve --config tiny.yaml --only nosuch");
  EXPECT_NE(unknown.code, 0);
  EXPECT_THAT(unknown.err, HasSubstr("nosuch"));
}

TEST_F(SolverCli, QueryPrintsValueGradientAndInBoundsMatchingTheInterpolator) {
  const auto vf = load_value_function(results() / "sig");
  const ValueInterpolator interp(vf.grid, vf.values);
  for (const char* file : {"results/sig.npy", "results/sig.json", "results/sig"}) {
    for (const std::vector<double>& x : std::vector<std::vector<double>>{{0.1, -0.2}, {-0.95, 0.731}, {1.5, 0.0}}) {
      char arg[128];
      std::snprintf(arg, sizeof arg, "%.17g,%.17g", x[0], x[1]);
      const auto r = run(dir_, std::string("query ") + file + " --state " + arg);
      SCOPED_TRACE(r.all());
      ASSERT_EQ(r.code, 0);
      const auto lines = json_lines(r);
      ASSERT_EQ(lines.size(), 1u);
      const json& j = lines[0];
      const auto expected = interp.evaluate(x.data());
      EXPECT_FLOAT_EQ(j.at("value").get<float>(), expected.value);
      ASSERT_EQ(j.at("gradient").size(), 2u);
      EXPECT_FLOAT_EQ(j.at("gradient")[0].get<float>(), expected.gradient[0]);
      EXPECT_FLOAT_EQ(j.at("gradient")[1].get<float>(), expected.gradient[1]);
      EXPECT_EQ(j.at("in_bounds").get<bool>(), expected.in_bounds);
      EXPECT_EQ(j.at("in_bounds").get<bool>(), x[0] <= 1.0);
    }
  }
  // --inputs adds the optimal control (unit speed, towards decreasing V) and the (empty) disturbance.
  const auto r = run(dir_, "query results/sig --state -0.5,-0.5 --inputs");
  ASSERT_EQ(r.code, 0) << r.all();
  const auto j = json_lines(r).at(0);
  ASSERT_EQ(j.at("optimal_control").size(), 2u);
  EXPECT_NEAR(std::hypot(j["optimal_control"][0].get<double>(), j["optimal_control"][1].get<double>()), 1.0, 1e-5);
  EXPECT_GT(j["optimal_control"][0].get<double>(), 0.0) << "the destination is up and to the right";
  EXPECT_TRUE(j.at("worst_disturbance").empty());
}

TEST_F(SolverCli, StatesCsvPrintsOneLinePerState) {
  const auto vf = load_value_function(results() / "iso");
  const ValueInterpolator interp(vf.grid, vf.values);
  const std::vector<std::vector<double>> states{{0.0, 0.0}, {0.25, -0.5}, {-0.9, 0.9}, {2.0, 0.1}, {0.33, 0.44}};
  std::string csv = "# x0,x1\n";
  for (const auto& s : states) csv += std::to_string(s[0]) + "," + std::to_string(s[1]) + "\n";
  csv += "\n";
  write_text(dir_ / "states.csv", csv);
  const auto r = run(dir_, "query results/iso.npy --states-csv states.csv");
  ASSERT_EQ(r.code, 0) << r.all();
  const auto lines = json_lines(r);
  ASSERT_EQ(lines.size(), states.size()) << r.all();
  for (std::size_t i = 0; i < states.size(); ++i) {
    const auto x = std::vector<double>{std::stod(std::to_string(states[i][0])), std::stod(std::to_string(states[i][1]))};
    const auto e = interp.evaluate(x.data());
    EXPECT_FLOAT_EQ(lines[i].at("value").get<float>(), e.value) << "state " << i;
    EXPECT_FLOAT_EQ(lines[i].at("gradient")[0].get<float>(), e.gradient[0]) << "state " << i;
    EXPECT_EQ(lines[i].at("in_bounds").get<bool>(), e.in_bounds) << "state " << i;
  }
  EXPECT_FALSE(lines[3].at("in_bounds").get<bool>());
  // A bad line names the file and the line.
  write_text(dir_ / "bad.csv", "0.1,0.2\n0.3,zz\n");
  const auto bad = run(dir_, "query results/iso.npy --states-csv bad.csv");
  EXPECT_NE(bad.code, 0);
  EXPECT_THAT(bad.err, HasSubstr("bad.csv:2"));
  EXPECT_THAT(bad.err, HasSubstr("zz"));
  const auto missing = run(dir_, "query results/iso.npy --states-csv nosuch.csv");
  EXPECT_NE(missing.code, 0);
  EXPECT_THAT(missing.err, HasSubstr("nosuch.csv"));
}

TEST_F(SolverCli, QueryRejectsBadStatesClearly) {
  struct Case {
    const char* state;
    const char* message;
  };
  for (const Case& c : {Case{"0.1,0.2,0.3", "3 entries"}, Case{"0.1", "1 entries"}, Case{"0.1,nan", "not finite"},
                        Case{"inf,0.1", "not finite"}, Case{"0.1,abc", "\"abc\" is not a number"},
                        Case{"0.1,0.2x", "is not a number"}, Case{"0.1,,0.2", "is not a number"},
                        Case{"1e999,0", "is not a number"}}) {
    const auto r = run(dir_, std::string("query results/sig --state '") + c.state + "'");
    SCOPED_TRACE(c.state + std::string(": ") + r.all());
    EXPECT_NE(r.code, 0);
    EXPECT_THAT(r.err, HasSubstr(c.message));
    EXPECT_TRUE(json_lines(r).empty()) << "no result may be printed for a bad state";
  }
  const auto both = run(dir_, "query results/sig --state 0,0 --states-csv x.csv");
  EXPECT_NE(both.code, 0);
  EXPECT_THAT(both.err, HasSubstr("exactly one"));
  const auto none = run(dir_, "query results/sig");
  EXPECT_NE(none.code, 0);
  EXPECT_THAT(none.err, HasSubstr("exactly one"));
}

TEST_F(SolverCli, PlotWritesAPngAndRejectsBadDims) {
  const auto r = run(dir_, "plot results/sig --dims 0,1 -o plots/sig.png");
  ASSERT_EQ(r.code, 0) << r.all();
  const std::string png = read_text(dir_ / "plots" / "sig.png");
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_TRUE(json_lines(r).empty());

  const auto same = run(dir_, "plot results/sig --dims 0,0 -o plots/same.png");
  EXPECT_NE(same.code, 0);
  EXPECT_THAT(same.err, HasSubstr("must differ"));
  EXPECT_FALSE(fs::exists(dir_ / "plots" / "same.png"));
  const auto one = run(dir_, "plot results/sig --dims 0 -o plots/one.png");
  EXPECT_NE(one.code, 0);
  EXPECT_THAT(one.err, HasSubstr("--dims"));
  const auto range = run(dir_, "plot results/sig --dims 0,2 -o plots/range.png");
  EXPECT_NE(range.code, 0);
  EXPECT_THAT(range.err, HasSubstr("out of range"));
}

TEST_F(SolverCli, InfoPrintsTheMetadata) {
  const auto r = run(dir_, "info results/sig.json");
  ASSERT_EQ(r.code, 0) << r.all();
  json j;
  ASSERT_NO_THROW(j = json::parse(r.out)) << r.all();
  const auto info = read_value_function_info(results() / "sig");
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(j.at("name"), "sig");
  EXPECT_EQ(j.at("system"), "sig_1v0");
  EXPECT_EQ(j.at("mode"), "brt");
  EXPECT_EQ(j.at("problem_hash"), info->problem_hash);
  EXPECT_EQ(j.at("steps"), info->steps);
  EXPECT_EQ(j.at("parameters").at("attacker_speed"), 1.0);
  EXPECT_EQ(j.at("grid").at("points"), json::array({31, 31}));
  EXPECT_LE(j.at("value_min").get<double>(), j.at("value_max").get<double>());
  EXPECT_LT(j.at("value_min").get<double>(), 0.0);
  EXPECT_GT(j.at("fraction_negative").get<double>(), 0.0);
  EXPECT_LT(j.at("fraction_negative").get<double>(), 1.0);
  const auto missing = run(dir_, "info results/nosuch");
  EXPECT_NE(missing.code, 0);
  EXPECT_THAT(missing.err, HasSubstr("nosuch"));
}

TEST_F(SolverCli, SolveWithABadConfigNamesTheFile) {
  write_text(dir_ / "broken.yaml", "value_functions: [\n  - name: x\n");
  const auto broken = run(dir_, "solve --config broken.yaml");
  EXPECT_NE(broken.code, 0);
  EXPECT_THAT(broken.err, HasSubstr("broken.yaml"));
  EXPECT_THAT(broken.err, HasSubstr("YAML"));
  const auto missing = run(dir_, "solve --config does_not_exist.yaml");
  EXPECT_NE(missing.code, 0);
  EXPECT_THAT(missing.err, HasSubstr("does_not_exist.yaml"));
  std::string typo = kConfig;
  typo.replace(typo.find("horizon: 0.3"), 12, "horizn: 0.3");
  write_text(dir_ / "typo.yaml", typo);
  const auto t = run(dir_, "solve --config typo.yaml");
  EXPECT_NE(t.code, 0);
  EXPECT_THAT(t.err, HasSubstr("typo.yaml"));
  EXPECT_THAT(t.err, HasSubstr("value_functions[1].time"));
  EXPECT_TRUE(json_lines(t).empty()) << "nothing is solved when the config is bad";
}

TEST_F(SolverCli, TruncatedNpyFailsNamingTheFileAndTheExpectedSize) {
  const fs::path damaged = dir_ / "damaged";
  fs::create_directories(damaged);
  fs::copy_file(results() / "sig.npy", damaged / "sig.npy", fs::copy_options::overwrite_existing);
  fs::copy_file(results() / "sig.json", damaged / "sig.json", fs::copy_options::overwrite_existing);
  const auto full = fs::file_size(damaged / "sig.npy");
  fs::resize_file(damaged / "sig.npy", full - 100);
  const auto r = run(dir_, "query damaged/sig.npy --state 0,0");
  EXPECT_NE(r.code, 0);
  EXPECT_THAT(r.err, HasSubstr("damaged/sig.npy"));
  EXPECT_THAT(r.err, HasSubstr("truncated"));
  EXPECT_THAT(r.err, HasSubstr(std::to_string(full)));
  EXPECT_THAT(r.err, HasSubstr(std::to_string(full - 100)));
  EXPECT_TRUE(json_lines(r).empty());
  // solve notices the damage and solves again instead of reusing.
  const auto s = run(dir_, "solve --config tiny.yaml --only sig --out damaged");
  ASSERT_EQ(s.code, 0) << s.all();
  const auto lines = json_lines(s);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_EQ(lines[0].value("reused", true), false);
  EXPECT_EQ(fs::file_size(damaged / "sig.npy"), full);
  EXPECT_EQ(run(dir_, "query damaged/sig.npy --state 0,0").code, 0);
}

}  // namespace
}  // namespace hjarl::hj
