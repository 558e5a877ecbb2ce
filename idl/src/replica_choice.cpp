#include "curb/msgs/replica_choice.hpp"

#include <string_view>

#include "curb/core/hash.hpp"

namespace curb::msgs {
namespace rtps = eprosima::fastrtps::rtps;

rtps::SequenceNumber_t ReplicaTag(const rtps::GuidPrefix_t& replica) {
  const std::uint64_t h = Fnv1a64(std::string_view(reinterpret_cast<const char*>(replica.value), 12));
  // high in 1..2^31-1: never unknown() (-1, 0) nor zero.
  const std::int32_t high = static_cast<std::int32_t>((h >> 32) & 0x7fffffffU) | 1;
  return rtps::SequenceNumber_t(high, static_cast<std::uint32_t>(h));
}

bool IsForReplica(const rtps::SampleIdentity& related, const rtps::GUID_t& request_reader) {
  const rtps::SequenceNumber_t& tag = related.sequence_number();
  if (tag == rtps::SequenceNumber_t::unknown() || tag == rtps::SequenceNumber_t()) return true;
  return tag == ReplicaTag(request_reader.guidPrefix);
}

rtps::GuidPrefix_t RendezvousChoice(const rtps::GUID_t& requester, const std::vector<rtps::GuidPrefix_t>& replicas) {
  const std::string_view who(reinterpret_cast<const char*>(requester.guidPrefix.value), 12);
  const std::string_view entity(reinterpret_cast<const char*>(requester.entityId.value), 4);
  const std::uint64_t seed = Fnv1a64(entity, Fnv1a64(who));
  rtps::GuidPrefix_t best = replicas.front();
  std::uint64_t best_weight = 0;
  bool first = true;
  for (const rtps::GuidPrefix_t& r : replicas) {
    const std::uint64_t w = Fnv1a64(std::string_view(reinterpret_cast<const char*>(r.value), 12), seed);
    if (first || w > best_weight || (w == best_weight && r < best)) {
      best = r;
      best_weight = w;
      first = false;
    }
  }
  return best;
}

}  // namespace curb::msgs
