// A requester written the way rmw_fastrtps writes a ROS 2 service client (plain Fast DDS, no
// Curb client code): two clients in one participant, each with its own request writer and
// reply reader on the ROS 2 topics, each request carrying its reply reader's GUID in
// related_sample_identity (rmw_fastrtps_shared_cpp/src/rmw_request.cpp), each reader keeping a
// reply only when its related GUID is that reader or its writer (custom_client_info.hpp). curbd
// must answer every request to the reader it names, after that very reader has matched.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <condition_variable>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/common/WriteParams.h>
#include <map>
#include <mutex>
#include <thread>

#include "curb/msgs/convert.hpp"
#include "curb/msgs/wire.hpp"
#include "curb/planner/rule_based_oracle.hpp"
#include "curb/road/road_model.hpp"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curbd_process.hpp"

namespace curb {
namespace {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using namespace std::chrono_literals;
using Request = curb_msgs::srv::dds_::CheckTrajectories_Request_;
using Response = curb_msgs::srv::dds_::CheckTrajectories_Response_;

constexpr int kDomain = 131;

// One ROS 2-style service client inside a shared participant.
struct RosStyleClient {
  fdds::DataWriter* writer = nullptr;
  fdds::DataReader* reader = nullptr;
  // Replies this client kept (by the request sequence number they name) and the ones it dropped
  // as not its own.
  std::mutex mu;
  std::condition_variable cv;
  std::map<rtps::SequenceNumber_t, Response> kept;
  std::map<rtps::SequenceNumber_t, rtps::GUID_t> kept_addressed_to;
  int dropped = 0;

  void Take() {
    Response r;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&r, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      const rtps::GUID_t& to = info.related_sample_identity.writer_guid();
      std::lock_guard<std::mutex> lock(mu);
      if (to == reader->guid() || to == writer->guid()) {
        kept[info.related_sample_identity.sequence_number()] = r;
        kept_addressed_to[info.related_sample_identity.sequence_number()] = to;
      } else {
        ++dropped;
      }
      cv.notify_all();
    }
  }

  bool WaitKept(std::size_t n, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(mu);
    return cv.wait_for(lock, timeout, [&] { return kept.size() >= n; });
  }
};

class TakeOnData : public fdds::DataReaderListener {
 public:
  explicit TakeOnData(RosStyleClient* client) : client_(client) {}
  void on_data_available(fdds::DataReader*) override { client_->Take(); }

