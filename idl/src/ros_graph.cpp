#include "curb/msgs/ros_graph.hpp"

#include <cstring>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/rtps/common/EntityId_t.hpp>

#include "curb/msgs/participant.hpp"

namespace curb::msgs {

namespace {

constexpr std::size_t kMaxNameBytes = 256;  // string<=256 in NodeEntitiesInfo.msg
constexpr std::uint32_t kMaxNodes = 64;
constexpr std::uint32_t kMaxGids = 4096;

class Writer {
 public:
  Writer() { bytes_ = {0x00, 0x01, 0x00, 0x00}; }  // plain CDR, little endian
  void Align(std::size_t n) {
    while ((bytes_.size() - 4) % n != 0) bytes_.push_back(0);
  }
  void U32(std::uint32_t v) {
    Align(4);
    for (int i = 0; i < 4; ++i) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void String(const std::string& s) {
    U32(static_cast<std::uint32_t>(s.size() + 1));
    bytes_.insert(bytes_.end(), s.begin(), s.end());
    bytes_.push_back(0);
  }
  void Gid(const Guid16& g, std::size_t size) {
    bytes_.insert(bytes_.end(), g.begin(), g.end());
    for (std::size_t i = g.size(); i < size; ++i) bytes_.push_back(0);
  }
  std::vector<std::uint8_t> Take() { return std::move(bytes_); }

 private:
  std::vector<std::uint8_t> bytes_;
};

class Reader {
 public:
  explicit Reader(const std::vector<std::uint8_t>& b) : b_(b) {}
  Status Header() {
    if (b_.size() < 4 || b_[0] != 0 || b_[1] != 1) {
      return InvalidArgumentError("ParticipantEntitiesInfo: not a little-endian plain CDR sample");
    }
    pos_ = 4;
    return Status::Ok();
  }
  Status U32(const std::string& field, std::uint32_t* v) {
    while ((pos_ - 4) % 4 != 0) ++pos_;
    if (pos_ + 4 > b_.size()) return End(field);
    *v = 0;
    for (int i = 0; i < 4; ++i) *v |= static_cast<std::uint32_t>(b_[pos_ + static_cast<std::size_t>(i)]) << (8 * i);
    pos_ += 4;
    return Status::Ok();
  }
  Status String(const std::string& field, std::string* s) {
    std::uint32_t n = 0;
    CURB_RETURN_IF_ERROR(U32(field, &n));
    if (n == 0 || n > kMaxNameBytes + 1) {
      return InvalidArgumentError(field + ": length " + std::to_string(n) + " is not 1..257");
    }
    if (pos_ + n > b_.size()) return End(field);
    if (b_[pos_ + n - 1] != 0) return InvalidArgumentError(field + ": not NUL-terminated");
    s->assign(reinterpret_cast<const char*>(b_.data() + pos_), n - 1);
    pos_ += n;
    return Status::Ok();
  }
  Status Gid(const std::string& field, std::size_t size, Guid16* g) {
    if (pos_ + size > b_.size()) return End(field);
    std::memcpy(g->data(), b_.data() + pos_, g->size());
    for (std::size_t i = g->size(); i < size; ++i) {
      if (b_[pos_ + i] != 0) return InvalidArgumentError(field + ": byte " + std::to_string(i) + " is not 0");
    }
    pos_ += size;
    return Status::Ok();
  }
  Status Gids(const std::string& field, std::size_t size, std::vector<Guid16>* out) {
    std::uint32_t n = 0;
    CURB_RETURN_IF_ERROR(U32(field, &n));
    if (n > kMaxGids) return InvalidArgumentError(field + ": " + std::to_string(n) + " GIDs (at most 4096)");
    out->resize(n);
    for (std::uint32_t i = 0; i < n; ++i) {
      CURB_RETURN_IF_ERROR(Gid(field + "[" + std::to_string(i) + "]", size, &(*out)[i]));
    }
    return Status::Ok();
  }
  // The end of the sample, allowing the up to 3 bytes of padding a serializer may add.
  bool AtEnd() const { return pos_ <= b_.size() && b_.size() - pos_ < 4; }

