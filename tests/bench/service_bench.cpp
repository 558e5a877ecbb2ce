// curbd service benchmark on loopback (config/fastdds_loopback.xml; SHM + 127.0.0.1):
//  1. check_trajectories round trip, 91 candidates x 11 poses (the planner's candidates at the
//     grid slices t = 0, 0.5, ..., 5 s), p50/p99, per backend (rule_based always; learned and
//     learned_dense when --model DIR holds a model);
//  2. scene-to-mask latency (publish on rt/curb/scene -> DrivableArea received) and the sustained
//     mask rate when scenes are published faster than curbd computes them (latest wins);
//  3. a raw Fast DDS ping-pong of the same byte size as the check request (an echo process, no
//     curbd), the transport's floor.
// Prints a table; --json FILE writes the numbers.
//
//   curb_bench_service [--model models/default] [--requests 300] [--json out.json] [--domain 140]
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "curb/client/client.hpp"
#include "curb/msgs/convert.hpp"
#include "curb_msgs/srv/CheckTrajectoriesPubSubTypes.h"
#include "curbd_process.hpp"
#include "nav_msgs/msg/OccupancyGridPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

struct Stats {
  double p50_ms = 0, p99_ms = 0, mean_ms = 0;
  int n = 0;
};

Stats Summarise(std::vector<double> ms) {
  Stats s;
  if (ms.empty()) return s;
  std::sort(ms.begin(), ms.end());
  s.n = static_cast<int>(ms.size());
  s.p50_ms = ms[ms.size() / 2];
  s.p99_ms = ms[std::min(ms.size() - 1, static_cast<size_t>(0.99 * ms.size()))];
  double sum = 0;
  for (double v : ms) sum += v;
  s.mean_ms = sum / ms.size();
  return s;
}

// The candidates at the grid slice times: every 5th point of the 0.1 s trajectories.
std::vector<curb::Trajectory> AtSlices(const std::vector<curb::Trajectory>& in) {
  std::vector<curb::Trajectory> out;
  for (const auto& t : in) {
    curb::Trajectory s;
    for (size_t i = 0; i < t.points.size(); i += 5) s.points.push_back(t.points[i]);
    out.push_back(s);
  }
  return out;
}

size_t CheckRequestBytes(const curb::Scene& scene, const std::vector<curb::Trajectory>& candidates) {
  curb_msgs::srv::dds_::CheckTrajectories_Request_ req;
  req.request_id("bench");
  curb::msgs::ToWire(scene, &req.scene());
  curb::msgs::ToWire(candidates, &req.candidates());
  curb_msgs::srv::dds_::CheckTrajectories_Request_PubSubType type;
  return type.getSerializedSizeProvider(&req)();
}

// ---- raw ping-pong -----------------------------------------------------------------------

struct RawEndpoints {
  fdds::DomainParticipant* participant = nullptr;
  fdds::DataWriter* writer = nullptr;
  fdds::DataReader* reader = nullptr;
};

// A participant with a reliable writer on `out_topic` and reader on `in_topic` (OccupancyGrid as
// the carrier of `bytes` payload bytes), QoS like curbd's service endpoints.
RawEndpoints MakeRaw(int domain, const std::string& out_topic, const std::string& in_topic,
                     fdds::DataReaderListener* listener) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  factory->load_XML_profiles_file(curb::testing::LoopbackProfile());
  fdds::DomainParticipantQos pqos;
  factory->get_participant_qos_from_profile("curb_participant", pqos);
  RawEndpoints e;
  e.participant = factory->create_participant(domain, pqos);
  fdds::TypeSupport type(new nav_msgs::msg::dds_::OccupancyGrid_PubSubType());
  type->auto_fill_type_information(false);
  type->auto_fill_type_object(false);
  e.participant->register_type(type);
  auto* out = e.participant->create_topic(out_topic, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* in = e.participant->create_topic(in_topic, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* pub = e.participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  auto* sub = e.participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::DataWriterQos wq;
  pub->get_datawriter_qos_from_profile("curb_service_request_writer", wq);
  fdds::DataReaderQos rq;
  sub->get_datareader_qos_from_profile("curb_service_request_reader", rq);
  e.writer = pub->create_datawriter(out, wq);
  e.reader = sub->create_datareader(in, rq, listener);
  return e;
}

class Echo : public fdds::DataReaderListener {
 public:
  fdds::DataWriter* writer = nullptr;
  void on_data_available(fdds::DataReader* r) override {
    nav_msgs::msg::dds_::OccupancyGrid_ msg;
    fdds::SampleInfo info;
    while (r->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) writer->write(&msg);
    }
  }
};

