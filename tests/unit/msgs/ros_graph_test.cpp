// The ROS 2 graph sample (curb/msgs/ros_graph.hpp): rmw_dds_common/msg/ParticipantEntitiesInfo
// as plain CDR, byte for byte, in Humble's (char[24]) and Iron/Jazzy's (uint8[16]) GID layout.
#include <gtest/gtest.h>

#include "curb/msgs/ros_graph.hpp"

namespace curb::msgs {
namespace {

Guid16 G(std::uint8_t prefix_byte, std::uint8_t key, std::uint8_t kind) {
  Guid16 g{};
  g[0] = 0x01;
  g[1] = 0x0f;  // eProsima
  for (int i = 2; i < 12; ++i) g[static_cast<size_t>(i)] = prefix_byte;
  g[14] = key;
  g[15] = kind;
  return g;
}

std::vector<std::uint8_t> U32(std::uint32_t v) {
  return {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8), static_cast<std::uint8_t>(v >> 16),
          static_cast<std::uint8_t>(v >> 24)};
}

void Append(std::vector<std::uint8_t>& out, const std::vector<std::uint8_t>& b) { out.insert(out.end(), b.begin(), b.end()); }
void Append(std::vector<std::uint8_t>& out, const Guid16& g, std::size_t size) {
  out.insert(out.end(), g.begin(), g.end());
  out.resize(out.size() + (size - 16), 0);
}

TEST(RosGraph, TheSampleIsTheCdrOfTheMsgInEitherGidLayout) {
  const Guid16 participant = G(0xaa, 0x00, 0xc1);
  RosNodeEntities node;
  node.node_namespace = "/";
  node.node_name = "curbd";
  node.readers = {G(0xaa, 0x01, 0x04)};
  node.writers = {G(0xaa, 0x02, 0x03), G(0xaa, 0x03, 0x03)};
  for (RosDistribution d : {RosDistribution::kHumble, RosDistribution::kJazzy}) {
    const std::size_t n = GidBytes(d);
    // Written out by hand from the .msg files: Gid gid; NodeEntitiesInfo[] (string<=256
    // node_namespace, string<=256 node_name, Gid[] reader_gid_seq, Gid[] writer_gid_seq).
    std::vector<std::uint8_t> expected = {0x00, 0x01, 0x00, 0x00};
    Append(expected, participant, n);
    Append(expected, U32(1));
    Append(expected, U32(2));
    Append(expected, {'/', 0, 0, 0});  // "/" + NUL, padded to 4
    Append(expected, U32(6));
    Append(expected, {'c', 'u', 'r', 'b', 'd', 0, 0, 0});
    Append(expected, U32(1));
    Append(expected, node.readers[0], n);
    Append(expected, U32(2));
    Append(expected, node.writers[0], n);
    Append(expected, node.writers[1], n);
    auto bytes = SerializeParticipantEntitiesInfo(d, participant, {node});
    ASSERT_TRUE(bytes.ok()) << bytes.status().ToString();
    // The serializer pads only between fields, never after the last.
    EXPECT_EQ(*bytes, expected) << RosDistributionName(d);
    auto back = ParseParticipantEntitiesInfo(d, *bytes);
    ASSERT_TRUE(back.ok()) << back.status().ToString();
    EXPECT_EQ(back->first, participant);
    ASSERT_EQ(back->second.size(), 1u);
    EXPECT_EQ(back->second[0].node_name, "curbd");
    EXPECT_EQ(back->second[0].node_namespace, "/");
    EXPECT_EQ(back->second[0].readers, node.readers);
    EXPECT_EQ(back->second[0].writers, node.writers);
  }
  EXPECT_EQ(GidBytes(RosDistribution::kHumble), 24u);
  EXPECT_EQ(GidBytes(RosDistribution::kIron), 16u);
}

TEST(RosGraph, TheWrongLayoutOrBadBytesAreErrorsNamingTheField) {
  RosNodeEntities node;
  node.node_name = "curbd";
  node.writers = {G(0xbb, 0x02, 0x03)};
  auto humble = SerializeParticipantEntitiesInfo(RosDistribution::kHumble, G(0xbb, 0, 0xc1), {node});
  ASSERT_TRUE(humble.ok());
  EXPECT_FALSE(ParseParticipantEntitiesInfo(RosDistribution::kJazzy, *humble).ok());
  std::vector<std::uint8_t> cut(humble->begin(), humble->begin() + 40);
  auto r = ParseParticipantEntitiesInfo(RosDistribution::kHumble, cut);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("node_entities_info_seq[0]"), std::string::npos) << r.status().message();
  node.node_name = "";
  EXPECT_EQ(SerializeParticipantEntitiesInfo(RosDistribution::kHumble, G(0xbb, 0, 0xc1), {node}).status().code(),
            StatusCode::kInvalidArgument);
  node.node_name = std::string(257, 'n');
  EXPECT_EQ(SerializeParticipantEntitiesInfo(RosDistribution::kHumble, G(0xbb, 0, 0xc1), {node}).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(ParseRosDistribution("rolling", "ros_distribution").status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(*ParseRosDistribution("jazzy", "ros_distribution"), RosDistribution::kJazzy);
}

}  // namespace
}  // namespace curb::msgs
