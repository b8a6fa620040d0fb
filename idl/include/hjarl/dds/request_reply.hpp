#pragma once
// Request/reply over two topics, <service>/request and <service>/reply, correlated by sample identity: a
// reply is written with WriteParams::related_sample_identity = the request's identity, and a requester
// keeps only the replies to its own requests. One request may get several replies (snapshot chunks).
//
// A requester is used from one thread at a time (each worker thread has its own); the replier is polled by
// the service's threads. Replies are written only once the requester's reply reader is matched: a request
// can arrive before the service's reply writer has discovered that reader, and a volatile reply written
// then would never reach it.
#include <chrono>
#include <optional>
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
        replies_(participant, service + "/reply", TopicKind::reply) {}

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
    const auto deadline = Clock::now() + timeout;
    SampleInfo info;
    for (;;) {
      const auto left = deadline - Clock::now();
      if (left <= Clock::duration::zero() || !replies_.take(reply, info, left)) return false;
      if (info.related_sample_identity == request) return true;
    }
  }

  // Sends `request` and waits for a reply, sending it again after `resend_after` (then twice as long, and so
  // on) while none came: a request written while a restarted replier was still being discovered is lost
  // (volatile topics do not replay), and a retry reaches the new one. For idempotent requests only; a reply to
  // any of the copies is accepted. False when none arrived within `timeout`.
  bool call(const Request& request, Reply& reply, Clock::duration timeout,
            Clock::duration resend_after = Clock::duration::max()) {
    const auto deadline = Clock::now() + timeout;
    sent_.clear();
    SampleInfo info;
    for (;;) {
      if (const auto id = send(request)) sent_.push_back(*id);
      const auto now = Clock::now();
      const auto attempt_end = deadline - now > resend_after ? now + resend_after : deadline;
      for (;;) {
        const auto left = attempt_end - Clock::now();
        if (left <= Clock::duration::zero() || !replies_.take(reply, info, left)) break;
        for (const auto& id : sent_)
          if (info.related_sample_identity == id) return true;
      }
      if (Clock::now() >= deadline) return false;
      if (resend_after < Clock::duration::max() / 2) resend_after *= 2;
    }
  }

  const Writer<Request>& request_writer() const { return requests_; }
  const Reader<Reply>& reply_reader() const { return replies_; }

 private:
  std::string service_;
  Writer<Request> requests_;
  Reader<Reply> replies_;
  std::vector<SampleIdentity> sent_;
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
