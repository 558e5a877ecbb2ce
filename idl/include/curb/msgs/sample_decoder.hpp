// Decoding of one raw DDS sample into its generated type, the only way Curb's readers turn bytes
// into messages: the sample size is checked, the bytes are walked by the preflight
// (curb/msgs/cdr_preflight.hpp), and only then the generated deserializer runs, with every
// exception it may throw (fastcdr's BadParamException, NotEnoughMemoryException, std::bad_alloc,
// ...) caught and returned as a Status. Used by the participant's type supports and by the fuzz
// targets.
#pragma once

#include <cstddef>
#include <cstdint>

#include "curb/core/status.hpp"
#include "curb/msgs/cdr_preflight.hpp"
#include "curb/msgs/wire.hpp"
#include "curb/msgs/wire_limits.hpp"

namespace curb::msgs {

/// Deserializes `size` bytes at `data` (encapsulation header included) into `sample`, which
/// must point to an object of the endpoint's generated type (e.g. Scene_ for kScene). On error,
/// the status of the preflight or of the deserializer (kInvalidArgument / kResourceExhausted
/// naming the field or cause) and `*sample` reset to a default-constructed value. Never throws.
Status DecodeSample(Endpoint endpoint, const std::uint8_t* data, std::size_t size, const WireLimits& limits,
                    void* sample, PreflightInfo* info = nullptr);

/// Creates a default-constructed object of the endpoint's generated type (for fuzzers and tests
/// that decode without a participant); DeleteSample frees it.
void* NewSample(Endpoint endpoint);
void DeleteSample(Endpoint endpoint, void* sample);

}  // namespace curb::msgs
