// Requests addressed to one curbd replica: when several curbd replicas serve one partition, each
// curb client chooses one of them (RendezvousChoice over the replicas whose health it receives)
// and only that replica answers its requests, so a request is computed and answered once. Private
// to curbd (server/dds) and the client library (client/client).
//
// The mechanism: a request carries its requester's choice in its related_sample_identity's
// sequence number (ReplicaTag of the chosen replica's GUID prefix; rmw_fastrtps clients leave that
// number unknown, and the GUID beside it still names the reply reader, as rmw_fastrtps's mapping
// wants). Every replica of the partition receives the request; curbd takes it (decoding it, as
// Fast DDS deserializes inside take) and drops it unanswered unless IsForReplica says it is its
// own: untagged requests (ROS 2 clients, other vendors) are answered by every replica, as before.
// A content filter would spare the others the bytes, but in our measurement Fast DDS 2.9 never
// evaluated a custom filter on curbd's (the reader's) side, and its writer-side filtering failed
// on fragmented samples (check requests are) once two filtered readers matched ("Cannot add RTPS
// submessage ... Buffer too small"), hence the check in curbd's code.
#pragma once

#include <fastdds/rtps/common/Guid.h>
#include <fastdds/rtps/common/SampleIdentity.h>

#include <vector>

namespace curb::msgs {

/// The tag a request carries to reach the replica whose participant has GUID prefix `replica`:
/// the FNV-1a 64 of the prefix as a sequence number, never SequenceNumber_t::unknown().
eprosima::fastrtps::rtps::SequenceNumber_t ReplicaTag(const eprosima::fastrtps::rtps::GuidPrefix_t& replica);

/// True when a request whose related_sample_identity is `related` is for the replica of the
/// request reader `request_reader`: untagged (unknown or zero sequence number) or tagged with
/// that reader's participant.
bool IsForReplica(const eprosima::fastrtps::rtps::SampleIdentity& related,
                  const eprosima::fastrtps::rtps::GUID_t& request_reader);

/// The replica `requester` should use among `replicas` (not empty): the one with the highest
/// FNV-1a 64 weight of (requester GUID, replica prefix), rendezvous hashing: clients spread
/// evenly over the replicas, and when a replica goes away only its own clients move.
eprosima::fastrtps::rtps::GuidPrefix_t RendezvousChoice(
    const eprosima::fastrtps::rtps::GUID_t& requester,
    const std::vector<eprosima::fastrtps::rtps::GuidPrefix_t>& replicas);

}  // namespace curb::msgs
