// `hjarl experiment reach-avoid-sig` and `hjarl eval`: the grid figure, the report rendered from experiment.json,
// a tiny end-to-end experiment (real training for a few hundred steps on coarse value functions), its
// resumability, and the parity of `hjarl eval` with its alias `hjarl-eval`.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include <sys/wait.h>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "eval_test_support.hpp"
#include "hjarl/eval/experiment_sig.hpp"
#include "hjarl/hj/value_function_file.hpp"

using namespace hjarl;
using namespace hjarl::eval;
namespace fs = std::filesystem;

namespace {

using test::binary;
using test::read_text;


// The coarse value functions of the test support, saved once into a folder the binaries can read.
const fs::path& value_function_dir() {
  static const fs::path dir = [] {
    const fs::path d = test::fresh_dir("experiment_value_functions");
    hj::save_value_function(test::sig_1v1(), d);
    hj::save_value_function(test::sig_1v0(), d);
    return d;
  }();
  return dir;
}

cv::Mat solid(int w, int h, cv::Scalar c) { return cv::Mat(h, w, CV_8UC3, c); }

// A hand-made experiment.json: a reference row, HJARL (passing the acceptance except one AUC), RARL not available.
nlohmann::json hand_made_experiment() {
  using nlohmann::json;
  json e;
  e["experiment"] = "reach-avoid-sig";
  e["git_revision"] = "0123456789abcdef0123456789abcdef01234567";
  e["git_dirty"] = false;
  e["started"] = "2026-12-12T12:00:00Z";
  e["wall_seconds"] = 42.5;
  e["steps"] = 1000;
  e["seed"] = 7;
  e["lattice_points"] = 39;
  e["value_functions"] = "vf";
  e["defender_positions"] = {{0.5, 0.0}, {0.0, 0.0}, {-0.5, -0.5}};
  const auto cell = [](double cf, double recall, std::optional<double> auc) {
    json c = {{"capture_fraction", cf}, {"recall", recall}, {"precision", 1.0}, {"timeouts", 0}};
    if (auc) c["auc"] = *auc;
    return c;
  };
  e["methods"] = json::array();
  e["methods"].push_back({{"name", "hj_defender"}, {"label", "optimal HJ defender"}, {"reference", true},
                          {"available", true}, {"eval_seconds", 1.0},
                          {"positions", {cell(0.943, 0.990, {}), cell(0.813, 0.989, {}), cell(0.528, 0.988, {})}}});
  e["methods"].push_back({{"name", "hjarl"}, {"label", "HJARL"}, {"reference", false}, {"available", true},
                          {"config", "configs/train/sig_hjarl.yaml"}, {"config_sha256", std::string(64, 'a')},
                          {"run_dir", "out/train/hjarl"}, {"reused", true}, {"train_seconds", 16.0},
                          {"eval_seconds", 2.0},
                          {"positions", {cell(0.942, 0.990, 0.998), cell(0.805, 0.985, 0.97), cell(0.514, 0.981, 0.9)}}});
  e["methods"].push_back({{"name", "rarl"}, {"label", "RARL"}, {"reference", false}, {"available", false},
                          {"reason", "no config configs/train/sig_rarl.yaml"}, {"config", "configs/train/sig_rarl.yaml"}});
  e["figures"] = {{"capture_grid", "capture_maps.png"}, {"critic_grid", "critic_maps.png"}};
  return e;
}

}  // namespace

