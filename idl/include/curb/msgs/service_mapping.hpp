// How a reply finds its requester: the two request-reply mappings ROS 2 uses on the wire, which
// curbd serves side by side (choosing per request by the requester's DDS vendor), and the content
// filter that delivers each reply only to the reader it is addressed to. Private to curbd
// (server/dds) and the client library (client/client), which speaks the first mapping.
//
// 1. Sample identities (ServiceMapping::kSampleIdentity), the mapping of rmw_fastrtps and of
// every vendor but Cyclone DDS. The conventions follow rmw_fastrtps_shared_cpp (Humble and later):
// - rmw_request.cpp (__rmw_send_request): a client puts the GUID of its reply reader in the
//   request's related_sample_identity.writer_guid.
// - rmw_request.cpp (__rmw_take_request): the service replaces the request's writer GUID by that
//   reader GUID when one is present.
// - rmw_response.cpp (__rmw_send_response): the reply's related_sample_identity is that GUID and
//   the request's sequence number; when the GUID names a reader (entity kind bit 0x04, RTPS
//   9.3.1.2), the service waits for exactly that reader to match before writing.
// A request without a related identity (an older client, or a vendor that sends none) is
// answered with its own sample identity, delivered to the readers of the requester's
// participant.
//
// 2. A request header in the payload (ServiceMapping::kRequestHeader), the mapping of
// rmw_cyclonedds, whose requests come from writers of vendor Eclipse Cyclone DDS (0x0110).
// rmw_cyclonedds_cpp/src/serdata.hpp (cdds_request_header_t) and Serialization.cpp
// (serialize_top_level of a cdds_request_wrapper_t): after the 4-byte encapsulation, the payload
// starts with the client's 64-bit id and the request's 64-bit sequence number, each in the
// encapsulation's byte order, and then the message's CDR; CDR alignment counts from the start of
// the body, so the 16 bytes shift nothing after them. The reply carries the request's header
// unchanged, and the client (rmw_take_response) keeps only replies whose id is its own. Cyclone's
// C API has no sample identities, so these replies are addressed by the header alone: written
// with the request's own sample identity as related identity, they reach the requester's
// participant (and no curb client, whose reply readers filter on that identity).
#pragma once

#include <cstddef>
#include <cstdint>

#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/IContentFilter.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>
#include <fastdds/rtps/common/Guid.h>
#include <fastdds/rtps/common/SampleIdentity.h>
#include <fastdds/rtps/common/VendorId_t.hpp>

#include "curb/core/status.hpp"

