#include "hjarl/service/value_function_client.hpp"

#include <algorithm>
#include <cstring>

#include <spdlog/spdlog.h>

#include "hjarl/common/sha256.hpp"
#include "hjarl/dds/endpoint.hpp"
#include "hjarl/dds/message_types.hpp"
#include "hjarl/dds/request_reply.hpp"
#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/service/value_function_service.hpp"
#include "hjarl/service/wire.hpp"

namespace hjarl::service {

namespace {

std::atomic<std::uint64_t> g_request_counter{0};

std::string seconds_text(std::chrono::milliseconds t) { return std::to_string(t.count() / 1000.0).substr(0, 4) + " s"; }

}  // namespace

AccessMode access_mode_from_string(const std::string& name) {
  if (name == "local") return AccessMode::local;
  if (name == "remote") return AccessMode::remote;
  if (name == "auto" || name == "automatic") return AccessMode::automatic;
  throw std::invalid_argument("value-function access mode '" + name + "': expected local, remote or auto");
}

struct RemoteValueFunction::Impl {
  Impl(dds::Participant& p, std::chrono::milliseconds t)
      : participant(p), timeout(t), requester(p, dds::topics::kValueQueryService) {}
  dds::Participant& participant;
  std::chrono::milliseconds timeout;
  dds::Requester<msg::ValueQueryRequest, msg::ValueQueryReply> requester;
  msg::ValueQueryRequest request;
  msg::ValueQueryReply reply;
};

RemoteValueFunction::RemoteValueFunction(dds::Participant& participant, const msg::ValueFunctionEntry& entry,
                                         std::chrono::milliseconds timeout)
    : impl_(std::make_unique<Impl>(participant, timeout)), info_(info_of(entry)), grid_(grid_of(entry)) {
  impl_->request.schema_version(msg::SCHEMA_VERSION);
  impl_->request.sender_id(participant.sender_id());
  impl_->request.name(entry.name());
  impl_->request.state_dim(static_cast<std::uint32_t>(grid_.ndim()));
}

RemoteValueFunction::~RemoteValueFunction() = default;

void RemoteValueFunction::query(std::span<const double> states, const hj::ValueQueryOptions& options,
                                hj::ValueQueryResult& out) {
  // Checked here too, so a bad batch costs no round trip and reads the same as in the local mode.
  hj::check_query(states, grid_.ndim(), options, hj::system_has_levels(info_.system));
  auto& req = impl_->request;
  req.request_id(++g_request_counter);
  req.states().assign(states.begin(), states.end());
  req.with_optimal_control(options.optimal_control);
  req.with_worst_disturbance(options.worst_disturbance);
  req.has_level(options.level.has_value());
  req.level(options.level.value_or(0.0));
  auto& requester = impl_->requester;
  if (!requester.service_available() && !requester.wait_for_service(impl_->timeout))
    throw hj::ValueQueryError("no value-function service answers on domain " +
                              std::to_string(impl_->participant.domain_id()) + " (waited " +
                              seconds_text(impl_->timeout) + ")");
  auto& rep = impl_->reply;
  // Queries are idempotent: resending covers a request lost to a service that restarted under us.
  if (!requester.call(req, rep, impl_->timeout, impl_->timeout / 4))
    throw hj::ValueQueryError("no reply from the value-function service for " + info_.name + " within " +
                              seconds_text(impl_->timeout));
  if (rep.status() != kOk) throw hj::ValueQueryError("value-function service: " + rep.error());
  const auto count = static_cast<std::int64_t>(states.size() / grid_.ndim());
  if (rep.values().size() != static_cast<std::size_t>(count) ||
      rep.gradients().size() != static_cast<std::size_t>(count * grid_.ndim()) ||
      rep.in_bounds().size() != static_cast<std::size_t>(count))
    throw hj::ValueQueryError("value-function service sent a malformed reply for " + info_.name);
  out.state_dim = grid_.ndim();
  out.control_dim = static_cast<int>(rep.control_dim());
  out.disturbance_dim = static_cast<int>(rep.disturbance_dim());
  out.values.assign(rep.values().begin(), rep.values().end());
  out.gradients.assign(rep.gradients().begin(), rep.gradients().end());
  out.in_bounds.assign(rep.in_bounds().begin(), rep.in_bounds().end());
  out.optimal_controls.assign(rep.optimal_controls().begin(), rep.optimal_controls().end());
  out.worst_disturbances.assign(rep.worst_disturbances().begin(), rep.worst_disturbances().end());
}

hj::ValueFunction download_snapshot(dds::Participant& participant, const msg::ValueFunctionEntry& entry,
                                    std::chrono::milliseconds timeout, int max_restarts,
                                    const std::function<void(const SnapshotProgress&)>& progress,
                                    SnapshotProgress* stats) {
  hj::ValueFunction vf;
  vf.grid = grid_of(entry);
  vf.info = info_of(entry);
  const std::uint64_t bytes = static_cast<std::uint64_t>(vf.grid.size()) * sizeof(float);
  if (bytes != entry.value_bytes())
    throw hj::ValueQueryError("catalog entry " + entry.name() + " says " + std::to_string(entry.value_bytes()) +
                              " bytes, its grid holds " + std::to_string(bytes));
  vf.values.resize(vf.grid.size());
  auto* raw = reinterpret_cast<std::uint8_t*>(vf.values.data());

  dds::Requester<msg::SnapshotRequest, msg::SnapshotChunk> requester(participant, dds::topics::kSnapshotService);
  if (!requester.wait_for_service(timeout))
    throw hj::ValueQueryError("no value-function service answers snapshot requests on domain " +
                              std::to_string(participant.domain_id()));
  SnapshotProgress p;
  std::vector<bool> have;
  std::uint64_t next_missing = 0;
  msg::SnapshotRequest request;
  request.schema_version(msg::SCHEMA_VERSION);
  request.sender_id(participant.sender_id());
  request.name(entry.name());
  request.values_sha256(entry.values_sha256());
  msg::SnapshotChunk chunk;
  for (;;) {
    request.request_id(++g_request_counter);
    request.first_chunk(next_missing);
    request.chunk_count(0);
    const auto id = requester.send(request);
    if (!id) throw hj::ValueQueryError("snapshot request for " + entry.name() + " could not be sent");
    bool stalled = false;
    while (!stalled) {
      if (!requester.receive(*id, chunk, timeout)) {
        stalled = true;
        break;
      }
      if (chunk.status() != kOk) throw hj::ValueQueryError("value-function service: " + chunk.error());
      if (chunk.values_sha256() != entry.values_sha256())
        throw hj::ValueQueryError("snapshot of " + entry.name() + " changed version during the download");
      if (have.empty()) {
        have.assign(chunk.chunk_total(), false);
        p.chunk_total = chunk.chunk_total();
      }
      const std::uint64_t k = chunk.chunk_index();
      if (chunk.chunk_total() != have.size() || k >= have.size() || chunk.offset() + chunk.data().size() > bytes)
        throw hj::ValueQueryError("snapshot of " + entry.name() + ": malformed chunk " + std::to_string(k));
      if (sha256_hex(chunk.data().data(), chunk.data().size()) != chunk.chunk_sha256()) {
        spdlog::warn("snapshot of {}: chunk {} failed its checksum; asking again", entry.name(), k);
        stalled = true;
        break;
      }
      if (!have[k]) {
        std::memcpy(raw + chunk.offset(), chunk.data().data(), chunk.data().size());
        have[k] = true;
        ++p.chunks_received;
        p.bytes += chunk.data().size();
        if (progress) progress(p);
      }
      while (next_missing < have.size() && have[next_missing]) ++next_missing;
      if (next_missing == have.size()) break;
    }
    requester.forget(*id);
    if (!have.empty() && next_missing == have.size()) break;
    if (++p.restarts > max_restarts)
      throw hj::ValueQueryError("snapshot of " + entry.name() + " stalled at chunk " + std::to_string(next_missing) +
                                " of " + std::to_string(have.size()) + " after " + std::to_string(max_restarts) +
                                " retries");
    spdlog::info("snapshot of {}: resuming from chunk {}", entry.name(), next_missing);
  }
  if (sha256_hex(vf.values.data(), bytes) != entry.values_sha256())
    throw hj::ValueQueryError("snapshot of " + entry.name() + " does not match the catalog's values_sha256");
  if (stats) *stats = p;
  return vf;
}

struct ValueFunctionClient::Impl {
  dds::Participant* participant;
  ClientOptions options;
  std::unique_ptr<dds::Reader<msg::ValueFunctionCatalog>> catalog_reader;
  std::optional<msg::ValueFunctionCatalog> latest;
};

ValueFunctionClient::ValueFunctionClient(dds::Participant* participant, ClientOptions options)
    : impl_(std::make_unique<Impl>(Impl{participant, std::move(options), nullptr, std::nullopt})) {
  if (!participant && impl_->options.mode != AccessMode::local)
    throw std::invalid_argument("value-function client: remote and auto modes need a DDS participant");
  if (participant)
    impl_->catalog_reader = std::make_unique<dds::Reader<msg::ValueFunctionCatalog>>(
        *participant, dds::topics::kValueFunctionCatalog, dds::TopicKind::catalog);
}

ValueFunctionClient::~ValueFunctionClient() = default;

std::vector<msg::ValueFunctionEntry> ValueFunctionClient::catalog() {
  if (!impl_->catalog_reader) throw hj::ValueQueryError("no DDS participant: the local mode has no catalog");
  msg::ValueFunctionCatalog c;
  // Take whatever is newer (a restarted service publishes again); wait only when nothing has been seen.
  while (impl_->catalog_reader->take(c, std::chrono::milliseconds(0))) impl_->latest = c;
  if (!impl_->latest) {
    if (!impl_->catalog_reader->take(c, impl_->options.timeout))
      throw hj::ValueQueryError("no value-function catalog on domain " + std::to_string(impl_->participant->domain_id()) +
                                " within " + seconds_text(impl_->options.timeout) + " (is hjarl-solver serve running?)");
    impl_->latest = c;
  }
  if (impl_->latest->schema_version() != msg::SCHEMA_VERSION)
    throw hj::ValueQueryError("the service's catalog has schema version " +
                              std::to_string(impl_->latest->schema_version()) + ", this client speaks " +
                              std::to_string(msg::SCHEMA_VERSION));
  return impl_->latest->entries();
}

std::unique_ptr<hj::ValueFunctionSource> ValueFunctionClient::open(const std::string& name) {
  const auto& o = impl_->options;
  if (o.mode == AccessMode::local) {
    last_choice_ = "local";
    return std::make_unique<hj::LocalValueFunction>(hj::load_value_function(o.local_dir / name));
  }
  const auto entries = catalog();
  const auto it = std::find_if(entries.begin(), entries.end(), [&](const auto& e) { return e.name() == name; });
  if (it == entries.end()) {
    std::string known;
    for (const auto& e : entries) known += (known.empty() ? "" : ", ") + e.name();
    throw hj::ValueQueryError("the value-function service has no '" + name + "' (it serves: " + known + ")");
  }
  const std::uint64_t table_bytes = it->value_bytes() * (it->axes().size() + 1);
  if (o.mode == AccessMode::automatic && table_bytes <= o.snapshot_limit_bytes) {
    last_choice_ = "snapshot";
    return std::make_unique<hj::LocalValueFunction>(download_snapshot(*impl_->participant, *it, o.timeout));
  }
  last_choice_ = "remote";
  return std::make_unique<RemoteValueFunction>(*impl_->participant, *it, o.timeout);
}

}  // namespace hjarl::service
