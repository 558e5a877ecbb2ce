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
#include <vector>

namespace curb::dds {

// Tracks which remote readers (by participant GUID prefix) a reply writer has matched, so that a
// reply is written only once the requester's reply reader will receive it (as rmw_fastrtps does).
// A reply whose reader is not matched yet is deferred, not waited for: it is written from the
// discovery thread when that reader matches, or dropped when its time runs out, so that no
// request thread ever blocks on a requester (one that never reads its replies stalls nobody).
class ReplyMatchTracker : public eprosima::fastdds::dds::DataWriterListener {
 public:
  /// What became of a reply.
  enum class Outcome { kSent, kDeferred, kRefused };
  /// Deferred replies kept at most (beyond, a reply to an unmatched reader is refused).
  static constexpr std::size_t kMaxDeferred = 256;

  /// Counts the matched readers per participant; a newly matched participant's deferred replies
  /// are sent (on the calling discovery thread).
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& status) override {
    const eprosima::fastrtps::rtps::GUID_t guid =
        eprosima::fastrtps::rtps::iHandle2GUID(status.last_subscription_handle);
    std::vector<std::function<void()>> ready;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (status.current_count_change > 0) {
        ++matched_[guid.guidPrefix];
        for (auto it = deferred_.begin(); it != deferred_.end();) {
          if (it->prefix == guid.guidPrefix) {
            ready.push_back(std::move(it->send));
            it = deferred_.erase(it);
          } else {
            ++it;
          }
        }
      } else if (status.current_count_change < 0) {
        auto it = matched_.find(guid.guidPrefix);
        if (it != matched_.end() && --it->second <= 0) matched_.erase(it);
      }
    }
    for (auto& send : ready) send();
  }

  /// Runs `send` now when a reader of the participant `prefix` is matched; otherwise keeps it
  /// until one matches or `until` passes (`defer` false: refuses it at once).
  Outcome SendOrDefer(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix,
                      std::chrono::system_clock::time_point until, bool defer,
                      std::function<void()> send) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (matched_.count(prefix) == 0) {
        if (!defer || deferred_.size() >= kMaxDeferred) return Outcome::kRefused;
        deferred_.push_back({prefix, until, std::move(send)});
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
    eprosima::fastrtps::rtps::GuidPrefix_t prefix;
    std::chrono::system_clock::time_point until;
    std::function<void()> send;
  };
  std::mutex mu_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, int> matched_;
  std::list<Deferred> deferred_;
};

}  // namespace curb::dds
