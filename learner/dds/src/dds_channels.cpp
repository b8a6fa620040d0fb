#include "hjarl/rl/dds_channels.hpp"

#include <spdlog/spdlog.h>

#include "hjarl/dds/endpoint.hpp"
#include "hjarl/dds/message_types.hpp"

namespace hjarl::rl {

namespace {

static_assert(kChannelSchemaVersion == msg::SCHEMA_VERSION, "the channel structs mirror the wire types' version");

template <class Wire>
std::vector<Wire> named_to_wire(const std::vector<NamedValue>& values) {
  std::vector<Wire> out(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    out[i].name(values[i].name);
    out[i].value(values[i].value);
  }
  return out;
}

template <class Wire>
std::vector<NamedValue> named_from_wire(const std::vector<Wire>& values) {
  std::vector<NamedValue> out(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) out[i] = {values[i].name(), values[i].value()};
  return out;
}

void to_wire(const PolicyWeightsMessage& in, msg::PolicyWeights& out) {
  out.schema_version(in.schema_version);
  out.sender_id(in.sender_id);
  out.run_id(in.run_id);
  out.policy_version(in.policy_version);
  out.role(in.role);
  out.parameters(in.parameters);
  out.observation_normalizer(in.observation_normalizer);
}

void from_wire(const msg::PolicyWeights& in, PolicyWeightsMessage& out) {
  out.schema_version = in.schema_version();
  out.sender_id = in.sender_id();
  out.run_id = in.run_id();
  out.policy_version = in.policy_version();
  out.role = in.role();
  out.parameters.assign(in.parameters().begin(), in.parameters().end());
  out.observation_normalizer.assign(in.observation_normalizer().begin(), in.observation_normalizer().end());
}

void to_wire(ExperienceBatchData&& in, msg::ExperienceBatch& out) {
  out.schema_version(in.schema_version);
  out.sender_id(std::move(in.sender_id));
  out.run_id(std::move(in.run_id));
  out.policy_version(in.policy_version);
  out.batch_sequence(in.batch_sequence);
  out.env_count(in.env_count);
  out.steps(in.steps);
  out.observation_dim(in.observation_dim);
  out.action_dim(in.action_dim);
  out.observations(std::move(in.observations));
  out.actions(std::move(in.actions));
  out.log_probs(std::move(in.log_probs));
  out.rewards(std::move(in.rewards));
  out.values(std::move(in.values));
  out.terminated(std::move(in.terminated));
  out.truncated(std::move(in.truncated));
  out.bootstrap_observations(std::move(in.bootstrap_observations));
  out.last_observations(std::move(in.last_observations));
  out.adversary_index(in.adversary_index);
  out.adversary_actions(std::move(in.adversary_actions));
  out.adversary_log_probs(std::move(in.adversary_log_probs));
  out.adversary_indices(std::move(in.adversary_indices));
  out.episodes().resize(in.episodes.size());
  for (std::size_t i = 0; i < in.episodes.size(); ++i) {
    auto& e = out.episodes()[i];
    e.episode_return(in.episodes[i].episode_return);
    e.length(in.episodes[i].length);
    e.outcome(std::move(in.episodes[i].outcome));
    e.disturbance_level(in.episodes[i].disturbance_level);
    e.adversary_index(in.episodes[i].adversary_index);
  }
}

ExperienceBatchData from_wire(msg::ExperienceBatch&& in) {
  ExperienceBatchData out;
  out.schema_version = in.schema_version();
  out.sender_id = std::move(in.sender_id());
  out.run_id = std::move(in.run_id());
  out.policy_version = in.policy_version();
  out.batch_sequence = in.batch_sequence();
  out.env_count = in.env_count();
  out.steps = in.steps();
  out.observation_dim = in.observation_dim();
  out.action_dim = in.action_dim();
  out.observations = std::move(in.observations());
  out.actions = std::move(in.actions());
  out.log_probs = std::move(in.log_probs());
  out.rewards = std::move(in.rewards());
  out.values = std::move(in.values());
  out.terminated = std::move(in.terminated());
  out.truncated = std::move(in.truncated());
  out.bootstrap_observations = std::move(in.bootstrap_observations());
  out.last_observations = std::move(in.last_observations());
  out.adversary_index = in.adversary_index();
  out.adversary_actions = std::move(in.adversary_actions());
  out.adversary_log_probs = std::move(in.adversary_log_probs());
  out.adversary_indices = std::move(in.adversary_indices());
  for (auto& e : in.episodes())
    out.episodes.push_back({e.episode_return(), e.length(), std::move(e.outcome()), e.disturbance_level(),
                            e.adversary_index()});
  return out;
}

void to_wire(const LearnerStatsData& in, msg::LearnerStats& out) {
  out.schema_version(in.schema_version);
  out.sender_id(in.sender_id);
  out.run_id(in.run_id);
  out.algorithm(in.algorithm);
  out.update(in.update);
  out.policy_version(in.policy_version);
  out.total_steps(in.total_steps);
  out.target_steps(in.target_steps);
  out.steps_per_second(in.steps_per_second);
  out.elapsed_seconds(in.elapsed_seconds);
  out.episode_return_mean(in.episode_return_mean);
  out.episode_length_mean(in.episode_length_mean);
  out.episodes(in.episodes);
  out.outcome_rates(named_to_wire<msg::NamedValue>(in.outcome_rates));
  out.losses(named_to_wire<msg::NamedValue>(in.losses));
  out.level_edges(in.level_edges);
  out.level_counts().assign(in.level_counts.begin(), in.level_counts.end());
  out.policy_lag_mean(in.policy_lag_mean);
  out.stale_steps_dropped(in.stale_steps_dropped);
  out.workers_alive(in.workers_alive);
  out.timings(named_to_wire<msg::NamedValue>(in.timings));
}

LearnerStatsData from_wire(const msg::LearnerStats& in) {
  LearnerStatsData out;
  out.schema_version = in.schema_version();
  out.sender_id = in.sender_id();
  out.run_id = in.run_id();
  out.algorithm = in.algorithm();
  out.update = in.update();
  out.policy_version = in.policy_version();
  out.total_steps = in.total_steps();
  out.target_steps = in.target_steps();
  out.steps_per_second = in.steps_per_second();
  out.elapsed_seconds = in.elapsed_seconds();
  out.episode_return_mean = in.episode_return_mean();
  out.episode_length_mean = in.episode_length_mean();
  out.episodes = in.episodes();
  out.outcome_rates = named_from_wire(in.outcome_rates());
  out.losses = named_from_wire(in.losses());
  out.level_edges = in.level_edges();
  out.level_counts.assign(in.level_counts().begin(), in.level_counts().end());
  out.policy_lag_mean = in.policy_lag_mean();
  out.stale_steps_dropped = in.stale_steps_dropped();
  out.workers_alive = in.workers_alive();
  out.timings = named_from_wire(in.timings());
  return out;
}

std::chrono::steady_clock::duration to_clock(std::chrono::milliseconds t) {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(t);
}

}  // namespace

std::string weights_topic(std::string_view role) { return std::string(dds::topics::kWeights) + "/" + std::string(role); }

// ---- weights ----

struct DdsWeightsPublisher::Impl {
  explicit Impl(dds::Participant& p) : participant(p) {}
  dds::Participant& participant;
  std::mutex mutex;
  std::map<std::string, std::unique_ptr<dds::Writer<msg::PolicyWeights>>, std::less<>> writers;
  msg::PolicyWeights wire;
};

DdsWeightsPublisher::DdsWeightsPublisher(dds::Participant& participant)
    : impl_(std::make_unique<Impl>(participant)) {}
DdsWeightsPublisher::~DdsWeightsPublisher() = default;

void DdsWeightsPublisher::publish(const PolicyWeightsMessage& weights) {
  std::lock_guard lock(impl_->mutex);
  auto& writer = impl_->writers[weights.role];
  if (!writer)
    writer = std::make_unique<dds::Writer<msg::PolicyWeights>>(impl_->participant, weights_topic(weights.role),
                                                                dds::TopicKind::weights);
  to_wire(weights, impl_->wire);
  if (!writer->write(impl_->wire))
    spdlog::warn("weights {} v{} could not be published (a reader is not keeping up)", weights.role,
                 weights.policy_version);
}

struct DdsWeightsSubscriber::Impl {
  Impl(dds::Participant& p, std::string run) : participant(p), run_id(std::move(run)) {}
  dds::Participant& participant;
  std::string run_id;
  std::mutex mutex;
  std::map<std::string, std::unique_ptr<dds::Reader<msg::PolicyWeights>>, std::less<>> readers;
  std::map<std::string, PolicyWeightsMessage, std::less<>> latest;  // newest seen per role
  std::map<std::string, std::string, std::less<>> delivered_sender;  // learner of the weights last handed out
  msg::PolicyWeights wire;
  std::atomic<std::uint64_t> dropped{0};

