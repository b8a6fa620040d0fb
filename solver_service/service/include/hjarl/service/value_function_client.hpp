#pragma once
// How rollout workers and the robot bridge get a value function, in one of three modes behind the one
// hj::ValueFunctionSource interface:
//   local      a file in a folder (or a downloaded snapshot), interpolated in this process;
//   remote     every query is a request to the service (nothing is held here);
//   automatic  the snapshot when the interpolation table fits under a size limit, remote otherwise.
// A service that vanishes turns queries into ValueQueryErrors after the timeout, never a hang; a restarted
// service is matched again and the next query goes through.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hjarl/dds/participant.hpp"
#include "hjarl/hj/value_function.hpp"
#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/msg/ValueFunctionCatalog.h"

namespace hjarl::service {

enum class AccessMode { local, remote, automatic };
AccessMode access_mode_from_string(const std::string& name);  // local | remote | auto; throws naming the choices

struct ClientOptions {
  AccessMode mode = AccessMode::automatic;
  std::filesystem::path local_dir;  // local mode: where the value-function files are
  // automatic: snapshot when the interpolation table (values and gradients) is at most this many bytes.
  std::uint64_t snapshot_limit_bytes = std::uint64_t{1} << 30;
  std::chrono::milliseconds timeout{5000};  // per query, per snapshot chunk, and for discovery
};

// The remote mode's source: each query() is one request/reply with the service. One thread at a time.
class RemoteValueFunction final : public hj::ValueFunctionSource {
 public:
  RemoteValueFunction(dds::Participant& participant, const msg::ValueFunctionEntry& entry,
                      std::chrono::milliseconds timeout);
  ~RemoteValueFunction() override;
  const hj::ValueFunctionInfo& info() const override { return info_; }
  const hj::Grid& grid() const override { return grid_; }
  void query(std::span<const double> states, const hj::ValueQueryOptions& options, hj::ValueQueryResult& out) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  hj::ValueFunctionInfo info_;
  hj::Grid grid_;
};

struct SnapshotProgress {
  std::uint64_t chunks_received = 0, chunk_total = 0, bytes = 0;
  int restarts = 0;  // times the download asked again from the first missing chunk
};

// Downloads a whole value function, chunk by chunk, each checked against its SHA-256 and the whole against
// the catalog's values_sha256. A stall (no chunk within the timeout) asks again from the first missing
// chunk, up to `max_restarts` times; a changed version or an error reply throws ValueQueryError.
hj::ValueFunction download_snapshot(dds::Participant& participant, const msg::ValueFunctionEntry& entry,
                                    std::chrono::milliseconds timeout, int max_restarts = 5,
                                    const std::function<void(const SnapshotProgress&)>& progress = {},
                                    SnapshotProgress* stats = nullptr);

class ValueFunctionClient {
 public:
  // `participant` may be null for the local mode only.
  ValueFunctionClient(dds::Participant* participant, ClientOptions options);
  ~ValueFunctionClient();

  // The service's catalog, waiting up to the timeout for it; throws ValueQueryError when none arrives.
  std::vector<msg::ValueFunctionEntry> catalog();
  // The named value function in the client's mode.
  std::unique_ptr<hj::ValueFunctionSource> open(const std::string& name);
  // What the automatic mode chose for the last open() ("local", "snapshot" or "remote").
  const std::string& last_choice() const { return last_choice_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string last_choice_;
};

}  // namespace hjarl::service
