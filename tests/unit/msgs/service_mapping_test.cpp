// The rmw_fastrtps request-reply mapping (curb/msgs/service_mapping.hpp) on GUIDs laid out as
// they travel in RTPS: a 12-byte participant prefix and a 4-byte entity id whose last byte is
// the entity kind (RTPS 2.x 9.3.1.2). No participant is created.
#include <fastdds/dds/core/LoanableSequence.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "curb/msgs/service_mapping.hpp"

namespace curb::msgs {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

// A GUID from its 16 wire bytes: prefix (vendor 01.0f = eProsima) then entity key and kind.
rtps::GUID_t GuidFromBytes(const std::array<std::uint8_t, 16>& bytes) {
  rtps::GUID_t guid;
  for (int i = 0; i < 12; ++i) guid.guidPrefix.value[i] = bytes[static_cast<size_t>(i)];
  for (int i = 0; i < 4; ++i) guid.entityId.value[i] = bytes[static_cast<size_t>(12 + i)];
  return guid;
}

constexpr std::array<std::uint8_t, 12> kPrefixA = {0x01, 0x0f, 0x7a, 0x31, 0x10, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00};
constexpr std::array<std::uint8_t, 12> kPrefixB = {0x01, 0x0f, 0x7a, 0x31, 0x11, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00};

rtps::GUID_t Entity(const std::array<std::uint8_t, 12>& prefix, std::uint8_t key, std::uint8_t kind) {
  std::array<std::uint8_t, 16> bytes{};
  for (size_t i = 0; i < 12; ++i) bytes[i] = prefix[i];
  bytes[12] = 0x00;
  bytes[13] = 0x00;
  bytes[14] = key;
  bytes[15] = kind;
  return GuidFromBytes(bytes);
}

rtps::SequenceNumber_t Seq(std::int32_t high, std::uint32_t low) { return rtps::SequenceNumber_t(high, low); }

TEST(ServiceMapping, ReaderKindsAreTheOnesWithBit0x04) {
  // User-defined: writer with key 0x02, writer without key 0x03, reader without key 0x04, reader
  // with key 0x07; built-in: writer 0xc2 / 0xc3, reader 0xc4 / 0xc7.
  for (std::uint8_t kind : {0x04, 0x07, 0xc4, 0xc7}) {
    EXPECT_TRUE(IsReaderGuid(Entity(kPrefixA, 1, kind))) << int(kind);
  }
  for (std::uint8_t kind : {0x02, 0x03, 0xc2, 0xc3}) {
    EXPECT_FALSE(IsReaderGuid(Entity(kPrefixA, 1, kind))) << int(kind);
  }
}

TEST(ServiceMapping, ARequestNamingItsReplyReaderIsAnsweredToThatReader) {
  // As rmw_fastrtps's __rmw_send_request writes it: related_sample_identity.writer_guid is the
  // client's reply reader; the sequence number is the request's own.
  fdds::SampleInfo info;
  const rtps::GUID_t request_writer = Entity(kPrefixA, 0x12, 0x03);
  const rtps::GUID_t reply_reader = Entity(kPrefixA, 0x13, 0x04);
  info.sample_identity.writer_guid(request_writer);
  info.sample_identity.sequence_number(Seq(0, 42));
  info.related_sample_identity.writer_guid(reply_reader);
  const ReplyAddress address = ReplyAddressOf(info);
  EXPECT_TRUE(address.names_reader());
  EXPECT_EQ(address.related.writer_guid(), reply_reader);
  EXPECT_EQ(address.related.sequence_number(), Seq(0, 42));
}

TEST(ServiceMapping, ARequestWithoutAReaderIsAnsweredWithItsOwnIdentity) {
  fdds::SampleInfo info;
  const rtps::GUID_t request_writer = Entity(kPrefixA, 0x12, 0x03);
  info.sample_identity.writer_guid(request_writer);
  info.sample_identity.sequence_number(Seq(1, 7));
  // No related identity (Fast DDS's default: GUID unknown).
  ReplyAddress address = ReplyAddressOf(info);
  EXPECT_FALSE(address.names_reader());
  EXPECT_EQ(address.related, info.sample_identity);
  // A related identity naming a writer (not a reply reader) is not an address either.
  info.related_sample_identity.writer_guid(Entity(kPrefixA, 0x20, 0x02));
  info.related_sample_identity.sequence_number(Seq(0, 3));
  address = ReplyAddressOf(info);
  EXPECT_FALSE(address.names_reader());
  EXPECT_EQ(address.related, info.sample_identity);
}

TEST(ServiceMapping, AReplyIsAddressedToTheNamedReaderOnly) {
  const rtps::GUID_t reader_1 = Entity(kPrefixA, 0x13, 0x04);
  const rtps::GUID_t reader_2 = Entity(kPrefixA, 0x15, 0x04);  // another client, same participant
  const rtps::GUID_t other = Entity(kPrefixB, 0x13, 0x04);     // same entity id, other participant
  rtps::SampleIdentity to_reader_1;
  to_reader_1.writer_guid(reader_1);
  to_reader_1.sequence_number(Seq(0, 1));
  EXPECT_TRUE(IsAddressedTo(to_reader_1, reader_1));
  EXPECT_FALSE(IsAddressedTo(to_reader_1, reader_2));
  EXPECT_FALSE(IsAddressedTo(to_reader_1, other));
  // The fallback mapping names the request writer: every reader of its participant.
  rtps::SampleIdentity to_writer;
  to_writer.writer_guid(Entity(kPrefixA, 0x12, 0x03));
  to_writer.sequence_number(Seq(0, 1));
  EXPECT_TRUE(IsAddressedTo(to_writer, reader_1));
  EXPECT_TRUE(IsAddressedTo(to_writer, reader_2));
  EXPECT_FALSE(IsAddressedTo(to_writer, other));
  // No identity: everyone.
  EXPECT_TRUE(IsAddressedTo(rtps::SampleIdentity::unknown(), other));
}

TEST(ServiceMapping, TheFactoryMakesTheFilterOfItsClassOnly) {
  ReplyFilterFactory& factory = ReplyFilterFactory::Instance();
  fdds::LoanableSequence<const char*> no_parameters;
  fdds::IContentFilter* filter = nullptr;
  ASSERT_EQ(factory.create_content_filter(kReplyFilterClass, "curb_msgs::srv::dds_::CheckTrajectories_Response_",
                                          nullptr, "related_sample_identity names the reader x/0", no_parameters,
                                          filter),
            fdds::IContentFilterFactory::ReturnCode_t::RETCODE_OK);
  ASSERT_NE(filter, nullptr);
  const rtps::GUID_t reader_1 = Entity(kPrefixA, 0x13, 0x04);
  const rtps::GUID_t reader_2 = Entity(kPrefixA, 0x15, 0x04);
  fdds::IContentFilter::FilterSampleInfo info;
  info.related_sample_identity.writer_guid(reader_1);
  info.related_sample_identity.sequence_number(Seq(0, 9));
  rtps::SerializedPayload_t payload;
  EXPECT_TRUE(filter->evaluate(payload, info, reader_1));
  EXPECT_FALSE(filter->evaluate(payload, info, reader_2));
  EXPECT_EQ(factory.delete_content_filter(kReplyFilterClass, filter),
            fdds::IContentFilterFactory::ReturnCode_t::RETCODE_OK);

  fdds::IContentFilter* other = nullptr;
  EXPECT_EQ(factory.create_content_filter("DDSSQL", "t", nullptr, "a = 1", no_parameters, other),
            fdds::IContentFilterFactory::ReturnCode_t::RETCODE_BAD_PARAMETER);
  EXPECT_EQ(other, nullptr);
}

}  // namespace
}  // namespace curb::msgs
