// The request-reply plumbing shared by curbd (server/dds) and the client library
// (client/client): the service types, a reader listener forwarding to functions, GUIDs as text,
// and the handshake request. Private to those two: no public header of the SDK includes it.
#pragma once

#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/rtps/common/Guid.h>
#include <fastdds/rtps/common/InstanceHandle.h>

#include <functional>
#include <string>

#include "curb/msgs/convert.hpp"
#include "curb_msgs/srv/CheckTrajectories.h"
#include "curb_msgs/srv/GetDrivableArea.h"

namespace curb::msgs {

using CheckRequest = curb_msgs::srv::dds_::CheckTrajectories_Request_;
using CheckResponse = curb_msgs::srv::dds_::CheckTrajectories_Response_;
using AreaRequest = curb_msgs::srv::dds_::GetDrivableArea_Request_;
using AreaResponse = curb_msgs::srv::dds_::GetDrivableArea_Response_;

/// The deadline that marks a request as a handshake (see the .srv files): 0 s 1 ns, a time long
/// past. curbd answers a handshake at once (status DEADLINE_EXCEEDED, "curbd: handshake"),
/// neither queueing nor counting it; its reply proves to a client that curbd's reply writer
/// reaches it (discovery is not symmetric in time).
wire::Time HandshakeDeadline();

/// True when `deadline` is HandshakeDeadline().
bool IsHandshake(const wire::Time& deadline);

/// A GUID as Fast DDS prints it ("01.0f.…|0.0.1.3"), for logs and messages.
std::string GuidText(const eprosima::fastrtps::rtps::GUID_t& guid);

/// Forwards a reader's on_data_available to `on_data`, and (when given) the loss of a matched
/// writer to `on_unmatched` with that writer's GUID and the number of writers still matched.
/// Both run on the DDS thread that reports the event.
class ReaderListener : public eprosima::fastdds::dds::DataReaderListener {
 public:
  using WriterLost = std::function<void(const eprosima::fastrtps::rtps::GUID_t& writer, int still_matched)>;
  explicit ReaderListener(std::function<void(eprosima::fastdds::dds::DataReader*)> on_data,
                          WriterLost on_unmatched = {});
  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override;
  void on_subscription_matched(eprosima::fastdds::dds::DataReader* reader,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) override;

 private:
  std::function<void(eprosima::fastdds::dds::DataReader*)> on_data_;
  WriterLost on_unmatched_;
};

}  // namespace curb::msgs
