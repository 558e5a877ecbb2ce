// The rmw_cyclonedds service mapping (curb/msgs/service_mapping.hpp: SplitRequestHeader,
// InsertRequestHeader, MappingOfVendor) on real samples: a check request of a real NGSIM scene
// with the reference planner's candidates and the rule-based verdicts as reply, serialized by the
// generated type supports, with the 16-byte header put in front of the body as rmw_cyclonedds's
// CDR writer does (rmw_cyclonedds_cpp/src/Serialization.cpp: the encapsulation, then the client
// id and the sequence number in the encapsulation's byte order, then the message). No DDS
// participant is created.
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include <vector>

#include "curb/msgs/convert.hpp"
#include "curb/msgs/sample_decoder.hpp"
#include "curb/msgs/service_mapping.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curbd_process.hpp"

namespace curb::msgs {
namespace {

using Bytes = std::vector<std::uint8_t>;
using CheckRequest = curb_msgs::srv::dds_::CheckTrajectories_Request_;
using CheckResponse = curb_msgs::srv::dds_::CheckTrajectories_Response_;

constexpr std::uint64_t kClientId = 0x1122334455667788ULL;  // rmw_cyclonedds's client id
constexpr std::int64_t kSequence = 0x0102030405060708LL;

// `value` serialized in byte order `endianness` (encapsulation CDR_BE or CDR_LE, then the body).
template <typename T>
Bytes Serialize(const T& value, eprosima::fastcdr::Cdr::Endianness endianness) {
  std::vector<char> storage(T::getCdrSerializedSize(value) + 4);
  eprosima::fastcdr::FastBuffer buffer(storage.data(), storage.size());
  eprosima::fastcdr::Cdr cdr(buffer, endianness, eprosima::fastcdr::Cdr::DDS_CDR);
  cdr.serialize_encapsulation();
  value.serialize(cdr);
  return Bytes(storage.begin(), storage.begin() + static_cast<std::ptrdiff_t>(cdr.getSerializedDataLength()));
}

// What rmw_cyclonedds writes for an ordinary sample `plain`: its encapsulation, the header in the
// encapsulation's byte order, the body.
Bytes WithHeader(const Bytes& plain, std::uint64_t guid, std::int64_t seq) {
  const bool little = plain[1] == 1;
  Bytes out(plain.begin(), plain.begin() + 4);
  for (std::uint64_t v : {guid, static_cast<std::uint64_t>(seq)}) {
    for (int i = 0; i < 8; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * (little ? i : 7 - i))));
  }
  out.insert(out.end(), plain.begin() + 4, plain.end());
  return out;
}

struct RealExchange {
  CheckRequest request;
  CheckResponse reply;
};

const RealExchange& Real() {
  static const RealExchange exchange = [] {
    RealExchange e;
    auto cases = testing::LoadSceneCases(1);
    EXPECT_TRUE(cases.ok()) << cases.status().ToString();
    if (!cases.ok()) return e;
    const testing::SceneCase& c = cases->front();
    e.request.request_id("");  // a ROS 2 client fills no request_id
    ToWire(c.scene, &e.request.scene());
    ToWire(c.candidates, &e.request.candidates());
    e.request.deadline(TimeToWire(c.scene.stamp_s + 0.2));
    auto config = LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
    EXPECT_TRUE(config.ok());
    auto oracle = RuleBasedOracle::Create(*config);
    EXPECT_TRUE(oracle.ok());
    auto road = RoadModel::Create(c.scene.road);
    EXPECT_TRUE(road.ok());
    auto verdicts = oracle->Check(c.scene, *road, c.candidates, {});
    EXPECT_TRUE(verdicts.ok());
    ToWire(Status::Ok(), &e.reply.status());
    ToWire(*verdicts, &e.reply.verdicts());
    e.reply.compute_time_s(2e-4);
    return e;
  }();
  return exchange;
}

TEST(RequestHeader, OnlyCycloneDdsWritersUseTheHeaderMapping) {
  eprosima::fastrtps::rtps::VendorId_t v;
  v[0] = 0x01;
  v[1] = 0x10;  // Eclipse Cyclone DDS
  EXPECT_EQ(MappingOfVendor(v), ServiceMapping::kRequestHeader);
  v[1] = 0x0f;  // eProsima Fast DDS
  EXPECT_EQ(MappingOfVendor(v), ServiceMapping::kSampleIdentity);
  v[1] = 0x01;  // RTI Connext
  EXPECT_EQ(MappingOfVendor(v), ServiceMapping::kSampleIdentity);
}

