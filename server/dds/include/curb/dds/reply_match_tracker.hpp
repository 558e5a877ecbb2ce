// Deferred replies of curbd's services: which requesters' reply readers a reply writer has
// matched, and the replies waiting for one that has not matched yet.
#pragma once

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/rtps/common/Guid.h>
#include <fastdds/rtps/common/InstanceHandle.h>

#include <chrono>
#include <cstddef>
#include <functional>
#include <list>
#include <map>
#include <mutex>
#include <set>
#include <vector>

#include "curb/msgs/service_mapping.hpp"

namespace curb::dds {

// Tracks which remote readers a reply writer has matched, so that a reply is written only once
// the requester's reply reader will receive it (as rmw_fastrtps does): the reader named by the
// request (msgs::ReplyAddress::names_reader()), or else any reader of the requester's participant.
// A reply whose reader is not matched yet is deferred, not waited for: it is written from the
// discovery thread when that reader matches, or dropped when its time runs out, so that no
// request thread ever blocks on a requester (one that never reads its replies stalls nobody).
class ReplyMatchTracker : public eprosima::fastdds::dds::DataWriterListener {
 public:
  /// What became of a reply.
  enum class Outcome { kSent, kDeferred, kRefused };
  /// Deferred replies kept at most (beyond, a reply to an unmatched reader is refused).
  static constexpr std::size_t kMaxDeferred = 256;

  /// Records the matched readers; a newly matched reader's deferred replies are sent (on the
  /// calling discovery thread).
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& status) override {
    const eprosima::fastrtps::rtps::GUID_t guid =
        eprosima::fastrtps::rtps::iHandle2GUID(status.last_subscription_handle);
    std::vector<std::function<void()>> ready;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (status.current_count_change > 0) {
        if (readers_.insert(guid).second) ++participants_[guid.guidPrefix];
        for (auto it = deferred_.begin(); it != deferred_.end();) {
          if (msgs::IsAddressedTo(it->address.related, guid)) {
            ready.push_back(std::move(it->send));
            it = deferred_.erase(it);
          } else {
            ++it;
          }
        }
      } else if (status.current_count_change < 0) {
        if (readers_.erase(guid) > 0) {
          auto it = participants_.find(guid.guidPrefix);
          if (it != participants_.end() && --it->second <= 0) participants_.erase(it);
        }
      }
    }
    for (auto& send : ready) send();
  }

  /// Runs `send` now when the reader the reply is addressed to is matched; otherwise keeps it
  /// until that reader matches or `until` passes (`defer` false: refuses it at once).
  Outcome SendOrDefer(const msgs::ReplyAddress& address, std::chrono::system_clock::time_point until, bool defer,
                      std::function<void()> send) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      const bool matched = address.names_reader()
                               ? readers_.count(address.related.writer_guid()) > 0
                               : participants_.count(address.related.writer_guid().guidPrefix) > 0;
      if (!matched) {
        if (!defer || deferred_.size() >= kMaxDeferred) return Outcome::kRefused;
        deferred_.push_back({address, until, std::move(send)});
        return Outcome::kDeferred;
      }
    }
    send();
    return Outcome::kSent;
  }

  /// Drops the deferred replies whose time has passed; returns how many.
  std::size_t Expire(std::chrono::system_clock::time_point now) {
    std::lock_guard<std::mutex> lock(mu_);
    const std::size_t before = deferred_.size();
    deferred_.remove_if([now](const Deferred& d) { return d.until <= now; });
    return before - deferred_.size();
  }

 private:
  struct Deferred {
    msgs::ReplyAddress address;
    std::chrono::system_clock::time_point until;
    std::function<void()> send;
  };
  std::mutex mu_;
  std::set<eprosima::fastrtps::rtps::GUID_t> readers_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, int> participants_;
  std::list<Deferred> deferred_;
};

}  // namespace curb::dds
