// How a reply finds its requester: the request-reply mapping of rmw_fastrtps, which curbd serves
// and curb's client speaks, and the content filter that delivers each reply only to the reader
// it is addressed to. Private to curbd (server/dds) and the client library (client/client).
//
// The conventions follow rmw_fastrtps_shared_cpp (ROS 2 Humble and later):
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
#pragma once

#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/IContentFilter.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>
#include <fastdds/rtps/common/Guid.h>
#include <fastdds/rtps/common/SampleIdentity.h>

namespace curb::msgs {

/// True when `guid` names a DDS reader (its entity kind has bit 0x04 set, RTPS 2.x 9.3.1.2),
/// as rmw_fastrtps tells a client's reply reader from its request writer.
bool IsReaderGuid(const eprosima::fastrtps::rtps::GUID_t& guid);

/// Where the reply to one request goes.
struct ReplyAddress {
  /// The reply's related_sample_identity: the reply reader's GUID (or the request writer's, when
  /// the request named no reader) and the request's sequence number.
  eprosima::fastrtps::rtps::SampleIdentity related;
  /// True when `related.writer_guid()` is the requester's reply reader: the reply waits for that
  /// reader to match. False: for any reader of the requester's participant.
  bool names_reader() const { return IsReaderGuid(related.writer_guid()); }
};

/// The address of the reply to a request received with `request_info`.
ReplyAddress ReplyAddressOf(const eprosima::fastdds::dds::SampleInfo& request_info);

/// True when a reply whose related_sample_identity is `related` is addressed to `reader`: it
/// names that reader, or it names a writer of the reader's participant (the fallback mapping),
/// or nothing at all.
bool IsAddressedTo(const eprosima::fastrtps::rtps::SampleIdentity& related,
                   const eprosima::fastrtps::rtps::GUID_t& reader);

/// The class name of the content filter "replies addressed to this reader" (ReplyFilterFactory).
/// A reply reader created with it (Participant::CreateReplyReader) announces the filter in
/// discovery; a Fast DDS writer whose participant has the factory registered (every
/// msgs::Participant) evaluates it per reader and sends each reply only to its requester. A
/// writer without the factory sends every reply, and the reader evaluates the filter itself.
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
