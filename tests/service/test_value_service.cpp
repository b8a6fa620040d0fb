// The value-function service as its clients see it: a separate `hjarl-solver serve` process on loopback.
// Truth is the local library on the same files: remote answers must be bit-identical to it, snapshots must
// hash to the files' values_sha256, bad requests must be refused by name while good clients go on, and a
// service that dies must turn into timeouts, then be found again when it restarts.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "hjarl/common/sha256.hpp"
#include "hjarl/dds/message_types.hpp"
#include "hjarl/dds/request_reply.hpp"
#include "hjarl/hj/interpolation.hpp"
#include "hjarl/hj/solve_config.hpp"
#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/service/value_function_client.hpp"
#include "hjarl/service/value_function_service.hpp"
#include "hjarl/service/wire.hpp"
#include "../support/test_domain.hpp"
#include "service_process.hpp"

namespace hjarl::service {
namespace {

using namespace std::chrono_literals;
using testing::ServiceProcess;

// Coarse versions of the shipped problems (seconds to solve), plus a quadrotor with two levels.
constexpr const char* kConfig = R"(
output_dir: unused
value_functions:
  - name: sig_1v1
    system: sig_1v1
    parameters: {attacker_speed: 1.0, defender_speed: 1.5, capture_radius: 0.1, destinations: [[0.6, 0.8, 0.1, 0.3]]}
    grid: {lo: [-1, -1, -1, -1], hi: [1, 1, 1, 1], points: [13, 13, 13, 13]}
    mode: reach_avoid
    time: {horizon: 0.5}
  - name: sig_1v0
    system: sig_1v0
    parameters: {attacker_speed: 1.0, destinations: [[0.6, 0.8, 0.1, 0.3]]}
    grid: {lo: [-1, -1], hi: [1, 1], points: [101, 101]}
    mode: brt
    time: {horizon: 1.0}
  - name: quadrotor
    system: quadrotor_6d
    levels: {from: 0.0, to: 1.0, count: 2}
    grid:
      lo: [-1.3, -1.3, -1.3, -3.1, -3.1, -3.1]
      hi: [1.3, 1.3, 1.3, 3.1, 3.1, 3.1]
      points: [5, 5, 5, 5, 5, 5]
    mode: max_over_time
    time: {horizon: 0.1}
)";

int test_domain() { return testing::exclusive_test_domain(); }

class ValueService : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::filesystem::path(std::filesystem::temp_directory_path() /
                                     ("hjarl_service_test_" + std::to_string(getpid())));
    std::filesystem::create_directories(*dir_);
    config_ = new std::filesystem::path(*dir_ / "config.yaml");
    std::ofstream(*config_) << kConfig;
    service_ = new ServiceProcess(serve_args());
  }
  static void TearDownTestSuite() {
    delete service_;
    std::filesystem::remove_all(*dir_);
    delete dir_;
    delete config_;
  }
  static std::vector<std::string> serve_args(int chunk_kib = 256) {
    return {"serve", "--dir", (*dir_ / "vf").string(), "--config", config_->string(), "--domain",
            std::to_string(test_domain()), "--chunk-kib", std::to_string(chunk_kib)};
  }

  void SetUp() override {
    dds::ParticipantOptions o;
    o.domain_id = test_domain();
    o.name = "test-client";
    participant_ = std::make_unique<dds::Participant>(o);
  }

  static hj::ValueFunction file(const std::string& name) { return hj::load_value_function(*dir_ / "vf" / name); }
  ClientOptions options(AccessMode mode) const {
    ClientOptions c;
    c.mode = mode;
    c.local_dir = *dir_ / "vf";
    c.timeout = 5000ms;
    return c;
  }

  static std::filesystem::path* dir_;
  static std::filesystem::path* config_;
  static ServiceProcess* service_;
  std::unique_ptr<dds::Participant> participant_;
};

std::filesystem::path* ValueService::dir_ = nullptr;
std::filesystem::path* ValueService::config_ = nullptr;
ServiceProcess* ValueService::service_ = nullptr;

