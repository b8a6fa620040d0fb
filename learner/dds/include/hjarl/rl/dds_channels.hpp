#pragma once
// The training channels (channels.hpp) over DDS, for a learner, workers and monitors in separate processes
// or on separate machines. The same semantics as the in-process channels:
//   weights     hjarl/weights/<role>: reliable, transient-local, keep-last 1 (a worker that joins late gets
//               the latest version at once); one topic per role, so roles never displace each other;
//   experience  hjarl/experience: reliable, keep-all with resource limits (send() blocks while the learner's
//               queue is full, then fails: the batch is not sent);
//   stats       hjarl/learner/stats: reliable, transient-local, keep-last 1 (a monitor started late sees the
//               latest update at once).
// Messages of another run (run_id) or schema version are dropped and counted. One difference from the
// in-process weights: a learner restarted with --resume (another sender) republishes an older version, and
// the subscriber hands it out as newer, so workers that outlived the old learner follow the new one.
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "hjarl/dds/participant.hpp"
#include "hjarl/rl/channels.hpp"

namespace hjarl::rl {

std::string weights_topic(std::string_view role);  // "hjarl/weights/<role>"

class DdsWeightsPublisher final : public WeightsPublisher {
 public:
  explicit DdsWeightsPublisher(dds::Participant& participant);
  ~DdsWeightsPublisher() override;
  void publish(const PolicyWeightsMessage& weights) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class DdsWeightsSubscriber final : public WeightsSubscriber {
 public:
  // run_id empty: accept weights of any run.
  DdsWeightsSubscriber(dds::Participant& participant, std::string run_id);
  ~DdsWeightsSubscriber() override;
  bool wait_newer(std::string_view role, std::int64_t after_version, std::chrono::milliseconds timeout,
                  PolicyWeightsMessage& out) override;
  std::uint64_t dropped() const;  // of another run or schema version

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class DdsExperienceSink final : public ExperienceSink {
 public:
  explicit DdsExperienceSink(dds::Participant& participant);
  ~DdsExperienceSink() override;
  bool send(ExperienceBatchData&& batch, std::chrono::milliseconds timeout) override;
  // Learners matched (a worker waits for one before it starts sending).
  int learners() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class DdsExperienceSource final : public ExperienceSource {
 public:
  DdsExperienceSource(dds::Participant& participant, std::string run_id);
  ~DdsExperienceSource() override;
  std::optional<ExperienceBatchData> receive(std::chrono::milliseconds timeout) override;
  std::uint64_t dropped() const;
  int workers() const;  // writers matched

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class DdsStatsSink final : public StatsSink {
 public:
  explicit DdsStatsSink(dds::Participant& participant);
  ~DdsStatsSink() override;
  void publish(const LearnerStatsData& stats) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// What hjarl-monitor reads.
class DdsStatsSource {
 public:
  explicit DdsStatsSource(dds::Participant& participant);
  ~DdsStatsSource();
  // The next stats sample (of any run), waiting up to `timeout`.
  std::optional<LearnerStatsData> receive(std::chrono::milliseconds timeout);
  int learners() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hjarl::rl
