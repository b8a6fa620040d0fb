#pragma once
// The value-function service: publishes the catalog of the value functions it holds (transient-local, so
// late clients see it), answers batched value / gradient / optimal-input queries with the same numbers the
// local library computes, and streams whole value functions as checksummed chunks (snapshots).
//
// Requests are served on two threads of the service's own (queries, snapshots), never on Fast DDS's listener
// threads: a long snapshot stream does not hold up queries, and no reply blocks the receive path.
// A bad request (unknown name, wrong dimension, NaN, oversize batch, wrong schema) gets an error reply that
// names the problem; the service goes on serving everyone else.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "hjarl/dds/participant.hpp"
#include "hjarl/hj/value_function.hpp"

namespace hjarl::service {

// Status codes of replies (0 is success).
enum ReplyStatus : std::int32_t {
  kOk = 0,
  kBadRequest = 1,      // schema version or malformed request fields
  kUnknownName = 2,     // no value function of that name here
  kInvalidQuery = 3,    // wrong dimension, non-finite states, oversize batch, bad level
  kWrongVersion = 4,    // snapshot of values the service no longer holds (values_sha256 differs)
  kInternalError = 5,
};

struct ServiceOptions {
  std::size_t snapshot_chunk_bytes = 256 << 10;
};

class ValueFunctionService {
 public:
  ValueFunctionService(dds::Participant& participant, std::vector<hj::ValueFunction> value_functions,
                       ServiceOptions options = {});
  ~ValueFunctionService();  // stops
  ValueFunctionService(const ValueFunctionService&) = delete;
  ValueFunctionService& operator=(const ValueFunctionService&) = delete;

  std::vector<std::string> names() const;
  void stop();

  struct Counters {
    std::atomic<std::uint64_t> queries{0}, query_errors{0}, states{0}, snapshots{0}, chunks{0};
  };
  const Counters& counters() const { return counters_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Counters counters_;
};

// Every value function in `dir` (by sidecar), verified on load. Throws hj::ValueFunctionFileError.
std::vector<hj::ValueFunction> load_value_functions(const std::filesystem::path& dir);

}  // namespace hjarl::service
