#include "curb/msgs/service.hpp"

#include <sstream>

namespace curb::msgs {

wire::Time HandshakeDeadline() {
  wire::Time t;
  t.sec(0);
  t.nanosec(1);
  return t;
}

bool IsHandshake(const wire::Time& deadline) { return deadline.sec() == 0 && deadline.nanosec() == 1; }

std::string GuidText(const eprosima::fastrtps::rtps::GUID_t& guid) {
  std::ostringstream os;
  os << guid;
  return os.str();
}

ReaderListener::ReaderListener(std::function<void(eprosima::fastdds::dds::DataReader*)> on_data,
                               WriterLost on_unmatched)
    : on_data_(std::move(on_data)), on_unmatched_(std::move(on_unmatched)) {}

void ReaderListener::on_data_available(eprosima::fastdds::dds::DataReader* reader) { on_data_(reader); }

void ReaderListener::on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                                             const eprosima::fastdds::dds::SubscriptionMatchedStatus& status) {
  if (status.current_count_change >= 0 || !on_unmatched_) return;
  eprosima::fastrtps::rtps::GUID_t writer;
  eprosima::fastrtps::rtps::iHandle2GUID(writer, status.last_publication_handle);
  on_unmatched_(writer, status.current_count);
}

}  // namespace curb::msgs
