#include "hjarl/service/value_function_service.hpp"

#include <algorithm>
#include <chrono>
#include <mutex>

#include <spdlog/spdlog.h>

#include "hjarl/common/sha256.hpp"
#include "hjarl/dds/endpoint.hpp"
#include "hjarl/dds/message_types.hpp"
#include "hjarl/dds/request_reply.hpp"
#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/service/wire.hpp"

namespace hjarl::service {

using namespace std::chrono_literals;

std::vector<hj::ValueFunction> load_value_functions(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir))
    throw hj::ValueFunctionFileError("value-function folder " + dir.string() + " does not exist");
  std::vector<std::filesystem::path> sidecars;
  for (const auto& f : std::filesystem::directory_iterator(dir))
    if (f.path().extension() == ".json" && !f.path().stem().string().starts_with(".")) sidecars.push_back(f.path());
  std::sort(sidecars.begin(), sidecars.end());
  std::vector<hj::ValueFunction> out;
  for (const auto& s : sidecars) out.push_back(hj::load_value_function(s));
  return out;
}

struct Served {
  hj::LocalValueFunction local;
  std::vector<float> values;  // the raw values a snapshot streams
  msg::ValueFunctionEntry entry;
};

struct ValueFunctionService::Impl {
  Impl(dds::Participant& p, std::vector<hj::ValueFunction> vfs, ServiceOptions o, Counters& c)
      : participant(p),
        options(o),
        counters(c),
        catalog_writer(p, dds::topics::kValueFunctionCatalog, dds::TopicKind::catalog),
        queries(p, dds::topics::kValueQueryService),
        snapshots(p, dds::topics::kSnapshotService) {
    msg::ValueFunctionCatalog catalog;
    catalog.schema_version(msg::SCHEMA_VERSION);
    catalog.sender_id(p.sender_id());
    catalog.revision(1);
    for (auto& vf : vfs) {
      if (served.count(vf.info.name))
        throw std::invalid_argument("two value functions are named " + vf.info.name);
      auto entry = catalog_entry(vf);
      catalog.entries().push_back(entry);
      auto s = std::make_unique<Served>(Served{hj::LocalValueFunction(vf), std::move(vf.values), std::move(entry)});
      served.emplace(s->entry.name(), std::move(s));
    }
    if (!catalog_writer.write(catalog)) throw dds::DdsError("could not publish the value-function catalog");
    query_thread = std::thread([this] { serve_queries(); });
    snapshot_thread = std::thread([this] { serve_snapshots(); });
  }

  void stop() {
    stopping = true;
    if (query_thread.joinable()) query_thread.join();
    if (snapshot_thread.joinable()) snapshot_thread.join();
  }

  void serve_queries() {
    msg::ValueQueryRequest request;
    msg::ValueQueryReply reply;
    dds::SampleIdentity id;
    hj::ValueQueryResult result;
    while (!stopping) {
      if (!queries.take_request(request, id, 100ms)) continue;
      answer(request, reply, result);
      ++counters.queries;
      if (reply.status() != kOk) {
        ++counters.query_errors;
        spdlog::warn("query from {} refused: {}", request.sender_id(), reply.error());
      }
      if (!queries.reply(id, reply)) spdlog::warn("reply to {} could not be delivered", request.sender_id());
    }
  }

  void answer(const msg::ValueQueryRequest& request, msg::ValueQueryReply& reply, hj::ValueQueryResult& result) {
    reply.schema_version(msg::SCHEMA_VERSION);
    reply.sender_id(participant.sender_id());
    reply.request_id(request.request_id());
    reply.status(kOk);
    reply.error().clear();
    reply.values().clear();
    reply.gradients().clear();
    reply.in_bounds().clear();
    reply.optimal_controls().clear();
    reply.worst_disturbances().clear();
    reply.state_dim(0);
    reply.control_dim(0);
    reply.disturbance_dim(0);
    auto refuse = [&](ReplyStatus status, const std::string& why) {
      reply.status(status);
      reply.error(why);
    };
    if (request.schema_version() != msg::SCHEMA_VERSION)
      return refuse(kBadRequest, "schema version " + std::to_string(request.schema_version()) + ", this service speaks " +
                                     std::to_string(msg::SCHEMA_VERSION));
    const auto it = served.find(request.name());
    if (it == served.end()) return refuse(kUnknownName, "no value function named '" + request.name() + "' here");
    hj::LocalValueFunction& vf = it->second->local;
    if (request.state_dim() != static_cast<std::uint32_t>(vf.state_dim()))
      return refuse(kInvalidQuery, request.name() + " has " + std::to_string(vf.state_dim()) +
                                       "-dimensional states, the request " + std::to_string(request.state_dim()));
    hj::ValueQueryOptions opt;
    opt.optimal_control = request.with_optimal_control();
    opt.worst_disturbance = request.with_worst_disturbance();
    if (request.has_level()) opt.level = request.level();
    try {
      vf.query(request.states(), opt, result);
    } catch (const hj::ValueQueryError& e) {
      return refuse(kInvalidQuery, request.name() + ": " + e.what());
    } catch (const std::exception& e) {
      return refuse(kInternalError, request.name() + ": " + e.what());
    }
    reply.state_dim(result.state_dim);
    reply.control_dim(result.control_dim);
    reply.disturbance_dim(result.disturbance_dim);
    reply.values().assign(result.values.begin(), result.values.end());
    reply.gradients().assign(result.gradients.begin(), result.gradients.end());
    reply.in_bounds().assign(result.in_bounds.begin(), result.in_bounds.end());
    reply.optimal_controls().assign(result.optimal_controls.begin(), result.optimal_controls.end());
    reply.worst_disturbances().assign(result.worst_disturbances.begin(), result.worst_disturbances.end());
    counters.states += result.count();
  }