 private:
  Status End(const std::string& field) const {
    return InvalidArgumentError(field + ": the sample ends at byte " + std::to_string(b_.size()));
  }
  const std::vector<std::uint8_t>& b_;
  std::size_t pos_ = 0;
};

Status CheckName(const std::string& what, const std::string& s) {
  if (s.empty() || s.size() > kMaxNameBytes) {
    return InvalidArgumentError(what + ": '" + s + "' must have 1..256 bytes");
  }
  return Status::Ok();
}

}  // namespace

Result<RosDistribution> ParseRosDistribution(const std::string& text, const std::string& field) {
  if (text == "humble") return RosDistribution::kHumble;
  if (text == "iron") return RosDistribution::kIron;
  if (text == "jazzy") return RosDistribution::kJazzy;
  return InvalidArgumentError(field + ": '" + text + "' is not humble, iron or jazzy");
}

std::string RosDistributionName(RosDistribution distribution) {
  switch (distribution) {
    case RosDistribution::kHumble:
      return "humble";
    case RosDistribution::kIron:
      return "iron";
    case RosDistribution::kJazzy:
      return "jazzy";
  }
  return "humble";
}

std::size_t GidBytes(RosDistribution distribution) { return distribution == RosDistribution::kHumble ? 24 : 16; }

Result<std::vector<std::uint8_t>> SerializeParticipantEntitiesInfo(RosDistribution distribution,
                                                                   const Guid16& participant,
                                                                   const std::vector<RosNodeEntities>& nodes) {
  const std::size_t gid = GidBytes(distribution);
  Writer w;
  w.Gid(participant, gid);
  w.U32(static_cast<std::uint32_t>(nodes.size()));
  for (const RosNodeEntities& node : nodes) {
    CURB_RETURN_IF_ERROR(CheckName("node_namespace", node.node_namespace));
    CURB_RETURN_IF_ERROR(CheckName("node_name", node.node_name));
    w.String(node.node_namespace);
    w.String(node.node_name);
    w.U32(static_cast<std::uint32_t>(node.readers.size()));
    for (const Guid16& g : node.readers) w.Gid(g, gid);
    w.U32(static_cast<std::uint32_t>(node.writers.size()));
    for (const Guid16& g : node.writers) w.Gid(g, gid);
  }
  return w.Take();
}

Result<std::pair<Guid16, std::vector<RosNodeEntities>>> ParseParticipantEntitiesInfo(
    RosDistribution distribution, const std::vector<std::uint8_t>& bytes) {
  const std::size_t gid = GidBytes(distribution);
  Reader r(bytes);
  CURB_RETURN_IF_ERROR(r.Header());
  std::pair<Guid16, std::vector<RosNodeEntities>> out;
  CURB_RETURN_IF_ERROR(r.Gid("gid", gid, &out.first));
  std::uint32_t n = 0;
  CURB_RETURN_IF_ERROR(r.U32("node_entities_info_seq", &n));
  if (n > kMaxNodes) return InvalidArgumentError("node_entities_info_seq: " + std::to_string(n) + " nodes (at most 64)");
  out.second.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::string f = "node_entities_info_seq[" + std::to_string(i) + "]";
    RosNodeEntities& node = out.second[i];
    CURB_RETURN_IF_ERROR(r.String(f + ".node_namespace", &node.node_namespace));
    CURB_RETURN_IF_ERROR(r.String(f + ".node_name", &node.node_name));
    CURB_RETURN_IF_ERROR(r.Gids(f + ".reader_gid_seq", gid, &node.readers));
    CURB_RETURN_IF_ERROR(r.Gids(f + ".writer_gid_seq", gid, &node.writers));
  }
  if (!r.AtEnd()) return InvalidArgumentError("ParticipantEntitiesInfo: bytes after the last node");
  return out;
}

namespace {

Guid16 ToGuid16(const eprosima::fastrtps::rtps::GUID_t& g) {
  Guid16 out{};
  std::memcpy(out.data(), g.guidPrefix.value, 12);
  std::memcpy(out.data() + 12, g.entityId.value, 4);
  return out;
}

}  // namespace

Result<eprosima::fastdds::dds::DataWriter*> AnnounceRosNode(
    Participant& participant, RosDistribution distribution, const std::string& node_namespace,
    const std::string& node_name, const std::vector<eprosima::fastdds::dds::DataReader*>& readers,
    const std::vector<eprosima::fastdds::dds::DataWriter*>& writers) {
  if (readers.empty() && writers.empty()) return InvalidArgumentError("AnnounceRosNode: a node without entities");
  RosNodeEntities node;
  node.node_namespace = node_namespace;
  node.node_name = node_name;
  for (auto* r : readers) node.readers.push_back(ToGuid16(r->guid()));
  for (auto* w : writers) node.writers.push_back(ToGuid16(w->guid()));
  eprosima::fastrtps::rtps::GUID_t participant_guid;
  participant_guid.guidPrefix = readers.empty() ? writers.front()->guid().guidPrefix : readers.front()->guid().guidPrefix;
  participant_guid.entityId = eprosima::fastrtps::rtps::c_EntityId_RTPSParticipant;
  CURB_ASSIGN_OR_RETURN(std::vector<std::uint8_t> sample,
                        SerializeParticipantEntitiesInfo(distribution, ToGuid16(participant_guid), {node}));
  CURB_ASSIGN_OR_RETURN(eprosima::fastdds::dds::DataWriter * writer,
                        participant.CreateSerializedWriter(kRosDiscoveryInfoTopic, kParticipantEntitiesInfoType,
                                                           /*transient_local=*/true));
  if (!writer->write(&sample)) return UnavailableError(std::string(kRosDiscoveryInfoTopic) + ": write failed");
  return writer;
}

}  // namespace curb::msgs
