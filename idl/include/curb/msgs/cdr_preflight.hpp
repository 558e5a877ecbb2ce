// The preflight of a raw DDS sample: walks the serialized bytes of one of Curb's wire types
// (XCDR1 / classic CDR, the 4-byte encapsulation header included) exactly as the generated
// deserializer would read them, but allocates nothing. Every sequence count and string length is
// checked against WireLimits and against the bytes left in the sample before the generated code
// sees it, so that a count of 2^31 in a 200-byte sample costs nothing, and a sample that passes
// allocates at most about its own size when it is deserialized.
//
// The layouts follow idl/curb_msgs/{msg,srv}/*.{msg,srv} and idl/ros/*/msg/*.msg field by field;
// tests/unit/msgs/cdr_preflight_test.cpp checks that the walk of every type ends exactly where the
// generated serializer's output ends, so a field added to a .msg without this walk fails there.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "curb/core/status.hpp"
#include "curb/msgs/wire.hpp"
#include "curb/msgs/wire_limits.hpp"

namespace curb::msgs {

/// What a preflight learnt beside its verdict.
struct PreflightInfo {
  /// The request_id of a service request or reply, when the walk got that far ("" otherwise).
  std::string request_id;
  /// Bytes of the sample the walk read (encapsulation header included).
  std::size_t bytes_walked = 0;
};

/// Checks that `size` bytes at `data` are a well-formed sample of the endpoint's type within
/// `limits`. kResourceExhausted naming the field (e.g. "scene.objects: 300 elements exceed the
/// limit of 256") or the sample size; kInvalidArgument for malformed bytes (an encapsulation
/// other than plain CDR, a sample that ends inside a field, a boolean that is not 0 or 1),
/// naming the field and the byte offset. Never throws, never allocates in proportion to a
/// count read from the sample.
Status PreflightSample(Endpoint endpoint, const std::uint8_t* data, std::size_t size, const WireLimits& limits,
                       PreflightInfo* info = nullptr);

}  // namespace curb::msgs