  dds::Reader<msg::PolicyWeights>& reader(std::string_view role) {
    auto it = readers.find(role);
    if (it == readers.end())
      it = readers.emplace(std::string(role), std::make_unique<dds::Reader<msg::PolicyWeights>>(
                                                  participant, weights_topic(role), dds::TopicKind::weights))
               .first;
    return *it->second;
  }
};

DdsWeightsSubscriber::DdsWeightsSubscriber(dds::Participant& participant, std::string run_id)
    : impl_(std::make_unique<Impl>(participant, std::move(run_id))) {}
DdsWeightsSubscriber::~DdsWeightsSubscriber() = default;
std::uint64_t DdsWeightsSubscriber::dropped() const { return impl_->dropped; }

bool DdsWeightsSubscriber::wait_newer(std::string_view role, std::int64_t after_version,
                                      std::chrono::milliseconds timeout, PolicyWeightsMessage& out) {
  std::lock_guard lock(impl_->mutex);
  auto& reader = impl_->reader(role);
  const auto deadline = dds::Clock::now() + to_clock(timeout);
  // A learner that restarts from a checkpoint publishes an older version than the workers last saw: weights
  // from another learner (sender) than the one delivered last count as newer, so the workers follow it.
  auto newer = [&] {
    const auto it = impl_->latest.find(role);
    if (it == impl_->latest.end()) return false;
    const auto delivered = impl_->delivered_sender.find(role);
    const bool new_learner = delivered != impl_->delivered_sender.end() && delivered->second != it->second.sender_id;
    return new_learner || static_cast<std::int64_t>(it->second.policy_version) > after_version;
  };
  // Keeps the newest acceptable version of what was taken.
  auto absorb = [&] {
    if (impl_->wire.schema_version() != msg::SCHEMA_VERSION ||
        (!impl_->run_id.empty() && impl_->wire.run_id() != impl_->run_id)) {
      ++impl_->dropped;
      return;
    }
    auto& slot = impl_->latest[std::string(role)];
    if (slot.parameters.empty() || impl_->wire.sender_id() != slot.sender_id ||
        impl_->wire.policy_version() >= slot.policy_version)
      from_wire(impl_->wire, slot);
  };
  for (;;) {
    while (reader.take(impl_->wire, dds::Clock::duration::zero())) absorb();
    if (newer()) {
      const auto& w = impl_->latest.find(role)->second;
      out.schema_version = w.schema_version;
      out.sender_id = w.sender_id;
      out.run_id = w.run_id;
      out.policy_version = w.policy_version;
      out.role = w.role;
      out.parameters.assign(w.parameters.begin(), w.parameters.end());
      out.observation_normalizer.assign(w.observation_normalizer.begin(), w.observation_normalizer.end());
      impl_->delivered_sender[std::string(role)] = w.sender_id;
      return true;
    }
    const auto left = deadline - dds::Clock::now();
    if (left <= dds::Clock::duration::zero() || !reader.take(impl_->wire, left)) return false;
    absorb();
  }
}

// ---- experience ----

struct DdsExperienceSink::Impl {
  explicit Impl(dds::Participant& p) : writer(p, dds::topics::kExperience, dds::TopicKind::experience) {}
  dds::Writer<msg::ExperienceBatch> writer;
  msg::ExperienceBatch wire;
  std::mutex mutex;
};

DdsExperienceSink::DdsExperienceSink(dds::Participant& participant)
    : impl_(std::make_unique<Impl>(participant)) {}
DdsExperienceSink::~DdsExperienceSink() = default;
int DdsExperienceSink::learners() const { return impl_->writer.matched(); }

bool DdsExperienceSink::send(ExperienceBatchData&& batch, std::chrono::milliseconds timeout) {
  std::lock_guard lock(impl_->mutex);
  to_wire(std::move(batch), impl_->wire);
  dds::WriteParams params;
  return impl_->writer.write_within(impl_->wire, params, to_clock(timeout));
}

struct DdsExperienceSource::Impl {
  Impl(dds::Participant& p, std::string run)
      : reader(p, dds::topics::kExperience, dds::TopicKind::experience), run_id(std::move(run)) {}
  dds::Reader<msg::ExperienceBatch> reader;
  std::string run_id;
  std::atomic<std::uint64_t> dropped{0};
};

DdsExperienceSource::DdsExperienceSource(dds::Participant& participant, std::string run_id)
    : impl_(std::make_unique<Impl>(participant, std::move(run_id))) {}
DdsExperienceSource::~DdsExperienceSource() = default;
std::uint64_t DdsExperienceSource::dropped() const { return impl_->dropped; }
int DdsExperienceSource::workers() const { return impl_->reader.matched(); }

std::optional<ExperienceBatchData> DdsExperienceSource::receive(std::chrono::milliseconds timeout) {
  const auto deadline = dds::Clock::now() + to_clock(timeout);
  msg::ExperienceBatch wire;
  for (;;) {
    const auto left = deadline - dds::Clock::now();
    if (left <= dds::Clock::duration::zero() || !impl_->reader.take(wire, left)) return std::nullopt;
    if (wire.schema_version() != msg::SCHEMA_VERSION || (!impl_->run_id.empty() && wire.run_id() != impl_->run_id)) {
      ++impl_->dropped;
      continue;
    }
    return from_wire(std::move(wire));
  }
}

// ---- stats ----

struct DdsStatsSink::Impl {
  explicit Impl(dds::Participant& p) : writer(p, dds::topics::kLearnerStats, dds::TopicKind::status) {}
  dds::Writer<msg::LearnerStats> writer;
  msg::LearnerStats wire;
};

DdsStatsSink::DdsStatsSink(dds::Participant& participant)
    : impl_(std::make_unique<Impl>(participant)) {}
DdsStatsSink::~DdsStatsSink() = default;

void DdsStatsSink::publish(const LearnerStatsData& stats) {
  to_wire(stats, impl_->wire);
  impl_->writer.write(impl_->wire);
}

struct DdsStatsSource::Impl {
  explicit Impl(dds::Participant& p) : reader(p, dds::topics::kLearnerStats, dds::TopicKind::status) {}
  dds::Reader<msg::LearnerStats> reader;
};

DdsStatsSource::DdsStatsSource(dds::Participant& participant)
    : impl_(std::make_unique<Impl>(participant)) {}
DdsStatsSource::~DdsStatsSource() = default;
int DdsStatsSource::learners() const { return impl_->reader.matched(); }

std::optional<LearnerStatsData> DdsStatsSource::receive(std::chrono::milliseconds timeout) {
  msg::LearnerStats wire;
  if (!impl_->reader.take(wire, to_clock(timeout))) return std::nullopt;
  return from_wire(wire);
}

}  // namespace hjarl::rl