class Pong : public fdds::DataReaderListener {
 public:
  std::mutex mu;
  std::condition_variable cv;
  int received = 0;
  void on_data_available(fdds::DataReader* r) override {
    nav_msgs::msg::dds_::OccupancyGrid_ msg;
    fdds::SampleInfo info;
    while (r->take_next_sample(&msg, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lock(mu);
      ++received;
      cv.notify_all();
    }
  }
};

// Runs the echo in a child process (a separate process, as curbd is). Returns its pid.
pid_t StartEchoProcess(int domain) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  Echo echo;
  RawEndpoints e = MakeRaw(domain, "bench/pong", "bench/ping", &echo);
  echo.writer = e.writer;
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &s, nullptr);
  int sig = 0;
  sigwait(&s, &sig);
  e.reader->set_listener(nullptr);
  e.participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(e.participant);
  _exit(0);
}

Stats RawPingPong(int domain, size_t bytes, int n) {
  const pid_t echo = StartEchoProcess(domain);
  Pong pong;
  RawEndpoints e = MakeRaw(domain, "bench/ping", "bench/pong", &pong);
  // Wait for both directions, then warm up.
  for (int i = 0; i < 1000; ++i) {
    fdds::PublicationMatchedStatus pm;
    fdds::SubscriptionMatchedStatus sm;
    e.writer->get_publication_matched_status(pm);
    e.reader->get_subscription_matched_status(sm);
    if (pm.current_count > 0 && sm.current_count > 0) break;
    std::this_thread::sleep_for(10ms);
  }
  std::this_thread::sleep_for(300ms);
  nav_msgs::msg::dds_::OccupancyGrid_ msg;
  msg.data().resize(bytes);
  std::vector<double> ms;
  for (int i = 0; i < n + 20; ++i) {
    const auto t0 = Clock::now();
    int target;
    {
      std::lock_guard<std::mutex> lock(pong.mu);
      target = pong.received + 1;
    }
    e.writer->write(&msg);
    std::unique_lock<std::mutex> lock(pong.mu);
    if (!pong.cv.wait_for(lock, 2s, [&] { return pong.received >= target; })) continue;
    if (i >= 20) ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  e.reader->set_listener(nullptr);
  e.participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(e.participant);
  kill(echo, SIGTERM);
  int status = 0;
  waitpid(echo, &status, 0);
  return Summarise(ms);
}

// ---- curbd ---------------------------------------------------------------------------------

struct BackendResult {
  std::string backend;
  Stats check;
  Stats scene_to_mask;
  double sustained_masks_per_s = 0;
  double published_per_s = 0;
  std::string error;
};

BackendResult RunBackend(const std::string& backend, const std::string& model_dir, int domain,
                         const std::vector<curb::testing::SceneCase>& cases, int requests) {
  BackendResult r;
  r.backend = backend;
  std::vector<std::string> extra = {"--backend", backend};
  if (backend != "rule_based") extra.insert(extra.end(), {"--model-dir", model_dir});
  auto server = curb::testing::CurbdProcess::Start(domain, "config/curbd.yaml", extra);
  if (!server.ok()) {
    r.error = server.status().ToString();
    return r;
  }
  curb::client::ClientOptions o;
  o.domain_id = domain;
  o.profile_file = curb::testing::LoopbackProfile();
  auto client = curb::client::Client::Create(o);
  if (!client.ok()) {
    r.error = client.status().ToString();
    return r;
  }
  bool up = false;
  for (int i = 0; i < 60 && !up && server->Running(); ++i) up = (*client)->WaitForServer(1s).ok();
  if (!up) {
    r.error = "curbd did not come up: " + server->Log();
    return r;
  }
  std::vector<std::vector<curb::Trajectory>> sliced;
  for (const auto& c : cases) sliced.push_back(AtSlices(c.candidates));
  // 1. check round trip.
  // At most `requests` requests and about 20 s per backend (learned_dense checks take ~1 s).
  std::vector<double> ms;
  const auto budget_end = Clock::now() + 20s;
  for (int i = 0; i < requests + 10 && Clock::now() < budget_end; ++i) {
    const size_t k = static_cast<size_t>(i) % cases.size();
    auto reply = (*client)->Check(cases[k].scene, sliced[k], 5s);
    if (!reply.ok()) {
      r.error = reply.status().ToString();
      break;
    }
    if (i >= 3) ms.push_back(reply->round_trip_s * 1e3);
  }
  r.check = Summarise(ms);
  // 2. scene -> mask latency, one scene at a time.
  std::mutex mu;
  std::condition_variable cv;
  int masks = 0;
  auto sub = (*client)->SubscribeDrivableArea([&](const curb::DrivableMask&) {
    std::lock_guard<std::mutex> lock(mu);
    ++masks;
    cv.notify_all();
  });
  std::vector<double> lat;
  const auto mask_budget_end = Clock::now() + 10s;
  for (int i = 0; i < std::min(100, requests) && Clock::now() < mask_budget_end; ++i) {
    const auto& c = cases[static_cast<size_t>(i) % cases.size()];
    int target;
    {
      std::lock_guard<std::mutex> lock(mu);
      target = masks + 1;
    }
    const auto t0 = Clock::now();
    if (!(*client)->PublishScene(c.scene).ok()) continue;
    std::unique_lock<std::mutex> lock(mu);
    if (cv.wait_for(lock, 5s, [&] { return masks >= target; })) {
      lat.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
  }
  r.scene_to_mask = Summarise(lat);
  // 3. sustained rate: publish at 500 Hz for 3 s; count masks.
  int start_masks;
  {
    std::lock_guard<std::mutex> lock(mu);
    start_masks = masks;
  }
  const auto t0 = Clock::now();
  int published = 0;
  auto next = t0;
  while (Clock::now() - t0 < 3s) {
    if (!(*client)->PublishScene(cases[static_cast<size_t>(published) % cases.size()].scene).ok()) break;
    ++published;
    next += 2ms;
    std::this_thread::sleep_until(next);
  }
  std::this_thread::sleep_for(200ms);
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  {
    std::lock_guard<std::mutex> lock(mu);
    r.sustained_masks_per_s = (masks - start_masks) / secs;
  }
  r.published_per_s = published / 3.0;
  client->reset();
  server->Stop(SIGTERM);
  return r;
}

void PrintStats(const char* name, const Stats& s) {
  std::printf("  %-44s p50 %8.3f ms   p99 %8.3f ms   mean %8.3f ms   (n = %d)\n", name, s.p50_ms, s.p99_ms,
              s.mean_ms, s.n);
}

void JsonStats(std::ofstream& j, const char* name, const Stats& s) {
  j << "\"" << name << "\": {\"p50_ms\": " << s.p50_ms << ", \"p99_ms\": " << s.p99_ms << ", \"mean_ms\": " << s.mean_ms
    << ", \"n\": " << s.n << "}";
}

}  // namespace

int main(int argc, char** argv) {
  std::string model_dir = std::string(CURB_SOURCE_DIR) + "/models/default";
  std::string json;
  int requests = 300;
  int domain = 140;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--model" && i + 1 < argc) model_dir = argv[++i];
    else if (a == "--json" && i + 1 < argc) json = argv[++i];
    else if (a == "--requests" && i + 1 < argc) requests = std::max(10, std::atoi(argv[++i]));
    else if (a == "--domain" && i + 1 < argc) domain = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: curb_bench_service [--model DIR] [--requests N] [--json FILE] [--domain N]\n");
      return 2;
    }
  }
  // The echo child is forked before any DDS entity exists in this process.
  auto cases = curb::testing::LoadSceneCases(60);
  if (!cases.ok()) {
    std::fprintf(stderr, "curb_bench_service: %s\n", cases.status().ToString().c_str());
    return 1;
  }
  const std::vector<curb::Trajectory> sliced = AtSlices(cases->front().candidates);
  const size_t bytes = CheckRequestBytes(cases->front().scene, sliced);
  const Stats raw = RawPingPong(domain, bytes, requests);

  std::vector<std::string> backends = {"rule_based"};
  const bool has_model = std::filesystem::exists(model_dir + "/model.yaml");
  if (has_model) {
    backends.push_back("learned");
    backends.push_back("learned_dense");
  }
  std::vector<BackendResult> results;
  for (size_t i = 0; i < backends.size(); ++i) {
    results.push_back(RunBackend(backends[i], model_dir, domain + 1 + static_cast<int>(i), *cases, requests));
  }

  std::printf("curbd service benchmark (loopback profile: SHM + 127.0.0.1), %zu real NGSIM scenes\n", cases->size());
  std::printf("check request: 91 candidates x %zu poses = %zu bytes serialized\n\n", sliced.front().points.size(),
              bytes);
  PrintStats("raw Fast DDS ping-pong, same bytes (echo proc)", raw);
  for (const auto& r : results) {
    std::printf("backend %s%s\n", r.backend.c_str(), r.error.empty() ? "" : (" ERROR: " + r.error).c_str());
    PrintStats("check_trajectories round trip", r.check);
    PrintStats("scene -> drivable area (publish to receive)", r.scene_to_mask);
    std::printf("  %-44s %8.1f masks/s while publishing %.0f scenes/s\n", "sustained mask rate",
                r.sustained_masks_per_s, r.published_per_s);
  }
  if (!has_model) std::printf("(no model in %s: learned backends not measured)\n", model_dir.c_str());
  if (!json.empty()) {
    std::ofstream j(json);
    j << "{\n  \"request_bytes\": " << bytes << ",\n  ";
    JsonStats(j, "raw_ping_pong", raw);
    j << ",\n  \"backends\": [\n";
    for (size_t i = 0; i < results.size(); ++i) {
      const auto& r = results[i];
      j << "    {\"backend\": \"" << r.backend << "\", ";
      JsonStats(j, "check", r.check);
      j << ", ";
      JsonStats(j, "scene_to_mask", r.scene_to_mask);
      j << ", \"sustained_masks_per_s\": " << r.sustained_masks_per_s << ", \"published_per_s\": " << r.published_per_s
        << ", \"error\": \"" << r.error << "\"}" << (i + 1 < results.size() ? "," : "") << "\n";
    }
    j << "  ]\n}\n";
    std::printf("wrote %s\n", json.c_str());
  }
  for (const auto& r : results) {
    if (!r.error.empty()) return 1;
  }
  return 0;
}
