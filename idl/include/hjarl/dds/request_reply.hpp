#pragma once
// Request/reply over two topics, <service>/request and <service>/reply, correlated by sample identity: a
// reply is written with WriteParams::related_sample_identity = the request's identity, and a requester
// keeps only the replies to its own requests. One request may get several replies (snapshot chunks).
//
// A requester is used from one thread at a time (each worker thread has its own); the replier is polled by
// the service's threads. Replies are written only once the requester's reply reader is matched: a request
// can arrive before the service's reply writer has discovered that reader, and a volatile reply written
// then would never reach it.
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "hjarl/dds/endpoint.hpp"

namespace hjarl::dds {

template <class Request, class Reply>
class Requester {
 public:
  Requester(Participant& participant, const std::string& service)
      : service_(service),
        requests_(participant, service + "/request", TopicKind::request),
        replies_(participant, service + "/reply", TopicKind::reply,
                 [this](Reply& reply, const SampleInfo& info) { on_reply(reply, info); }) {}

  const std::string& service() const { return service_; }
  // Both directions matched with at least one replier.
  bool service_available() const { return requests_.matched() > 0 && replies_.matched() > 0; }
  bool wait_for_service(Clock::duration timeout) const {
    return wait_until([&] { return service_available(); }, timeout);
  }

  // The request's identity (what its replies refer to); nullopt when the writer stayed full (see qos.hpp).
  std::optional<SampleIdentity> send(const Request& request) {
    WriteParams params;
    if (!requests_.write(request, params)) return std::nullopt;
    return params.sample_identity();
  }

  // Waits up to `timeout` for the next reply to `request`; replies to other requests are dropped. False on timeout.
  bool receive(const SampleIdentity& request, Reply& reply, Clock::duration timeout) {
    return receive_any(std::span(&request, 1), reply, timeout) == 0;
  }

  // Waits for the next reply to any of `pending` (several requests in flight); its index, or -1 on timeout.
  int receive_any(std::span<const SampleIdentity> pending, Reply& reply, Clock::duration timeout) {
    std::unique_lock lock(mutex_);
    int found = -1;
    const auto ready = [&] {
      for (auto it = ready_.begin(); it != ready_.end(); ++it)
        for (std::size_t i = 0; i < pending.size(); ++i)
          if (it->first == pending[i]) {
            using std::swap;
            swap(reply, it->second);
            spare_.push_back(std::move(it->second));
            ready_.erase(it);
            found = static_cast<int>(i);
            return true;
          }
      return false;
    };
    arrived_.wait_for(lock, timeout, ready);
    return found;
  }

  // Forgets `request`: its replies that are here or still on their way are dropped.
  void forget(const SampleIdentity& request) {
    std::lock_guard lock(mutex_);
    forgotten_.push_back(request);
    if (forgotten_.size() > kMaxForgotten) forgotten_.pop_front();
    std::erase_if(ready_, [&](const auto& r) { return r.first == request; });
  }

  // Sends `request` and waits for a reply, sending it again after `resend_after` (then twice as long, and so
  // on) while none came: a request written while a restarted replier was still being discovered is lost
  // (volatile topics do not replay), and a retry reaches the new one. For idempotent requests only; a reply to
  // any of the copies is accepted. False when none arrived within `timeout`.
  bool call(const Request& request, Reply& reply, Clock::duration timeout,
            Clock::duration resend_after = Clock::duration::max()) {
    const auto deadline = Clock::now() + timeout;
    sent_.clear();
    bool answered = false;
    for (;;) {
      if (const auto id = send(request)) sent_.push_back(*id);
      const auto now = Clock::now();
      const auto attempt_end = deadline - now > resend_after ? now + resend_after : deadline;
      if (receive_any(sent_, reply, attempt_end - Clock::now()) >= 0) {
        answered = true;
        break;
      }
      if (Clock::now() >= deadline) break;
      if (resend_after < Clock::duration::max() / 2) resend_after *= 2;
    }
    for (const auto& id : sent_) forget(id);
    return answered;
  }

  const Writer<Request>& request_writer() const { return requests_; }
  const Reader<Reply>& reply_reader() const { return replies_; }

 private:
  // Every requester of a service sees every reply on the shared reply topic. Replies are taken as they
  // arrive, even while nobody waits: a reliable keep-all reader that is not drained fills up, and then its
  // writer (the service) stalls for every client. Only replies to this requester's requests are kept (a
  // reply can arrive before send() returns, so they are recognised by the request writer, not by a list
  // of identities), except those of requests it has given up on.
  void on_reply(Reply& reply, const SampleInfo& info) {
    if (info.related_sample_identity.writer_guid() != requests_.guid()) return;
    std::lock_guard lock(mutex_);
    if (std::find(forgotten_.begin(), forgotten_.end(), info.related_sample_identity) != forgotten_.end()) return;
    if (ready_.size() >= kMaxReady) {
      spdlog::warn("dds: {}: {} replies nobody asked for yet; dropping the oldest", service_, ready_.size());
      ready_.pop_front();
    }
    Reply slot;
    if (!spare_.empty()) {
      slot = std::move(spare_.back());
      spare_.pop_back();
    }
    using std::swap;
    swap(slot, reply);
    ready_.emplace_back(info.related_sample_identity, std::move(slot));
    arrived_.notify_all();
  }

  static constexpr std::size_t kMaxForgotten = 256;
  static constexpr std::size_t kMaxReady = 4096;

  std::string service_;
  Writer<Request> requests_;
  std::mutex mutex_;
  std::condition_variable arrived_;
  std::deque<SampleIdentity> forgotten_;            // requests whose late replies are dropped
  std::deque<std::pair<SampleIdentity, Reply>> ready_;  // replies not yet received
  std::vector<Reply> spare_;                         // reply objects to reuse (their buffers keep capacity)
  std::vector<SampleIdentity> sent_;
  Reader<Reply> replies_;  // last: its listener uses the members above and must go first
};

template <class Request, class Reply>
class Replier {
 public:
  Replier(Participant& participant, const std::string& service)
      : service_(service),
        requests_(participant, service + "/request", TopicKind::request),
        replies_(participant, service + "/reply", TopicKind::reply) {}

  const std::string& service() const { return service_; }

  // Next request and its identity; false on timeout (so a serving loop can check for shutdown).
  bool take_request(Request& request, SampleIdentity& identity, Clock::duration timeout) {
    SampleInfo info;
    if (!requests_.take(request, info, timeout)) return false;
    identity = info.sample_identity;
    return true;
  }

  // False when the reply could not be queued (the writer stayed full) or the requester's reader never matched.
  bool reply(const SampleIdentity& request, const Reply& reply_sample,
             Clock::duration match_timeout = std::chrono::seconds(2)) {
    if (!wait_for_requester(request.writer_guid().guidPrefix, match_timeout)) {
      spdlog::warn("dds: {}: the requester's reply reader never matched; reply dropped", service_);
      return false;
    }
    WriteParams params;
    params.related_sample_identity(request);
    return replies_.write(reply_sample, params);
  }

  const Reader<Request>& request_reader() const { return requests_; }
  const Writer<Reply>& reply_writer() const { return replies_; }

 private:
  bool wait_for_requester(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix, Clock::duration timeout) {
    return replies_.has_reader_of(prefix) ||
           wait_until([&] { return replies_.has_reader_of(prefix); }, timeout);
  }

  std::string service_;
  Reader<Request> requests_;
  Writer<Reply> replies_;
};

}  // namespace hjarl::dds