namespace curb::msgs {

/// True when `guid` names a DDS reader (its entity kind has bit 0x04 set, RTPS 2.x 9.3.1.2),
/// as rmw_fastrtps tells a client's reply reader from its request writer.
bool IsReaderGuid(const eprosima::fastrtps::rtps::GUID_t& guid);

/// How a requester correlates replies with its requests.
enum class ServiceMapping {
  kSampleIdentity,  ///< rmw_fastrtps: related_sample_identity names the reply reader.
  kRequestHeader,   ///< rmw_cyclonedds: a RequestHeader leads the request's and the reply's payload.
};

/// Eclipse Cyclone DDS's RTPS vendor id (OMG's vendor id list), whose requests carry a header.
inline constexpr std::uint8_t kCycloneDdsVendorId[2] = {0x01, 0x10};

/// The mapping of requests written by participants of DDS vendor `vendor`.
ServiceMapping MappingOfVendor(const eprosima::fastrtps::rtps::VendorId_t& vendor);

/// rmw_cyclonedds's cdds_request_header_t: the client's id and the request's sequence number.
struct RequestHeader {
  std::uint64_t guid = 0;
  std::int64_t seq = 0;
};
/// Bytes of a RequestHeader on the wire.
inline constexpr std::size_t kRequestHeaderBytes = 16;

/// Reads the RequestHeader of a raw request sample of `size` bytes at `data` (encapsulation
/// included), in the encapsulation's byte order, and moves the 4-byte encapsulation forward over
/// it, so that `data + kRequestHeaderBytes` holds `size - kRequestHeaderBytes` bytes of an
/// ordinary sample of the request type. kInvalidArgument naming the header when the sample is too
/// short for it or its encapsulation is not plain CDR.
Status SplitRequestHeader(std::uint8_t* data, std::size_t size, RequestHeader* header);

/// Inserts `header` after the encapsulation of the ordinary sample of `*length` bytes at `data`
/// (the reply of a kRequestHeader request), in the encapsulation's byte order; `*length` grows by
/// kRequestHeaderBytes. kResourceExhausted when the result would exceed `capacity` bytes,
/// kInvalidArgument when the sample has no plain CDR encapsulation.
Status InsertRequestHeader(const RequestHeader& header, std::uint8_t* data, std::uint32_t* length,
                           std::uint32_t capacity);

/// Where the reply to one request goes.
struct ReplyAddress {
  /// The reply's related_sample_identity: the reply reader's GUID (or the request writer's, when
  /// the request named no reader) and the request's sequence number.
  eprosima::fastrtps::rtps::SampleIdentity related;
  /// True when `related.writer_guid()` is the requester's reply reader: the reply waits for that
  /// reader to match. False: for any reader of the requester's participant.
  bool names_reader() const { return IsReaderGuid(related.writer_guid()); }
  /// The requester's mapping; with kRequestHeader, the reply's payload starts with `header`.
  ServiceMapping mapping = ServiceMapping::kSampleIdentity;
  RequestHeader header;
};

/// The address of the reply to a request received with `request_info`, in the sample-identity
/// mapping.
ReplyAddress ReplyAddressOf(const eprosima::fastdds::dds::SampleInfo& request_info);
/// The address of the reply to a request received with `request_info` in `mapping`; `header` is
/// the request's header (kRequestHeader) and is ignored otherwise. A kRequestHeader reply's
/// related identity is the request's own sample identity (the requester's participant).
ReplyAddress ReplyAddressOf(const eprosima::fastdds::dds::SampleInfo& request_info, ServiceMapping mapping,
                            const RequestHeader& header);

/// True when a reply whose related_sample_identity is `related` is addressed to `reader`: it
/// names that reader, or it names a writer of the reader's participant (the fallback mapping),
/// or nothing at all.
bool IsAddressedTo(const eprosima::fastrtps::rtps::SampleIdentity& related,
                   const eprosima::fastrtps::rtps::GUID_t& reader);

/// The class name of the content filter "replies addressed to this reader" (ReplyFilterFactory).
/// A reply reader created with it (Participant::CreateReplyReader) announces the filter in
/// discovery; a Fast DDS writer whose participant has the factory registered (every
/// msgs::Participant) evaluates it per reader and sends each reply only to its requester. A
/// writer without the factory sends every reply, which the requester drops by its related
/// identity (curb's client checks it itself).
inline constexpr char kReplyFilterClass[] = "CURB_REPLY_ADDRESSED_TO_READER";
/// The start of that filter's expression, which is this text followed by the participant's GUID
/// prefix and a counter. The filter reads neither: the expression only makes each reader's
/// filter signature unique (RTPS 9.6.3.1 computes it from class, topic and expression), since
/// a reader that finds another reader's signature in a sample's ContentFilterInfo takes that
/// reader's result, and this filter's result depends on the reader.
inline constexpr char kReplyFilterExpression[] = "related_sample_identity names the reader ";

/// The factory of kReplyFilterClass filters; one process-wide instance (Instance()) is registered
/// on every msgs::Participant.
class ReplyFilterFactory final : public eprosima::fastdds::dds::IContentFilterFactory {
 public:
  static ReplyFilterFactory& Instance();

  /// Creates (or keeps) the filter; kReplyFilterClass only, any expression, no parameters.
  ReturnCode_t create_content_filter(const char* filter_class_name, const char* type_name,
                                     const eprosima::fastdds::dds::TopicDataType* data_type,
                                     const char* filter_expression, const ParameterSeq& filter_parameters,
                                     eprosima::fastdds::dds::IContentFilter*& filter_instance) override;
  ReturnCode_t delete_content_filter(const char* filter_class_name,
                                     eprosima::fastdds::dds::IContentFilter* filter_instance) override;
};

}  // namespace curb::msgs
