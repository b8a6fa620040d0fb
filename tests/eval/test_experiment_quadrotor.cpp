// hjarl experiment quadrotor's non-training parts on hand-made inputs: learning curves from a hand-written
// stats.jsonl, the plot's pixels where the numbers put them, the acceptance rule on hand-made tables, the report.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "eval_test_support.hpp"
#include "hjarl/eval/experiment_quadrotor.hpp"

namespace hjarl::eval {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path write_file(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("hjarl_test_quadrotor_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

TEST(QuadrotorExperiment, LearningCurveSkipsUpdatesWithoutEpisodes) {
  const auto p = write_file("stats.jsonl",
                            "{\"total_steps\": 1000, \"episodes\": 0}\n"
                            "{\"total_steps\": 2000, \"episodes\": 3, \"episode_length_mean\": 120.5, "
                            "\"episode_return_mean\": -40}\n"
                            "\n"
                            "{\"total_steps\": 3000, \"episodes\": 1, \"episode_length_mean\": 1000, "
                            "\"episode_return_mean\": -2.5}\n");
  const auto c = read_learning_curve(p, "HJARL");
  EXPECT_EQ(c.label, "HJARL");
  EXPECT_EQ(c.steps, (std::vector<double>{2000, 3000}));
  EXPECT_EQ(c.episode_length, (std::vector<double>{120.5, 1000}));
  EXPECT_EQ(c.episode_return, (std::vector<double>{-40, -2.5}));
  fs::remove(p);
}

TEST(QuadrotorExperiment, LearningCurveNamesTheBadLine) {
  const auto bad = write_file("bad.jsonl", "{\"total_steps\": 1, \"episodes\": 0}\n{not json\n");
  try {
    read_learning_curve(bad, "x");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(bad.string() + ":2"), std::string::npos) << e.what();
  }
  const auto missing = write_file("missing.jsonl", "{\"total_steps\": 1, \"episodes\": 2}\n");
  EXPECT_THROW(read_learning_curve(missing, "x"), std::runtime_error);
  EXPECT_THROW(read_learning_curve("/nonexistent/stats.jsonl", "x"), std::runtime_error);
  fs::remove(bad);
  fs::remove(missing);
}

// A curve that is flat at its panel's top draws its colour along one row of the panel and nowhere below it.
TEST(QuadrotorExperiment, PlotDrawsEachCurveInItsColour) {
  LearningCurve high{"high", {0, 5e6, 1e7}, {1000, 1000, 1000}, {0, 0, 0}};
  LearningCurve low{"low", {0, 5e6, 1e7}, {100, 100, 100}, {-50, -50, -50}};
  const cv::Mat img = plot_learning_curves({high, low}, "test");
  ASSERT_FALSE(img.empty());
  auto count_colour = [&](const cv::Scalar& c, int row_lo, int row_hi) {
    int n = 0;
    for (int y = row_lo; y < row_hi; ++y)
      for (int x = 0; x < img.cols; ++x) {
        const auto p = img.at<cv::Vec3b>(y, x);
        // Anti-aliased lines: the colour within a small tolerance.
        if (std::abs(p[0] - c[0]) <= 30 && std::abs(p[1] - c[1]) <= 30 && std::abs(p[2] - c[2]) <= 30) ++n;
      }
    return n;
  };
  const cv::Scalar a = learning_curve_colour(0), b = learning_curve_colour(1);
  ASSERT_NE(a, b);
  // Both panels span the rows from 110 to 490; the length range is [55, 1045] after padding, so the high curve
  // (1000) sits near the top (row ~127) and the low one (100) near the bottom (row ~473); the return panel's
  // range [-52.5, 2.5] puts them on the same rows.
  EXPECT_GT(count_colour(a, 115, 140), 800) << "the high curve along the top of both panels";
  EXPECT_EQ(count_colour(a, 220, 490), 0);
  EXPECT_GT(count_colour(b, 460, 490), 800) << "the low curve along the bottom of both panels";
  EXPECT_EQ(count_colour(b, 115, 320), 0);
}

json method(const std::string& name, double hj, double random, double constant) {
  return {{"name", name},
          {"label", name},
          {"available", true},
          {"results",
           {{"hj_random_level", {{"length_mean", hj}, {"length_std", 1.0}}},
            {"random", {{"length_mean", random}, {"length_std", 2.0}}},
            {"constant", {{"length_mean", constant}, {"length_std", 3.0}}}}}};
}

TEST(QuadrotorExperiment, AcceptanceNeedsEveryColumn) {
  json e = {{"methods", json::array({method("hjarl", 950, 1000, 901), method("rarl", 300, 900, 901),
                                     method("rap", 400, 999, 200), method("ppo", 999, 999, 999)})}};
  auto a = quadrotor_acceptance(e);
  EXPECT_TRUE(a["length_ok"]);
  EXPECT_TRUE(a["versus_ok"]) << "a tie (901 = 901) counts as >=; PPO is not compared";
  EXPECT_TRUE(a["passed"]);

  e["methods"][0]["results"]["constant"]["length_mean"] = 899.0;
  a = quadrotor_acceptance(e);
  EXPECT_FALSE(a["length_ok"]);
  EXPECT_FALSE(a["versus_ok"]) << "RARL's 901 > 899";
  EXPECT_EQ(a["versus"]["rarl"], json::array({true, true, false}));
  EXPECT_FALSE(a["passed"]);

  e["methods"][0]["results"].erase("random");
  a = quadrotor_acceptance(e);
  EXPECT_TRUE(a["hjarl"][1].is_null());
  EXPECT_FALSE(a["passed"]) << "a missing column fails";

  e["methods"][0]["available"] = false;
  a = quadrotor_acceptance(e);
  EXPECT_FALSE(a["hjarl_available"]);
  EXPECT_FALSE(a["passed"]);
}

TEST(QuadrotorExperiment, ReportHasBothTablesAndTheVerdict) {
  json e = {{"steps", 1000},
            {"methods", json::array({method("hjarl", 950.4, 1000, 920), method("rarl", 300, 900, 901),
                                     {{"name", "rap"}, {"label", "RAP"}, {"available", false}, {"reason", "no config"}}})},
            {"figures", {{"learning_curves", "learning_curves.png"}}}};
  const std::string md = render_quadrotor_report(e);
  EXPECT_NE(md.find("| hjarl | 950 +- 1 | 1000 +- 2 | 920 +- 3 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| paper, HJARL | 702 +- 454 | 901 +- 295 | 677 +- 457 |"), std::string::npos) << md;
  EXPECT_NE(md.find("RAP: not available (no config)"), std::string::npos);
  EXPECT_NE(md.find("![learning curves](learning_curves.png)"), std::string::npos);
  EXPECT_NE(md.find("Overall: **passed**"), std::string::npos) << md;
}


// A real (tiny) experiment through the binary: 3 levels on a 7^6 grid, a few thousand steps per method, 2 x 2
// episodes; then the same command again reuses the solves, the runs and the evaluations.
TEST(QuadrotorExperiment, TinyRunWritesReportAndResumes) {
  if (!fs::exists(test::binary("hjarl"))) GTEST_SKIP() << "build the hjarl target first";
  const fs::path dir = test::fresh_dir("tiny_quadrotor"), configs = dir / "configs", out = dir / "out";
  fs::create_directories(configs);
  const std::string source = HJARL_SOURCE_DIR;
  auto shrink = [&](const fs::path& from, const fs::path& to, std::vector<std::pair<std::string, std::string>> edits) {
    std::string text = test::read_text(from);
    ASSERT_FALSE(text.empty()) << from;
    for (const auto& [a, b] : edits) {
      const auto at = text.find(a);
      ASSERT_NE(at, std::string::npos) << a << " in " << from;
      text.replace(at, a.size(), b);
    }
    std::ofstream(to) << text;
  };
  const std::pair<std::string, std::string> three_levels{"levels: {from: 0.0, to: 2.0, count: 21}",
                                                         "levels: {from: 0.0, to: 2.0, count: 3}"};
  shrink(source + "/configs/quadrotor.yaml", dir / "quadrotor.yaml",
         {three_levels, {"points: [15, 15, 15, 15, 15, 15]", "points: [7, 7, 7, 7, 7, 7]"}, {"horizon: 2.0", "horizon: 0.1"}});
  for (const std::string m : {"hjarl", "ppo", "rarl"}) {
    std::vector<std::pair<std::string, std::string>> edits{{"num_envs: 32", "num_envs: 2"},
                                                           {"num_steps: 2048", "num_steps: 256"},
                                                           {"num_minibatches: 1024", "num_minibatches: 8"},
                                                           {"episodes: 30", "episodes: 0"}};
    if (m == "hjarl") edits.push_back(three_levels);
    shrink(source + "/configs/train/quadrotor_" + m + ".yaml", configs / ("quadrotor_" + m + ".yaml"), edits);
  }
  const std::string command = test::binary("hjarl").string() + " experiment quadrotor --steps 1024 --methods hjarl,ppo,rarl,rap" +
                              " --episodes 2 --eval-seeds 2 --configs " + configs.string() + " --solve-config " +
                              (dir / "quadrotor.yaml").string() + " --value-functions " + (dir / "vf").string() +
                              " --out " + out.string();
  ASSERT_EQ(test::run_command(command + " 2>" + (dir / "stderr1.txt").string()), 0) << test::read_text(dir / "stderr1.txt");
  const auto e = json::parse(test::read_text(out / "experiment.json"));
  ASSERT_EQ(e["methods"].size(), 4u);
  for (int k = 0; k < 3; ++k) {
    const auto& m = e["methods"][k];
    ASSERT_TRUE(m["available"].get<bool>()) << m.dump();
    EXPECT_FALSE(m["reused"].get<bool>());
    for (const char* d : kQuadrotorDisturbances) {
      const auto& c = m["results"][d];
      EXPECT_EQ(c["episodes"], 4) << m["name"] << " " << d;
      EXPECT_GE(c["length_mean"].get<double>(), 1.0);
      EXPECT_LE(c["length_mean"].get<double>(), 1000.0);
      EXPECT_EQ(c["length_per_seed"].size(), 2u);
      // The mean over all episodes is the mean of the two seeds' means (equal episodes per seed).
      EXPECT_NEAR(c["length_mean"].get<double>(),
                  0.5 * (c["length_per_seed"][0].get<double>() + c["length_per_seed"][1].get<double>()), 1e-9);
      EXPECT_TRUE(fs::exists(out / c["file"].get<std::string>()));
    }
  }
  EXPECT_FALSE(e["methods"][3]["available"].get<bool>()) << "no quadrotor_rap.yaml in the configs folder";
  EXPECT_EQ(e["value_function_solves"].size(), 3u);
  EXPECT_TRUE(fs::exists(out / "learning_curves.png"));
  EXPECT_NE(test::read_text(out / "REPORT.md").find("| paper, RAP | 257 +- 411 | 802 +- 394 | 675 +- 458 |"),
            std::string::npos);

  ASSERT_EQ(test::run_command(command + " 2>" + (dir / "stderr2.txt").string()), 0) << test::read_text(dir / "stderr2.txt");
  const auto e2 = json::parse(test::read_text(out / "experiment.json"));
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(e2["methods"][k]["reused"].get<bool>());
  for (const auto& s : e2["value_function_solves"]) EXPECT_TRUE(s["reused"].get<bool>());
  const std::string err2 = test::read_text(dir / "stderr2.txt");
  EXPECT_EQ(err2.find("evaluating"), std::string::npos) << "finished evaluations are reused:\n" << err2;
  EXPECT_EQ(e2["methods"][0]["results"], e["methods"][0]["results"]);

  // New values under the same problem (what new numerics do): level 0 takes level 1's values. HJARL, which trains
  // against the levels, trains again; PPO and RARL do not, but their random-HJ evaluations run again, and only those.
  const fs::path vf = dir / "vf";
  fs::copy_file(vf / "quadrotor_level1.00.npy", vf / "quadrotor_level0.00.npy", fs::copy_options::overwrite_existing);
  auto sidecar = json::parse(test::read_text(vf / "quadrotor_level0.00.json"));
  sidecar["values_sha256"] = json::parse(test::read_text(vf / "quadrotor_level1.00.json"))["values_sha256"];
  std::ofstream(vf / "quadrotor_level0.00.json") << sidecar.dump(2);
  ASSERT_EQ(test::run_command(command + " 2>" + (dir / "stderr3.txt").string()), 0) << test::read_text(dir / "stderr3.txt");
  const auto e3 = json::parse(test::read_text(out / "experiment.json"));
  const std::string err3 = test::read_text(dir / "stderr3.txt");
  for (const auto& s : e3["value_function_solves"]) EXPECT_TRUE(s["reused"].get<bool>());
  EXPECT_FALSE(e3["methods"][0]["reused"].get<bool>()) << err3;
  EXPECT_TRUE(e3["methods"][1]["reused"].get<bool>()) << err3;
  EXPECT_TRUE(e3["methods"][2]["reused"].get<bool>()) << err3;
  EXPECT_NE(err3.find("evaluating ppo under hj_random_level"), std::string::npos) << err3;
  EXPECT_EQ(err3.find("evaluating ppo under random "), std::string::npos) << err3;
  EXPECT_EQ(err3.find("evaluating ppo under constant"), std::string::npos) << err3;
}

}  // namespace
}  // namespace hjarl::eval