// Uniform states over the grid, plus a margin outside it (clamped, and reported).
std::vector<double> random_states(const hj::Grid& grid, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> x(static_cast<std::size_t>(count) * grid.ndim());
  for (int i = 0; i < count; ++i)
    for (int d = 0; d < grid.ndim(); ++d) {
      const double span = grid.hi(d) - grid.lo(d);
      x[i * grid.ndim() + d] = std::uniform_real_distribution<double>(grid.lo(d) - 0.1 * span, grid.hi(d) + 0.1 * span)(rng);
    }
  return x;
}

TEST_F(ValueService, CatalogListsEveryFileWithItsHash) {
  ValueFunctionClient client(participant_.get(), options(AccessMode::remote));
  const auto entries = client.catalog();
  std::set<std::string> names;
  for (const auto& e : entries) {
    names.insert(e.name());
    const auto info = hj::read_value_function_info(*dir_ / "vf" / e.name());
    ASSERT_TRUE(info) << e.name();
    const auto sidecar = nlohmann::json::parse(std::ifstream(*dir_ / "vf" / (e.name() + ".json")));
    EXPECT_EQ(e.values_sha256(), sidecar.at("values_sha256").get<std::string>()) << e.name();
    EXPECT_EQ(e.problem_hash(), info->problem_hash);
    EXPECT_EQ(e.axes().size(), sidecar.at("grid").at("points").size());
  }
  EXPECT_TRUE(names.count("sig_1v1") && names.count("sig_1v0") && names.size() == 4u)
      << "expected sig_1v1, sig_1v0 and two quadrotor levels, got " << names.size();
}

TEST_F(ValueService, RemoteBatchesAreBitIdenticalToLocalInterpolation) {
  ValueFunctionClient client(participant_.get(), options(AccessMode::remote));
  for (const std::string name : {"sig_1v1", "sig_1v0"}) {
    const auto vf = file(name);
    const hj::ValueInterpolator interp(vf.grid, vf.values);
    const auto system = hj::system_of(vf.info);
    auto remote = client.open(name);
    ASSERT_EQ(client.last_choice(), "remote");
    const int nd = vf.grid.ndim();
    for (int count : {1, 64, 1000}) {
      const auto x = random_states(vf.grid, count, 17 + count);
      hj::ValueQueryResult r;
      remote->query(x, {.optimal_control = true, .worst_disturbance = true}, r);
      ASSERT_EQ(r.count(), count);
      std::vector<float> v(count), g(static_cast<std::size_t>(count) * nd);
      const auto clamped = interp.evaluate_batch(x.data(), count, v.data(), g.data());
      EXPECT_EQ(std::memcmp(v.data(), r.values.data(), v.size() * 4), 0) << name << " values, batch " << count;
      EXPECT_EQ(std::memcmp(g.data(), r.gradients.data(), g.size() * 4), 0) << name << " gradients, batch " << count;
      std::int64_t outside = 0;
      for (auto b : r.in_bounds) outside += b == 0;
      EXPECT_EQ(outside, clamped);
      // Optimal inputs from the local system model at the local gradient.
      std::vector<float> xf(nd), u(system->control_dim()), d(system->disturbance_dim());
      for (int i = 0; i < count; ++i) {
        for (int k = 0; k < nd; ++k) xf[k] = static_cast<float>(x[i * nd + k]);
        system->optimal_control(xf.data(), &g[i * nd], u.data());
        system->optimal_disturbance(xf.data(), &g[i * nd], d.data());
        ASSERT_EQ(std::memcmp(u.data(), &r.optimal_controls[i * u.size()], u.size() * 4), 0) << name << " state " << i;
        ASSERT_EQ(std::memcmp(d.data(), &r.worst_disturbances[i * d.size()], d.size() * 4), 0) << name << " state " << i;
      }
    }
  }
}