 private:
  RosStyleClient* client_;
};

template <typename Entity, typename Status>
bool WaitFor(Entity* e, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  Status s;
  while (std::chrono::steady_clock::now() < until) {
    if constexpr (std::is_same_v<Status, fdds::PublicationMatchedStatus>) {
      e->get_publication_matched_status(s);
    } else {
      e->get_subscription_matched_status(s);
    }
    if (s.current_count > 0) return true;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

TEST(RmwFastrtpsRequester, TwoClientsInOneParticipantEachGetTheirOwnRepliesAfterTheirReaderMatched) {
  auto cases = testing::LoadSceneCases(6);
  ASSERT_TRUE(cases.ok()) << cases.status().ToString();
  // Twelve requests arrive at once: every one must be computed (no admission by expected wait).
  auto server = testing::CurbdProcess::Start(
      kDomain, testing::WriteTempFile("curbd_rmw_requester.yaml", testing::CurbdConfigWith({{"shed_wait_factor", "0"}})));
  ASSERT_TRUE(server.ok()) << server.status().ToString();

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  ASSERT_EQ(factory->load_XML_profiles_file(testing::LoopbackProfile()), ReturnCode_t::RETCODE_OK);
  fdds::DomainParticipantQos pqos;
  ASSERT_EQ(factory->get_participant_qos_from_profile(msgs::kParticipantProfile, pqos), ReturnCode_t::RETCODE_OK);
  pqos.name("ros2_style_node");
  fdds::DomainParticipant* participant = factory->create_participant(kDomain, pqos);
  ASSERT_NE(participant, nullptr);
  fdds::TypeSupport request_type(new curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType());
  fdds::TypeSupport response_type(new curb_msgs::srv::dds_::CheckTrajectories_Response_PubSubType());
  for (auto* t : {&request_type, &response_type}) {
    (*t)->auto_fill_type_information(false);
    (*t)->auto_fill_type_object(false);
  }
  const msgs::EndpointInfo& req_info = msgs::Info(msgs::Endpoint::kCheckRequest);
  const msgs::EndpointInfo& rep_info = msgs::Info(msgs::Endpoint::kCheckReply);
  ASSERT_EQ(participant->register_type(request_type, req_info.type_name), ReturnCode_t::RETCODE_OK);
  ASSERT_EQ(participant->register_type(response_type, rep_info.type_name), ReturnCode_t::RETCODE_OK);
  fdds::Topic* req_topic = participant->create_topic(req_info.topic, req_info.type_name, fdds::TOPIC_QOS_DEFAULT);
  fdds::Topic* rep_topic = participant->create_topic(rep_info.topic, rep_info.type_name, fdds::TOPIC_QOS_DEFAULT);
  ASSERT_NE(req_topic, nullptr);
  ASSERT_NE(rep_topic, nullptr);
  fdds::Publisher* publisher = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::Subscriber* subscriber = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  // rmw_fastrtps's service defaults: reliable, volatile, keep last.
  fdds::DataWriterQos wqos = publisher->get_default_datawriter_qos();
  wqos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  wqos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  wqos.history().depth = 10;
  wqos.endpoint().history_memory_policy = rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  wqos.data_sharing().off();
  fdds::DataReaderQos rqos = subscriber->get_default_datareader_qos();
  rqos.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  rqos.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
  rqos.history().depth = 10;
  rqos.endpoint().history_memory_policy = rtps::DYNAMIC_REUSABLE_MEMORY_MODE;
  rqos.data_sharing().off();

  RosStyleClient a, b;
  TakeOnData a_listener(&a), b_listener(&b);
  a.writer = publisher->create_datawriter(req_topic, wqos);
  a.reader = subscriber->create_datareader(rep_topic, rqos, &a_listener);
  b.writer = publisher->create_datawriter(req_topic, wqos);
  ASSERT_TRUE(a.writer && a.reader && b.writer);
  ASSERT_TRUE((WaitFor<fdds::DataWriter, fdds::PublicationMatchedStatus>(a.writer, 10s))) << server->Log();
  ASSERT_TRUE((WaitFor<fdds::DataReader, fdds::SubscriptionMatchedStatus>(a.reader, 10s))) << server->Log();
  ASSERT_TRUE((WaitFor<fdds::DataWriter, fdds::PublicationMatchedStatus>(b.writer, 10s))) << server->Log();

  auto cfg = LoadRuleBasedConfig(std::string(CURB_SOURCE_DIR) + "/config/rule_based.yaml");
  ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
  auto oracle = RuleBasedOracle::Create(*cfg);
  ASSERT_TRUE(oracle.ok());
  RuleBasedOracle& local = *oracle;
  std::map<rtps::SequenceNumber_t, std::vector<TrajectoryVerdict>> expected_a, expected_b;
  auto send = [&](RosStyleClient& c, const testing::SceneCase& sc, int k,
                  std::map<rtps::SequenceNumber_t, std::vector<TrajectoryVerdict>>& expected) {
    Request req;
    req.request_id("ros2_style_" + std::to_string(k));
    msgs::ToWire(sc.scene, &req.scene());
    msgs::ToWire(sc.candidates, &req.candidates());
    req.deadline(msgs::TimeToWire(std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch() + 5s).count()));
    rtps::WriteParams wp;
    wp.related_sample_identity().writer_guid(c.reader->guid());
    ASSERT_TRUE(c.writer->write(&req, wp));
    auto road = RoadModel::Create(sc.scene.road);
    auto v = local.Check(sc.scene, *road, sc.candidates, CheckOptions{});
    ASSERT_TRUE(v.ok());
    expected[wp.sample_identity().sequence_number()] = *v;
  };
  // Client b's reply reader is announced only after b's first request has reached curbd (the
  // discovery race rmw_fastrtps's __rmw_send_response works around): curbd must hold that reply
  // until b's reader, not merely a reader of the same participant (a's), has matched. The reader
  // is created disabled (its GUID is fixed at creation) and enabled 300 ms later.
  fdds::SubscriberQos late_qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  late_qos.entity_factory().autoenable_created_entities = false;
  fdds::Subscriber* late_subscriber = participant->create_subscriber(late_qos);
  ASSERT_NE(late_subscriber, nullptr);
  b.reader = late_subscriber->create_datareader(rep_topic, rqos, &b_listener);
  ASSERT_NE(b.reader, nullptr);
  ASSERT_NE(b.reader->guid(), rtps::GUID_t::unknown());
  send(b, (*cases)[0], 0, expected_b);
  std::this_thread::sleep_for(300ms);
  ASSERT_EQ(b.reader->enable(), ReturnCode_t::RETCODE_OK);
  for (int k = 1; k < 6; ++k) {
    send(a, (*cases)[static_cast<size_t>(k)], k, expected_a);
    send(b, (*cases)[static_cast<size_t>(k)], 10 + k, expected_b);
  }
  EXPECT_TRUE(a.WaitKept(expected_a.size(), 10s)) << server->Log();
  EXPECT_TRUE(b.WaitKept(expected_b.size(), 10s)) << server->Log();

  auto check = [](RosStyleClient& c, const std::map<rtps::SequenceNumber_t, std::vector<TrajectoryVerdict>>& expected,
                  const char* name) {
    std::lock_guard<std::mutex> lock(c.mu);
    EXPECT_EQ(c.kept.size(), expected.size()) << name;
    for (const auto& [seq, verdicts] : expected) {
      auto it = c.kept.find(seq);
      ASSERT_NE(it, c.kept.end()) << name << " got no reply to request " << seq;
      // The main mapping: the reply names the reader, not the request writer.
      EXPECT_EQ(c.kept_addressed_to[seq], c.reader->guid()) << name;
      const Status status = msgs::FromWire(it->second.status());
      EXPECT_EQ(status.code(), StatusCode::kOk) << name << ": " << status.ToString();
      std::vector<TrajectoryVerdict> got;
      ASSERT_TRUE(msgs::FromWire(it->second.verdicts(), "verdicts", &got).ok());
      ASSERT_EQ(got.size(), verdicts.size());
      for (size_t j = 0; j < got.size(); ++j) {
        EXPECT_EQ(got[j].is_valid, verdicts[j].is_valid) << name << " candidate " << j;
        EXPECT_EQ(got[j].first_violation_index, verdicts[j].first_violation_index) << name << " candidate " << j;
      }
    }
  };
  check(a, expected_a, "client a");
  check(b, expected_b, "client b");
  // Plain readers (no content filter, as rmw_fastrtps creates them) also receive the other
  // client's replies, which the rmw_fastrtps rule drops: a's reader, matched throughout, saw
  // every one of b's. b holding its own reply does not mean a's copy has arrived yet: wait for
  // it (up to 5 s), then no more may come.
  const auto dropped_by_a = [&] {
    std::lock_guard<std::mutex> lock(a.mu);
    return a.dropped;
  };
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (dropped_by_a() < static_cast<int>(expected_b.size()) && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(10ms);
  }
  std::this_thread::sleep_for(200ms);
  EXPECT_EQ(dropped_by_a(), static_cast<int>(expected_b.size()));
  participant->delete_contained_entities();
  factory->delete_participant(participant);
  EXPECT_EQ(server->Stop(SIGTERM), 0) << server->Log();
}

}  // namespace
}  // namespace curb
