// curbd in the ROS 2 graph: what `ros2 node list` / `ros2 node info` read. A plain Fast DDS
// reader of ros_discovery_info (reliable, transient local, as rmw_dds_common's graph cache
// subscribes) receives curbd's ParticipantEntitiesInfo in the configured distribution's layout:
// one node /curbd (or the configured namespace) owning curbd's 3 readers and 16 writers, all
// GUIDs of the participant that wrote the sample.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cstring>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <thread>
#include <vector>

#include "curb/msgs/ros_graph.hpp"
#include "curb/msgs/wire.hpp"
#include "curbd_process.hpp"

namespace curb {
namespace {

namespace fdds = eprosima::fastdds::dds;
using namespace std::chrono_literals;
using Bytes = std::vector<std::uint8_t>;

// Reads any sample as its serialized bytes (encapsulation header included).
class BytesType : public fdds::TopicDataType {
 public:
  explicit BytesType(const char* name) {
    setName(name);
    m_typeSize = 1 << 16;
    m_isGetKeyDefined = false;
  }
  bool serialize(void*, eprosima::fastrtps::rtps::SerializedPayload_t*) override { return false; }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    static_cast<Bytes*>(data)->assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void*) override {
    return [] { return 0u; };
  }
  void* createData() override { return new Bytes(); }
  void deleteData(void* data) override { delete static_cast<Bytes*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

struct GraphSample {
  Bytes bytes;
  eprosima::fastrtps::rtps::GuidPrefix_t writer_prefix;
};

// The first ros_discovery_info sample on `domain` whose writer is not the reader's own participant.
std::optional<GraphSample> ReadGraphSample(int domain, std::chrono::seconds timeout) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  factory->load_XML_profiles_file(testing::LoopbackProfile());
  fdds::DomainParticipantQos pqos;
  factory->get_participant_qos_from_profile(msgs::kParticipantProfile, pqos);
  pqos.name("ros2_graph_reader");
  fdds::DomainParticipant* p = factory->create_participant(static_cast<fdds::DomainId_t>(domain), pqos);
  if (p == nullptr) return std::nullopt;
  fdds::TypeSupport type(new BytesType(msgs::kParticipantEntitiesInfoType));
  type->auto_fill_type_information(false);
  type->auto_fill_type_object(false);
  p->register_type(type);
  fdds::Topic* topic = p->create_topic(msgs::kRosDiscoveryInfoTopic, msgs::kParticipantEntitiesInfoType,
                                       fdds::TOPIC_QOS_DEFAULT);
  fdds::Subscriber* sub = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::DataReaderQos rq = sub->get_default_datareader_qos();
  rq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  rq.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  rq.history().depth = 1;
  rq.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  fdds::DataReader* reader = sub->create_datareader(topic, rq);
  std::optional<GraphSample> out;
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!out && reader != nullptr && std::chrono::steady_clock::now() < until) {
    Bytes b;
    fdds::SampleInfo info;
    if (reader->take_next_sample(&b, &info) == ReturnCode_t::RETCODE_OK && info.valid_data) {
      out = GraphSample{b, info.sample_identity.writer_guid().guidPrefix};
    } else {
      std::this_thread::sleep_for(20ms);
    }
  }
  p->delete_contained_entities();
  factory->delete_participant(p);
  return out;
}

void ExpectCurbdNode(const GraphSample& sample, msgs::RosDistribution distribution, const std::string& ns,
                     const std::string& log) {
  auto parsed = msgs::ParseParticipantEntitiesInfo(distribution, sample.bytes);
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString() << "\n" << log;
  const msgs::Guid16& participant = parsed->first;
  EXPECT_EQ(std::memcmp(participant.data(), sample.writer_prefix.value, 12), 0) << "gid is not the writer's participant";
  EXPECT_EQ(participant[12], 0x00);
  EXPECT_EQ(participant[13], 0x00);
  EXPECT_EQ(participant[14], 0x01);
  EXPECT_EQ(participant[15], 0xc1);  // ENTITYID_RTPSParticipant
  ASSERT_EQ(parsed->second.size(), 1u);
  const msgs::RosNodeEntities& node = parsed->second[0];
  EXPECT_EQ(node.node_name, "curbd");
  EXPECT_EQ(node.node_namespace, ns);
  // Readers: scene, two requests. Writers: area, grid, health, diagnostics, two replies and the
  // 10 grids of the later slices (grid_slices 11), not ros_discovery_info's own (rmw_fastrtps
  // does not list it either).
  EXPECT_EQ(node.readers.size(), 3u);
  EXPECT_EQ(node.writers.size(), 16u);
  for (const auto& g : node.readers) {
    EXPECT_EQ(std::memcmp(g.data(), sample.writer_prefix.value, 12), 0);
    EXPECT_NE(g[15] & 0x04, 0) << "a reader GID with a writer's entity kind";
  }
  for (const auto& g : node.writers) {
    EXPECT_EQ(std::memcmp(g.data(), sample.writer_prefix.value, 12), 0);
    EXPECT_EQ(g[15] & 0x04, 0) << "a writer GID with a reader's entity kind";
  }
}

TEST(RosGraph, CurbdIsANodeOfTheConfiguredDistributionAndNamespace) {
  // Humble (the shipped config) and Jazzy with a namespace, on two domains.
  auto humble = testing::CurbdProcess::Start(136);
  auto jazzy = testing::CurbdProcess::Start(
      137, testing::WriteTempFile("curbd_jazzy.yaml", testing::CurbdConfigWith({{"ros_distribution", "jazzy"},
                                                                                 {"ros_namespace", "/vehicle_1"}})));
  auto bad = testing::CurbdProcess::Start(
      137, testing::WriteTempFile("curbd_bad_ns.yaml", testing::CurbdConfigWith({{"ros_namespace", "vehicle/"}})));
  ASSERT_TRUE(humble.ok() && jazzy.ok() && bad.ok());
  // The late-joining reader gets the latched sample.
  auto h = ReadGraphSample(136, 15s);
  ASSERT_TRUE(h.has_value()) << "no ros_discovery_info from curbd\n" << humble->Log();
  ExpectCurbdNode(*h, msgs::RosDistribution::kHumble, "/", humble->Log());
  EXPECT_EQ(h->bytes.size(), 4u + 24 + 4 + 8 + 12 + 4 + 3 * 24 + 4 + 16 * 24);
  auto j = ReadGraphSample(137, 15s);
  ASSERT_TRUE(j.has_value()) << jazzy->Log();
  ExpectCurbdNode(*j, msgs::RosDistribution::kJazzy, "/vehicle_1", jazzy->Log());
  EXPECT_EQ(bad->Wait(30s), 1) << bad->Log();
  EXPECT_NE(bad->Log().find("ros_namespace: 'vehicle/' is not a ROS 2 namespace"), std::string::npos) << bad->Log();
  EXPECT_EQ(humble->Stop(SIGTERM), 0);
  EXPECT_EQ(jazzy->Stop(SIGTERM), 0);
}

}  // namespace
}  // namespace curb