TEST_F(ValueService, WorstDisturbanceAtAnotherLevelScalesTheBox) {
  ValueFunctionClient client(participant_.get(), options(AccessMode::remote));
  std::string level1;
  for (const auto& e : client.catalog())
    if (e.system() == "quadrotor_6d" && e.has_level() && e.level() == 1.0) level1 = e.name();
  ASSERT_FALSE(level1.empty());
  auto remote = client.open(level1);
  const auto x = random_states(remote->grid(), 50, 5);
  hj::ValueQueryResult at1, at2;
  remote->query(x, {.worst_disturbance = true}, at1);
  remote->query(x, {.worst_disturbance = true, .level = 2.0}, at2);
  ASSERT_EQ(at1.worst_disturbances.size(), at2.worst_disturbances.size());
  // A box disturbance's worst case is a corner: doubling the level doubles every component.
  for (std::size_t i = 0; i < at1.worst_disturbances.size(); ++i)
    EXPECT_FLOAT_EQ(at2.worst_disturbances[i], 2.0f * at1.worst_disturbances[i]) << i;
  hj::ValueQueryResult r;
  auto game = client.open("sig_1v1");
  EXPECT_THROW(game->query(std::vector<double>{0, 0, 0.5, 0.5}, {.worst_disturbance = true, .level = 1.0}, r),
               hj::ValueQueryError);
}

TEST_F(ValueService, SnapshotMatchesTheFileAndItsHash) {
  for (int kib : {256}) {
    const auto vf = file("sig_1v1");
    ValueFunctionClient client(participant_.get(), options(AccessMode::remote));
    const auto entries = client.catalog();
    const auto it = std::find_if(entries.begin(), entries.end(), [](const auto& e) { return e.name() == "sig_1v1"; });
    ASSERT_NE(it, entries.end());
    SnapshotProgress stats;
    const auto snapshot = download_snapshot(*participant_, *it, 5000ms, 0, {}, &stats);
    EXPECT_EQ(snapshot.values, vf.values);
    EXPECT_EQ(sha256_hex(snapshot.values.data(), snapshot.values.size() * 4), it->values_sha256());
    EXPECT_EQ(stats.chunks_received, (vf.values.size() * 4 + (kib << 10) - 1) / (kib << 10));
    EXPECT_EQ(stats.restarts, 0);
    EXPECT_EQ(snapshot.grid.shape(), vf.grid.shape());
    EXPECT_EQ(snapshot.info.problem_hash, vf.info.problem_hash);
  }
}

TEST_F(ValueService, AutomaticModeSnapshotsSmallGridsAndQueriesLargeOnes) {
  auto o = options(AccessMode::automatic);
  ValueFunctionClient small(participant_.get(), o);
  auto a = small.open("sig_1v0");
  EXPECT_EQ(small.last_choice(), "snapshot");
  o.snapshot_limit_bytes = 1000;  // below every table
  ValueFunctionClient tight(participant_.get(), o);
  auto b = tight.open("sig_1v0");
  EXPECT_EQ(tight.last_choice(), "remote");
  ValueFunctionClient local(nullptr, options(AccessMode::local));
  auto c = local.open("sig_1v0");
  // The same interface and the same numbers in all three modes.
  const auto x = random_states(a->grid(), 200, 3);
  hj::ValueQueryResult ra, rb, rc;
  a->query(x, {}, ra);
  b->query(x, {}, rb);
  c->query(x, {}, rc);
  EXPECT_EQ(ra.values, rc.values);
  EXPECT_EQ(rb.values, rc.values);
  EXPECT_EQ(rb.gradients, rc.gradients);
}

