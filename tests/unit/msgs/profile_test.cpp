// The Fast DDS XML profiles under config/: the loopback profile keeps every byte on this host,
// and both files define the endpoint QoS of idl/src/wire.cpp. Profiles are only parsed: no
// participant is created.
#include <gtest/gtest.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/attributes/PublisherAttributes.h>
#include <fastrtps/attributes/SubscriberAttributes.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "curb/msgs/wire.hpp"

namespace curb::msgs {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace xml = eprosima::fastrtps::xmlparser;

// Loads one profile file alone (profiles are process-wide: the previous file is forgotten).
fdds::DomainParticipantQos LoadParticipant(const std::string& file) {
  xml::XMLProfileManager::DeleteInstance();
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  EXPECT_EQ(factory->load_XML_profiles_file(std::string(CURB_SOURCE_DIR) + "/" + file), ReturnCode_t::RETCODE_OK);
  fdds::DomainParticipantQos qos;
  EXPECT_EQ(factory->get_participant_qos_from_profile(kParticipantProfile, qos), ReturnCode_t::RETCODE_OK);
  return qos;
}

bool AllLoopback(const eprosima::fastrtps::rtps::LocatorList_t& list) {
  for (const auto& l : list) {
    if (l.address[12] != 127 || l.address[13] != 0 || l.address[14] != 0 || l.address[15] != 1) return false;
  }
  return true;
}

TEST(Profiles, LoopbackProfileStaysOnThisHost) {
  const fdds::DomainParticipantQos qos = LoadParticipant("config/fastdds_loopback.xml");
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  // UDPv4 on 127.0.0.1 alone: no shared memory (it does not survive a SIGKILLed peer, see
  // docs/service.md), no builtin transports.
  ASSERT_EQ(qos.transport().user_transports.size(), 1u);
  auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(
      qos.transport().user_transports.front());
  ASSERT_NE(udp, nullptr);
  EXPECT_EQ(udp->interfaceWhiteList, std::vector<std::string>{"127.0.0.1"});
  const auto& b = qos.wire_protocol().builtin;
  EXPECT_TRUE(b.metatrafficMulticastLocatorList.empty());
  EXPECT_FALSE(b.metatrafficUnicastLocatorList.empty());
  EXPECT_TRUE(AllLoopback(b.metatrafficUnicastLocatorList));
  ASSERT_FALSE(b.initialPeersList.empty());
  EXPECT_TRUE(AllLoopback(b.initialPeersList));
  EXPECT_TRUE(qos.wire_protocol().default_multicast_locator_list.empty());
  // User data locators come from the transport (UDPv4 on the whitelisted 127.0.0.1).
  EXPECT_TRUE(qos.wire_protocol().default_unicast_locator_list.empty());
}

TEST(Profiles, EndpointQosEqualsTheWireContract) {
  for (const char* file :
       {"config/fastdds_loopback.xml", "config/fastdds_production.xml", "config/fastdds_discovery_client.xml",
        "config/fastdds_local.xml"}) {
    SCOPED_TRACE(file);
    LoadParticipant(file);
    for (const EndpointInfo& e : Endpoints()) {
      SCOPED_TRACE(e.topic);
      eprosima::fastrtps::PublisherAttributes w;
      ASSERT_EQ(xml::XMLProfileManager::fillPublisherAttributes(std::string(e.profile) + "_writer", w, false),
                xml::XMLP_ret::XML_OK);
      EXPECT_EQ(w.qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS, e.reliable);
      EXPECT_EQ(w.qos.m_durability.kind == fdds::TRANSIENT_LOCAL_DURABILITY_QOS, e.transient_local);
      EXPECT_EQ(w.topic.historyQos.kind, fdds::KEEP_LAST_HISTORY_QOS);
      EXPECT_EQ(w.topic.historyQos.depth, e.depth);
      eprosima::fastrtps::SubscriberAttributes r;
      ASSERT_EQ(xml::XMLProfileManager::fillSubscriberAttributes(std::string(e.profile) + "_reader", r, false),
                xml::XMLP_ret::XML_OK);
      EXPECT_EQ(r.qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS, e.reliable && !e.reader_best_effort);
      EXPECT_EQ(r.qos.m_durability.kind == fdds::TRANSIENT_LOCAL_DURABILITY_QOS, e.transient_local);
      EXPECT_EQ(r.topic.historyQos.depth, e.depth);
    }
  }
}

}  // namespace
}  // namespace curb::msgs