TEST(ExperimentGrid, SizeAndTilesLandAtTheirPositions) {
  const fs::path dir = test::fresh_dir("grid");
  // Three distinct solid tiles of a size other than the tile's (they are resized), one missing cell.
  const cv::Scalar red(0, 0, 255), green(0, 255, 0), blue(255, 0, 0);
  cv::imwrite((dir / "r.png").string(), solid(100, 80, red));
  cv::imwrite((dir / "g.png").string(), solid(50, 50, green));
  cv::imwrite((dir / "b.png").string(), solid(760, 860, blue));
  GridLayout layout;
  const cv::Mat grid = compose_grid("title", {"row A", "row B"}, {"c0", "c1", "c2"},
                                    {{dir / "r.png", dir / "g.png", dir / "b.png"}, {dir / "b.png", fs::path(), dir / "r.png"}},
                                    layout);
  EXPECT_EQ(grid.cols, layout.width(3));
  EXPECT_EQ(grid.rows, layout.height(2));
  EXPECT_EQ(grid.cols, layout.label_width + 3 * layout.tile_width + 4 * layout.gap);
  const auto at_centre = [&](int r, int c) {
    const auto o = layout.tile_origin(r, c);
    return grid.at<cv::Vec3b>(o[1] + layout.tile_height / 4, o[0] + layout.tile_width / 4);
  };
  EXPECT_EQ(at_centre(0, 0), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(at_centre(0, 1), cv::Vec3b(0, 255, 0));
  EXPECT_EQ(at_centre(0, 2), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(at_centre(1, 0), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(at_centre(1, 1), cv::Vec3b(225, 225, 225));  // not available: grey
  EXPECT_EQ(at_centre(1, 2), cv::Vec3b(0, 0, 255));
  // Tiles fill exactly their rectangle: the last pixel of tile (0, 0) is red, the gap after it is white.
  const auto o = layout.tile_origin(0, 0);
  EXPECT_EQ(grid.at<cv::Vec3b>(o[1] + layout.tile_height - 1, o[0] + layout.tile_width - 1), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(grid.at<cv::Vec3b>(o[1] + 5, o[0] + layout.tile_width + layout.gap / 2), cv::Vec3b(255, 255, 255));
  EXPECT_THROW(compose_grid("t", {"a"}, {"c0"}, {{dir / "r.png", dir / "g.png"}}), std::invalid_argument);
  write_grid_png(grid, dir / "sub" / "grid.png");
  EXPECT_EQ(cv::imread((dir / "sub" / "grid.png").string()).cols, grid.cols);
}

TEST(ExperimentReport, TableAcceptanceAndRecordFromHandMadeJson) {
  const auto e = hand_made_experiment();
  const auto acc = sig_acceptance(e);
  EXPECT_TRUE(acc["hjarl_available"].get<bool>());
  EXPECT_TRUE(acc["recall_ok"].get<bool>());
  EXPECT_FALSE(acc["auc_ok"].get<bool>());  // 0.9 < 0.95 at (-0.5, -0.5)
  EXPECT_FALSE(acc["passed"].get<bool>());
  const std::string md = render_sig_report(e);
  for (const char* s : {"| (0.5, 0) | (0, 0) | (-0.5, -0.5) |", "| optimal HJ defender (reference) | 0.943 / 0.990 |",
                        "| HJARL | 0.942 / 0.990 / 0.998 | 0.805 / 0.985 / 0.970 | 0.514 / 0.981 / 0.900 |",
                        "| RARL | not available | not available | not available |",
                        "| paper, HJARL | 0.959 | 0.832 | 0.615 |", "| paper, RAP | 0.958 | 0.828 | 0.611 |",
                        "| paper, RARL | 0.919 | 0.598 | 0.405 |", "**FAIL**", "**not passed**",
                        "RARL: not available (no config configs/train/sig_rarl.yaml)",
                        "0123456789abcdef0123456789abcdef01234567` (clean)", "![capture maps](capture_maps.png)",
                        "![critic maps](critic_maps.png)", "1000 steps per method, seed 7", "| reused |"}) {
    EXPECT_NE(md.find(s), std::string::npos) << "missing: " << s << "\n" << md;
  }
  // Every HJARL check passing turns the verdict.
  auto e2 = e;
  e2["methods"][1]["positions"][2]["auc"] = 0.96;
  EXPECT_TRUE(sig_acceptance(e2)["passed"].get<bool>());
  // Without HJARL: not checked.
  auto e3 = e;
  e3["methods"].erase(1);
  EXPECT_FALSE(sig_acceptance(e3)["hjarl_available"].get<bool>());
  EXPECT_NE(render_sig_report(e3).find("Not checked"), std::string::npos);
}

// A real (tiny) experiment through the binary: two updates of HJARL on coarse value functions, a 5 x 5 lattice,
// RARL asked for without a config. Then the same command again: HJARL is reused, not retrained.
TEST(ExperimentSig, TinyRunWritesReportAndJsonAndResumes) {
  if (!fs::exists(binary("hjarl"))) GTEST_SKIP() << "build the hjarl target first";
  const fs::path dir = test::fresh_dir("tiny_experiment");
  const fs::path configs = dir / "configs", out = dir / "out";
  fs::create_directories(configs);
  std::ofstream(configs / "sig_hjarl.yaml") << R"(run:
  name: sig_hjarl
  seed: 1
  total_steps: 512
  workers: 1
  output_dir: unused
  value_function_dir: unused
algorithm: hjarl
task:
  name: reach_avoid_sig
  env: {attacker_speed: 1.0, defender_speed: 1.5, capture_radius: 0.1, destinations: [[0.6, 0.8, 0.1, 0.3]],
        defender_action: disk, dt: 0.005, max_steps: 200}
  disturbance: {kind: hj_attacker, value_function_1v1: sig_1v1, value_function_1v0: sig_1v0}
rollout: {num_envs: 2, num_steps: 128}
policy: {actor_hidden: [16, 16], critic_hidden: [16, 16], activation: tanh}
ppo: {num_minibatches: 4, update_epochs: 1}
evaluation: {episodes: 2, seed: 5}
)";
  const std::string command = binary("hjarl").string() + " experiment reach-avoid-sig --steps 512 --seed 3" +
                              " --methods hjarl,rarl --lattice-points 5 --configs " + configs.string() +
                              " --value-functions " + value_function_dir().string() + " --out " + out.string() +
                              " 2>" + (dir / "stderr1.txt").string();
  ASSERT_EQ(test::run_command(command), 0) << read_text(dir / "stderr1.txt");
  const auto e = nlohmann::json::parse(read_text(out / "experiment.json"));
  EXPECT_EQ(e["steps"], 512);
  EXPECT_EQ(e["seed"], 3);
  EXPECT_EQ(e["lattice_points"], 5);
  EXPECT_TRUE(e.contains("git_revision"));
  EXPECT_TRUE(e["wall_seconds"].get<double>() > 0);
  ASSERT_EQ(e["methods"].size(), 3u);
  EXPECT_EQ(e["methods"][0]["name"], "hj_defender");
  EXPECT_TRUE(e["methods"][0]["reference"].get<bool>());
  const auto& h = e["methods"][1];
  EXPECT_EQ(h["name"], "hjarl");
  EXPECT_TRUE(h["available"].get<bool>());
  EXPECT_FALSE(h["reused"].get<bool>());
  EXPECT_EQ(h["config_sha256"].get<std::string>().size(), 64u);
  ASSERT_EQ(h["positions"].size(), 3u);
  for (const auto& c : h["positions"]) {
    EXPECT_GE(c["capture_fraction"].get<double>(), 0.0);
    EXPECT_LE(c["capture_fraction"].get<double>(), 1.0);
    EXPECT_TRUE(c.contains("auc"));
    EXPECT_TRUE(fs::exists(out / c["capture_png"].get<std::string>()));
    EXPECT_TRUE(fs::exists(out / c["critic_png"].get<std::string>()));
    // The per-map JSON is the file `hjarl eval capture-map` writes: 25 starts.
    const auto cj = nlohmann::json::parse(read_text(out / c["capture_json"].get<std::string>()));
    EXPECT_EQ(cj["kind"], "capture_map");
    EXPECT_EQ(cj["lattice"]["points"], 5);
  }
  EXPECT_FALSE(e["methods"][2]["available"].get<bool>());
  EXPECT_NE(e["methods"][2]["reason"].get<std::string>().find("sig_rarl.yaml"), std::string::npos);
  const std::string md = read_text(out / "REPORT.md");
  EXPECT_NE(md.find("| RARL | not available"), std::string::npos);
  EXPECT_NE(md.find("| paper, HJARL | 0.959 | 0.832 | 0.615 |"), std::string::npos);
  EXPECT_NE(md.find("## Acceptance"), std::string::npos);
  // Grids: reference + HJARL + RARL rows for capture maps, HJARL + RARL for critic maps; three columns.
  const GridLayout layout;
  const cv::Mat capture = cv::imread((out / "capture_maps.png").string());
  const cv::Mat critic = cv::imread((out / "critic_maps.png").string());
  EXPECT_EQ(capture.cols, layout.width(3));
  EXPECT_EQ(capture.rows, layout.height(3));
  EXPECT_EQ(critic.rows, layout.height(2));

  const fs::path stamp = out / "train" / "hjarl" / "experiment_run.json";
  const fs::path policy = out / "train" / "hjarl" / "policy" / "policy.hjnn";
  ASSERT_TRUE(fs::exists(stamp));
  const auto stamp_time = fs::last_write_time(stamp), policy_time = fs::last_write_time(policy);
  const std::string again = binary("hjarl").string() + " experiment reach-avoid-sig --steps 512 --seed 3" +
                            " --methods hjarl,rarl --lattice-points 5 --configs " + configs.string() +
                            " --value-functions " + value_function_dir().string() + " --out " + out.string() +
                            " 2>" + (dir / "stderr2.txt").string();
  ASSERT_EQ(test::run_command(again), 0) << read_text(dir / "stderr2.txt");
  const auto e2 = nlohmann::json::parse(read_text(out / "experiment.json"));
  EXPECT_TRUE(e2["methods"][1]["reused"].get<bool>());
  EXPECT_EQ(fs::last_write_time(stamp), stamp_time);
  EXPECT_EQ(fs::last_write_time(policy), policy_time);
  EXPECT_NE(read_text(dir / "stderr2.txt").find("reusing"), std::string::npos);
  // The same policy evaluated the same way: identical numbers.
  EXPECT_EQ(e2["methods"][1]["positions"], e["methods"][1]["positions"]);
  EXPECT_NE(read_text(out / "REPORT.md").find("| reused |"), std::string::npos);
}

// `hjarl eval X` and `hjarl-eval X` are the same code: the same flags give the same JSON (timings aside).
TEST(EvalCommand, UmbrellaCommandMatchesTheAlias) {
  if (!fs::exists(binary("hjarl")) || !fs::exists(binary("hjarl-eval"))) GTEST_SKIP() << "build hjarl and hjarl-eval";
  const fs::path dir = test::fresh_dir("eval_parity");
  const std::string vf = " --value-functions " + value_function_dir().string();
  const auto strip = [](nlohmann::json j) {
    j.erase("seconds");
    j.erase("png");
    j.erase("json");
    return j;
  };
  for (const std::string& args : {std::string("capture-map --hj-defender --defender=-0.5,-0.5 --lattice-points 7"),
                                 std::string("capture-map --standing --attacker scripted --lattice-points 5"),
                                 std::string("critic-map --hj-critic --defender=0,0 --lattice-points 6")}) {
    std::string out_a, out_b;
    ASSERT_EQ(test::run_command(binary("hjarl").string() + " eval " + args + vf + " --out " + (dir / "a").string() + " 2>/dev/null",
                  &out_a),
              0)
        << args;
    ASSERT_EQ(test::run_command(binary("hjarl-eval").string() + " " + args + vf + " --out " + (dir / "b").string() + " 2>/dev/null",
                  &out_b),
              0)
        << args;
    EXPECT_EQ(strip(nlohmann::json::parse(out_a)), strip(nlohmann::json::parse(out_b))) << args;
    EXPECT_EQ(strip(nlohmann::json::parse(read_text(dir / "a.json"))),
              strip(nlohmann::json::parse(read_text(dir / "b.json"))))
        << args;
  }
  // Usage errors are reported the same way (exit 2) by both.
  EXPECT_EQ(test::run_command(binary("hjarl").string() + " eval capture-map --out x" + vf + " 2>/dev/null"), 2);
  EXPECT_EQ(test::run_command(binary("hjarl-eval").string() + " capture-map --out x" + vf + " 2>/dev/null"), 2);
}