TEST(RequestHeader, ARequestAfterItsHeaderIsTheOrdinarySampleInEitherByteOrder) {
  ASSERT_FALSE(Real().request.candidates().empty());
  for (auto endianness : {eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS, eprosima::fastcdr::Cdr::BIG_ENDIANNESS}) {
    const Bytes plain = Serialize(Real().request, endianness);
    Bytes wire = WithHeader(plain, kClientId, kSequence);
    ASSERT_EQ(wire.size(), plain.size() + kRequestHeaderBytes);
    RequestHeader header;
    ASSERT_TRUE(SplitRequestHeader(wire.data(), wire.size(), &header).ok());
    EXPECT_EQ(header.guid, kClientId);
    EXPECT_EQ(header.seq, kSequence);
    EXPECT_EQ(Bytes(wire.begin() + kRequestHeaderBytes, wire.end()), plain) << "byte order " << int(plain[1]);
    CheckRequest decoded;
    ASSERT_TRUE(DecodeSample(Endpoint::kCheckRequest, wire.data() + kRequestHeaderBytes,
                             wire.size() - kRequestHeaderBytes, WireLimits{}, &decoded)
                    .ok());
    EXPECT_EQ(decoded, Real().request);
  }
}

TEST(RequestHeader, TheSameRequestWithoutItsHeaderIsRefusedByTheDecoder) {
  // Read as an ordinary sample, the header's first 4 bytes are the request_id's length (here
  // 0x55667788 bytes, past the sample's end): this is why the mapping is chosen by the writer's
  // vendor before decoding, not guessed from the bytes.
  Bytes wire = WithHeader(Serialize(Real().request, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS), kClientId, kSequence);
  CheckRequest decoded;
  const Status status = DecodeSample(Endpoint::kCheckRequest, wire.data(), wire.size(), WireLimits{}, &decoded);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument) << status.ToString();
}

TEST(RequestHeader, AReplyCarriesTheRequestsHeaderAfterItsEncapsulation) {
  for (auto endianness : {eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS, eprosima::fastcdr::Cdr::BIG_ENDIANNESS}) {
    const Bytes plain = Serialize(Real().reply, endianness);
    Bytes buffer = plain;
    buffer.resize(plain.size() + kRequestHeaderBytes);
    std::uint32_t length = static_cast<std::uint32_t>(plain.size());
    ASSERT_TRUE(InsertRequestHeader(RequestHeader{kClientId, kSequence}, buffer.data(), &length,
                                    static_cast<std::uint32_t>(buffer.size()))
                    .ok());
    ASSERT_EQ(length, buffer.size());
    EXPECT_EQ(buffer, WithHeader(plain, kClientId, kSequence));
    // What an rmw_cyclonedds client takes: the header, then the response.
    RequestHeader header;
    ASSERT_TRUE(SplitRequestHeader(buffer.data(), buffer.size(), &header).ok());
    EXPECT_EQ(header.guid, kClientId);
    EXPECT_EQ(header.seq, kSequence);
    CheckResponse decoded;
    ASSERT_TRUE(DecodeSample(Endpoint::kCheckReply, buffer.data() + kRequestHeaderBytes,
                             buffer.size() - kRequestHeaderBytes, WireLimits{}, &decoded)
                    .ok());
    EXPECT_EQ(decoded, Real().reply);
  }
}

TEST(RequestHeader, ShortOrForeignSamplesAreErrorsNamingTheHeader) {
  Bytes short_sample = {0x00, 0x01, 0x00, 0x00, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  RequestHeader header;
  Status status = SplitRequestHeader(short_sample.data(), short_sample.size(), &header);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("request header"), std::string::npos) << status.ToString();
  EXPECT_NE(status.message().find("19 bytes"), std::string::npos) << status.ToString();

  Bytes xcdr2 = WithHeader(Serialize(Real().request, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS), 1, 1);
  xcdr2[1] = 0x07;  // PLAIN_CDR2_LE: not what rmw_cyclonedds writes
  status = SplitRequestHeader(xcdr2.data(), xcdr2.size(), &header);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("not plain CDR"), std::string::npos) << status.ToString();

  Bytes reply = Serialize(Real().reply, eprosima::fastcdr::Cdr::LITTLE_ENDIANNESS);
  std::uint32_t length = static_cast<std::uint32_t>(reply.size());
  status = InsertRequestHeader(RequestHeader{}, reply.data(), &length, length + 15);
  EXPECT_EQ(status.code(), StatusCode::kResourceExhausted) << status.ToString();
  EXPECT_EQ(length, reply.size()) << "a refused insertion leaves the sample as it was";
}

}  // namespace
}  // namespace curb::msgs
