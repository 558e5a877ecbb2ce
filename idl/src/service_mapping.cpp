#include "curb/msgs/service_mapping.hpp"

#include <cstring>
#include <string>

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

ServiceMapping MappingOfVendor(const rtps::VendorId_t& vendor) {
  return vendor[0] == kCycloneDdsVendorId[0] && vendor[1] == kCycloneDdsVendorId[1] ? ServiceMapping::kRequestHeader
                                                                                    : ServiceMapping::kSampleIdentity;
}

namespace {

// The byte order of a plain CDR encapsulation (RTPS 10.2: 0x0000 CDR_BE, 0x0001 CDR_LE), or an
// error naming what `what` found.
Result<bool> LittleEndianOf(const std::uint8_t* data, const char* what) {
  if (data[0] != 0 || data[1] > 1) {
    return InvalidArgumentError(std::string(what) + ": the encapsulation is not plain CDR (bytes " +
                                std::to_string(data[0]) + " " + std::to_string(data[1]) + ")");
  }
  return data[1] == 1;
}

template <typename T>
T ReadOrdered(const std::uint8_t* p, bool little) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t{p[little ? i : 7 - i]} << (8 * i);
  return static_cast<T>(v);
}

void WriteOrdered(std::uint64_t v, std::uint8_t* p, bool little) {
  for (int i = 0; i < 8; ++i) p[little ? i : 7 - i] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace

Status SplitRequestHeader(std::uint8_t* data, std::size_t size, RequestHeader* header) {
  if (size < 4 + kRequestHeaderBytes) {
    return InvalidArgumentError("request header (rmw_cyclonedds mapping): the sample has " + std::to_string(size) +
                                " bytes, fewer than the encapsulation and the 16-byte header");
  }
  CURB_ASSIGN_OR_RETURN(const bool little, LittleEndianOf(data, "request header (rmw_cyclonedds mapping)"));
  header->guid = ReadOrdered<std::uint64_t>(data + 4, little);
  header->seq = ReadOrdered<std::int64_t>(data + 12, little);
  std::memmove(data + kRequestHeaderBytes, data, 4);
  return Status::Ok();
}

Status InsertRequestHeader(const RequestHeader& header, std::uint8_t* data, std::uint32_t* length,
                           std::uint32_t capacity) {
  if (*length < 4) return InvalidArgumentError("reply: fewer than 4 bytes, no encapsulation to put a header after");
  if (std::size_t{*length} + kRequestHeaderBytes > capacity) {
    return ResourceExhaustedError("reply: " + std::to_string(*length) + " bytes and the 16-byte request header exceed " +
                                  std::to_string(capacity) + " bytes");
  }
  CURB_ASSIGN_OR_RETURN(const bool little, LittleEndianOf(data, "reply"));
  std::memmove(data + 4 + kRequestHeaderBytes, data + 4, *length - 4);
  WriteOrdered(header.guid, data + 4, little);
  WriteOrdered(static_cast<std::uint64_t>(header.seq), data + 12, little);
  *length += static_cast<std::uint32_t>(kRequestHeaderBytes);
  return Status::Ok();
}

ReplyAddress ReplyAddressOf(const fdds::SampleInfo& request_info) {
  ReplyAddress address;
  address.related = request_info.sample_identity;
  const rtps::GUID_t& named = request_info.related_sample_identity.writer_guid();
  if (IsReaderGuid(named)) address.related.writer_guid(named);  // the unknown GUID is no reader
  return address;
}

ReplyAddress ReplyAddressOf(const fdds::SampleInfo& request_info, ServiceMapping mapping,
                            const RequestHeader& header) {
  if (mapping == ServiceMapping::kSampleIdentity) return ReplyAddressOf(request_info);
  ReplyAddress address;
  address.related = request_info.sample_identity;
  address.mapping = mapping;
  address.header = header;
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
