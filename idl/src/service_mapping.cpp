#include "curb/msgs/service_mapping.hpp"

#include <cstring>

namespace curb::msgs {
namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

namespace {

// The filter has no state (it compares the sample's related identity with the reader it is
// evaluated for), so one instance serves every reader.
class ReplyFilter final : public fdds::IContentFilter {
 public:
  bool evaluate(const SerializedPayload&, const FilterSampleInfo& info, const GUID_t& reader_guid) const override {
    return IsAddressedTo(info.related_sample_identity, reader_guid);
  }
};

ReplyFilter& SharedFilter() {
  static ReplyFilter filter;
  return filter;
}

}  // namespace

bool IsReaderGuid(const rtps::GUID_t& guid) { return (guid.entityId.value[3] & 0x04) != 0; }

ReplyAddress ReplyAddressOf(const fdds::SampleInfo& request_info) {
  ReplyAddress address;
  address.related = request_info.sample_identity;
  const rtps::GUID_t& named = request_info.related_sample_identity.writer_guid();
  if (IsReaderGuid(named)) address.related.writer_guid(named);  // the unknown GUID is no reader
  return address;
}

bool IsAddressedTo(const rtps::SampleIdentity& related, const rtps::GUID_t& reader) {
  const rtps::GUID_t& named = related.writer_guid();
  if (named == rtps::GUID_t::unknown()) return true;
  if (IsReaderGuid(named)) return named == reader;
  return named.guidPrefix == reader.guidPrefix;
}

ReplyFilterFactory& ReplyFilterFactory::Instance() {
  static ReplyFilterFactory factory;
  return factory;
}

ReplyFilterFactory::ReturnCode_t ReplyFilterFactory::create_content_filter(
    const char* filter_class_name, const char*, const fdds::TopicDataType*, const char*,
    const ParameterSeq& filter_parameters, fdds::IContentFilter*& filter_instance) {
  if (filter_class_name == nullptr || std::strcmp(filter_class_name, kReplyFilterClass) != 0 ||
      filter_parameters.length() != 0) {
    return ReturnCode_t::RETCODE_BAD_PARAMETER;
  }
  filter_instance = &SharedFilter();
  return ReturnCode_t::RETCODE_OK;
}

ReplyFilterFactory::ReturnCode_t ReplyFilterFactory::delete_content_filter(const char* filter_class_name,
                                                                           fdds::IContentFilter* filter_instance) {
  if (filter_class_name == nullptr || std::strcmp(filter_class_name, kReplyFilterClass) != 0 ||
      filter_instance != &SharedFilter()) {
    return ReturnCode_t::RETCODE_BAD_PARAMETER;
  }
  return ReturnCode_t::RETCODE_OK;
}

}  // namespace curb::msgs