  void serve_snapshots() {
    msg::SnapshotRequest request;
    dds::SampleIdentity id;
    while (!stopping) {
      if (!snapshots.take_request(request, id, 100ms)) continue;
      stream_snapshot(request, id);
    }
  }

  void stream_snapshot(const msg::SnapshotRequest& request, const dds::SampleIdentity& id) {
    msg::SnapshotChunk chunk;
    chunk.schema_version(msg::SCHEMA_VERSION);
    chunk.sender_id(participant.sender_id());
    chunk.request_id(request.request_id());
    chunk.name(request.name());
    auto refuse = [&](ReplyStatus status, const std::string& why) {
      chunk.status(status);
      chunk.error(why);
      spdlog::warn("snapshot for {} refused: {}", request.sender_id(), why);
      snapshots.reply(id, chunk);
    };
    if (request.schema_version() != msg::SCHEMA_VERSION)
      return refuse(kBadRequest, "schema version " + std::to_string(request.schema_version()) + ", this service speaks " +
                                     std::to_string(msg::SCHEMA_VERSION));
    const auto it = served.find(request.name());
    if (it == served.end()) return refuse(kUnknownName, "no value function named '" + request.name() + "' here");
    const Served& s = *it->second;
    if (!request.values_sha256().empty() && request.values_sha256() != s.entry.values_sha256())
      return refuse(kWrongVersion, request.name() + " is now version " + s.entry.values_sha256().substr(0, 12) +
                                       ", not " + request.values_sha256().substr(0, 12));
    const std::uint64_t bytes = s.values.size() * sizeof(float);
    const std::uint64_t chunk_bytes = options.snapshot_chunk_bytes;
    const std::uint64_t total = (bytes + chunk_bytes - 1) / chunk_bytes;
    const std::uint64_t first = request.first_chunk();
    const std::uint64_t last = request.chunk_count() == 0 ? total : std::min(total, first + request.chunk_count());
    if (first >= total && total > 0)
      return refuse(kBadRequest, "first chunk " + std::to_string(first) + " of " + request.name() + ", which has " +
                                     std::to_string(total));
    chunk.values_sha256(s.entry.values_sha256());
    chunk.chunk_total(total);
    chunk.status(kOk);
    const auto* raw = reinterpret_cast<const std::uint8_t*>(s.values.data());
    for (std::uint64_t k = first; k < last && !stopping; ++k) {
      const std::uint64_t offset = k * chunk_bytes;
      const std::uint64_t n = std::min(chunk_bytes, bytes - offset);
      chunk.chunk_index(k);
      chunk.offset(offset);
      chunk.data().assign(raw + offset, raw + offset + n);
      chunk.chunk_sha256(sha256_hex(raw + offset, n));
      if (!snapshots.reply(id, chunk)) {
        spdlog::warn("snapshot of {} for {} stopped at chunk {} of {}: the client is not reading", request.name(),
                     request.sender_id(), k, total);
        return;
      }
      ++counters.chunks;
    }
    ++counters.snapshots;
  }

  dds::Participant& participant;
  ServiceOptions options;
  Counters& counters;
  std::map<std::string, std::unique_ptr<Served>> served;
  dds::Writer<msg::ValueFunctionCatalog> catalog_writer;
  dds::Replier<msg::ValueQueryRequest, msg::ValueQueryReply> queries;
  dds::Replier<msg::SnapshotRequest, msg::SnapshotChunk> snapshots;
  std::atomic<bool> stopping{false};
  std::thread query_thread, snapshot_thread;
};

ValueFunctionService::ValueFunctionService(dds::Participant& participant, std::vector<hj::ValueFunction> vfs,
                                           ServiceOptions options)
    : impl_(std::make_unique<Impl>(participant, std::move(vfs), options, counters_)) {}

ValueFunctionService::~ValueFunctionService() { stop(); }

void ValueFunctionService::stop() { impl_->stop(); }

std::vector<std::string> ValueFunctionService::names() const {
  std::vector<std::string> out;
  for (const auto& [name, s] : impl_->served) out.push_back(name);
  return out;
}

}  // namespace hjarl::service