TEST_F(ValueService, MalformedRequestsAreRefusedByNameWhileOthersAreServed) {
  // A good client keeps querying on its own participant throughout.
  std::atomic<bool> stop{false};
  std::atomic<int> good{0}, bad{0};
  std::thread good_client([&] {
    dds::ParticipantOptions o;
    o.domain_id = test_domain();
    o.name = "good-client";
    dds::Participant p(o);
    ValueFunctionClient client(&p, options(AccessMode::remote));
    auto remote = client.open("sig_1v1");
    const auto x = random_states(remote->grid(), 64, 9);
    hj::ValueQueryResult r;
    while (!stop) {
      try {
        remote->query(x, {}, r);
        ++good;
      } catch (const std::exception&) {
        ++bad;
      }
    }
  });
  dds::Requester<msg::ValueQueryRequest, msg::ValueQueryReply> raw(*participant_, dds::topics::kValueQueryService);
  ASSERT_TRUE(raw.wait_for_service(5s));
  ASSERT_TRUE(dds::wait_until([&] { return good > 0; }, 10s)) << "the good client was never served";
  auto request = [&](auto edit) {
    msg::ValueQueryRequest q;
    q.schema_version(msg::SCHEMA_VERSION);
    q.sender_id("test");
    q.name("sig_1v1");
    q.state_dim(4);
    q.states({0.1, 0.2, 0.3, 0.4});
    edit(q);
    msg::ValueQueryReply rep;
    EXPECT_TRUE(raw.call(q, rep, 10s));
    return rep;
  };
  struct Case {
    const char* what;
    std::function<void(msg::ValueQueryRequest&)> edit;
    std::int32_t status;
    const char* says;
  };
  const std::vector<Case> cases = {
      {"schema", [](auto& q) { q.schema_version(99); }, kBadRequest, "schema version 99"},
      {"name", [](auto& q) { q.name("sig_9v9"); }, kUnknownName, "sig_9v9"},
      {"dimension", [](auto& q) { q.state_dim(3); }, kInvalidQuery, "4-dimensional"},
      {"ragged", [](auto& q) { q.states({0.1, 0.2, 0.3}); }, kInvalidQuery, "whole number"},
      {"nan", [](auto& q) { q.states({0.1, std::nan(""), 0.3, 0.4}); }, kInvalidQuery, "entry 1 is not finite"},
      {"inf", [](auto& q) { q.states({0.1, 0.2, 0.3, INFINITY}); }, kInvalidQuery, "entry 3 is not finite"},
      {"empty", [](auto& q) { q.states({}); }, kInvalidQuery, "empty batch"},
      {"level", [](auto& q) { q.has_level(true); q.level(1.0); }, kInvalidQuery, "no levels"},
      {"oversize", [](auto& q) { q.states(std::vector<double>(4 * (hj::kMaxQueryBatch + 1), 0.0)); }, kInvalidQuery,
       "exceeds the limit"},
  };
  for (const auto& c : cases) {
    const auto rep = request(c.edit);
    EXPECT_EQ(rep.status(), c.status) << c.what << ": " << rep.error();
    EXPECT_NE(rep.error().find(c.says), std::string::npos) << c.what << ": " << rep.error();
    EXPECT_TRUE(rep.values().empty()) << c.what;
  }
  const auto fine = request([](auto&) {});
  EXPECT_EQ(fine.status(), kOk) << fine.error();
  const int served_so_far = good;
  EXPECT_TRUE(dds::wait_until([&] { return good > served_so_far + 10; }, 10s));
  stop = true;
  good_client.join();
  EXPECT_EQ(bad, 0);
}

TEST_F(ValueService, QueryCliGivesTheSameJsonRemoteAndLocal) {
  const std::string exe = std::string(HJARL_BINARY_DIR) + "/bin/hjarl-solver";
  auto run = [&](const std::string& args) {
    const std::string cmd = exe + " query " + args + " --inputs --state 0.1,0.2,-0.3,0.4 2>/dev/null";
    std::string out;
    FILE* f = popen(cmd.c_str(), "r");
    char buf[4096];
    while (fgets(buf, sizeof buf, f)) out += buf;
    EXPECT_EQ(pclose(f), 0) << cmd;
    return out;
  };
  const auto local = run((*dir_ / "vf" / "sig_1v1").string());
  const auto remote = run("--remote sig_1v1 --domain " + std::to_string(test_domain()));
  EXPECT_FALSE(local.empty());
  EXPECT_EQ(local, remote);
  EXPECT_NE(local.find("\"worst_disturbance\""), std::string::npos);
}

