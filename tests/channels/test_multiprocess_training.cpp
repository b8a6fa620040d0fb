// hjarl-learner, three hjarl-worker processes and hjarl-monitor on loopback: a worker killed mid-run costs its
// share of the batch and nothing else, and a learner killed mid-run continues from its last checkpoint with
// --resume, while the surviving workers follow it. (Pendulum, a few hundred steps per update: seconds.)
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../support/child_process.hpp"
#include "../support/test_domain.hpp"

namespace hjarl {
namespace {

using testing::ChildProcess;

std::vector<nlohmann::json> stats_lines(const std::filesystem::path& file) {
  std::vector<nlohmann::json> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  return out;
}

bool wait_for_updates(const std::filesystem::path& file, std::size_t n, double seconds) {
  for (int i = 0; i < static_cast<int>(seconds * 10); ++i) {
    if (stats_lines(file).size() >= n) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

TEST(MultiProcessTraining, SurvivesAKilledWorkerAndResumesAKilledLearner) {
  const auto dir = std::filesystem::temp_directory_path() / ("hjarl_mp_" + std::to_string(getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string domain = std::to_string(testing::exclusive_test_domain());
  // Enough updates that the first learner cannot finish before it is killed, however fast the machine.
  constexpr int kUpdates = 150, kStepsPerUpdate = 3 * 256;
  const std::vector<std::string> common = {
      "--config", std::string(HJARL_SOURCE_DIR) + "/configs/train/pendulum_ppo.yaml",
      "--set", "run.workers=3", "--set", "rollout.num_envs=3", "--set", "rollout.num_steps=256",
      "--set", "run.total_steps=" + std::to_string(kUpdates * kStepsPerUpdate), "--set", "run.checkpoint_every=2",
      "--set", "run.resend_after_seconds=1", "--set", "evaluation.episodes=0",
      "--set", "run.output_dir=" + dir.string(), "--domain", domain};
  auto with = [&](std::vector<std::string> extra) {
    auto a = common;
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  const auto stats = dir / "stats.jsonl";
  auto learner = std::make_unique<ChildProcess>("hjarl-learner", common, (dir / "learner1.log").string());
  std::vector<std::unique_ptr<ChildProcess>> workers;
  for (int k = 0; k < 3; ++k)
    workers.push_back(std::make_unique<ChildProcess>("hjarl-worker", with({"--index", std::to_string(k)}),
                                                     (dir / ("worker" + std::to_string(k) + ".log")).string()));
  ASSERT_TRUE(wait_for_updates(stats, 3, 60)) << "no updates from three workers";

  // The monitor, started late, sees the learner's latest stats.
  {
    ChildProcess monitor("hjarl-monitor", {"--once", "--timeout", "20", "--domain", domain}, (dir / "monitor.log").string());
    EXPECT_EQ(monitor.wait_exit(30), 0);
    std::ifstream in(dir / "monitor.log");
    std::string line, json;
    while (std::getline(in, line))
      if (!line.empty() && line[0] == '{') json = line;
    ASSERT_FALSE(json.empty());
    EXPECT_EQ(nlohmann::json::parse(json).at("run_id"), "pendulum_ppo");
  }

  workers[1]->kill_now();  // mid-run, no goodbye
  const auto at_kill = stats_lines(stats).size();
  // The two survivors fill the dead worker's share after run.resend_after_seconds (1 s here).
  ASSERT_TRUE(wait_for_updates(stats, at_kill + 2, 60)) << "training stopped when a worker died";
  // A worker joins again (the same index: its environments' streams), and the learner is killed.
  workers[1] = std::make_unique<ChildProcess>("hjarl-worker", with({"--index", "1"}), (dir / "worker1b.log").string());
  ASSERT_TRUE(wait_for_updates(stats, at_kill + 6, 60));
  learner->kill_now();
  const auto before = stats_lines(stats);
  ASSERT_LT(before.size(), static_cast<std::size_t>(kUpdates)) << "the first learner finished before it was killed";

  learner = std::make_unique<ChildProcess>("hjarl-learner", with({"--resume", (dir / "checkpoints").string()}),
                                           (dir / "learner2.log").string());
  ASSERT_EQ(learner->wait_exit(180), 0) << "the resumed learner did not finish";
  const auto lines = stats_lines(stats);
  ASSERT_GT(lines.size(), before.size());
  // The resumed run starts right after a checkpoint (every 2 updates) no later than where the first one died.
  const auto first_resumed = lines[before.size()].at("update").get<int>();
  EXPECT_EQ((first_resumed - 1) % 2, 0) << first_resumed;
  EXPECT_LE(first_resumed, before.back().at("update").get<int>() + 1);
  EXPECT_GE(first_resumed, 3);
  // ... and goes on to the end, one update after another.
  for (std::size_t i = before.size() + 1; i < lines.size(); ++i)
    EXPECT_EQ(lines[i].at("update").get<int>(), lines[i - 1].at("update").get<int>() + 1);
  EXPECT_EQ(lines.back().at("update").get<int>(), kUpdates);
  EXPECT_EQ(lines.back().at("total_steps").get<long long>(), kUpdates * kStepsPerUpdate);
  EXPECT_TRUE(std::filesystem::exists(dir / "policy" / "manifest.json"));
  for (auto& w : workers) w.reset();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hjarl

namespace hjarl {
namespace {

// Learner and workers on two network namespaces joined by veth, through a discovery server, UDP only: the
// multi-machine deployment rehearsed on one machine (deploy/launch/netns_rehearsal.sh).
TEST(MultiProcessTraining, AcrossNetworkNamespacesThroughADiscoveryServer) {
  if (getuid() != 0) GTEST_SKIP() << "needs root for ip netns";
  if (std::system("ip netns add hjarl-probe-ns >/dev/null 2>&1 && ip netns del hjarl-probe-ns") != 0)
    GTEST_SKIP() << "network namespaces are not available here";
  if (std::system("command -v fast-discovery-server >/dev/null 2>&1") != 0) GTEST_SKIP() << "no fast-discovery-server";
  const std::string cmd = "HJARL_BIN=" + std::string(HJARL_BINARY_DIR) + "/bin " + std::string(HJARL_SOURCE_DIR) +
                          "/deploy/launch/netns_rehearsal.sh 2>&1";
  FILE* f = popen(cmd.c_str(), "r");
  ASSERT_NE(f, nullptr);
  std::string out;
  char buf[1024];
  while (fgets(buf, sizeof buf, f)) out += buf;
  EXPECT_EQ(pclose(f), 0) << out;
  EXPECT_NE(out.find("8 updates"), std::string::npos) << out;
}

}  // namespace
}  // namespace hjarl