// Runs last in this file: it stops the shared service (and starts its own).
TEST_F(ValueService, ZRestartedServiceIsFoundAgain) {
  // The default timeout outlasts the participant lease (3 s): by the time the first query gives up, the
  // dead service has been dropped, and sending to its stale shared-memory port stalls no one.
  ValueFunctionClient client(participant_.get(), options(AccessMode::remote));
  auto remote = client.open("sig_1v1");
  const auto x = random_states(remote->grid(), 8, 1);
  hj::ValueQueryResult before, during, after;
  remote->query(x, {}, before);

  service_->kill_now();  // a crash: no goodbye on the wire
  const auto t0 = dds::Clock::now();
  EXPECT_THROW(remote->query(x, {}, during), hj::ValueQueryError);
  EXPECT_LT(dds::Clock::now() - t0, 10s) << "a vanished service must be a timeout, not a hang";

  delete service_;
  service_ = new ServiceProcess(serve_args());
  remote->query(x, {}, after);
  EXPECT_EQ(before.values, after.values);

  const auto entries = client.catalog();
  const auto it = std::find_if(entries.begin(), entries.end(), [](const auto& e) { return e.name() == "sig_1v1"; });
  ASSERT_NE(it, entries.end());
  EXPECT_EQ(download_snapshot(*participant_, *it, 1500ms, 5).values, file("sig_1v1").values);
}

// A fake service (in this process, on a domain of its own) that stalls after a few chunks and damages one:
// the download must ask again from the first chunk it lacks, refuse the damaged chunk, and end up exact.
TEST_F(ValueService, SnapshotResumesAfterAStallAndRefusesADamagedChunk) {
  const auto vf = file("sig_1v1");
  const auto entry = catalog_entry(vf);
  dds::ParticipantOptions o;
  static const int fake_domain = testing::claim_test_domain();  // away from the real service
  o.domain_id = fake_domain;
  o.name = "fake-service";
  dds::Participant fake(o);
  o.name = "client";
  dds::Participant client(o);
  dds::Replier<msg::SnapshotRequest, msg::SnapshotChunk> replier(fake, dds::topics::kSnapshotService);
  constexpr std::size_t kChunk = 8 << 10;
  const std::uint64_t bytes = vf.values.size() * 4, total = (bytes + kChunk - 1) / kChunk;
  ASSERT_GE(total, 8u);
  std::vector<std::uint64_t> firsts;  // first chunk of every request the fake saw
  std::atomic<bool> stop{false};
  std::thread server([&] {
    msg::SnapshotRequest req;
    dds::SampleIdentity id;
    int round = 0;
    while (!stop) {
      if (!replier.take_request(req, id, 50ms)) continue;
      firsts.push_back(req.first_chunk());
      ++round;
      const auto* raw = reinterpret_cast<const std::uint8_t*>(vf.values.data());
      for (std::uint64_t k = req.first_chunk(); k < total; ++k) {
        if (round == 1 && k == 3) break;  // stall: the rest never comes
        msg::SnapshotChunk c;
        c.schema_version(msg::SCHEMA_VERSION);
        c.name(req.name());
        c.values_sha256(entry.values_sha256());
        c.chunk_index(k);
        c.chunk_total(total);
        c.offset(k * kChunk);
        const std::uint64_t n = std::min<std::uint64_t>(kChunk, bytes - k * kChunk);
        c.data().assign(raw + k * kChunk, raw + k * kChunk + n);
        c.chunk_sha256(sha256_hex(c.data().data(), n));
        if (round == 2 && k == 5) c.data()[7] ^= 0x40;  // damaged on the way
        c.status(kOk);
        replier.reply(id, c);
      }
    }
  });
  SnapshotProgress stats;
  const auto snapshot = download_snapshot(client, entry, 700ms, 5, {}, &stats);
  stop = true;
  server.join();
  EXPECT_EQ(snapshot.values, vf.values);
  EXPECT_EQ(stats.chunks_received, total);
  EXPECT_EQ(stats.restarts, 2);
  ASSERT_EQ(firsts.size(), 3u);
  EXPECT_EQ(firsts[0], 0u);
  EXPECT_EQ(firsts[1], 3u);  // resumed where the stall left it
  EXPECT_EQ(firsts[2], 5u);  // and again from the damaged chunk
}

}  // namespace
}  // namespace hjarl::service
