#include "curb/msgs/sample_decoder.hpp"

#include <exception>
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>
#include <string>

#include "curb_msgs/msg/DrivableArea.h"
#include "curb_msgs/msg/Health.h"
#include "curb_msgs/msg/Scene.h"
#include "curb_msgs/srv/CheckTrajectories.h"
#include "curb_msgs/srv/GetDrivableArea.h"
#include "diagnostic_msgs/msg/DiagnosticArray.h"
#include "nav_msgs/msg/OccupancyGrid.h"

namespace curb::msgs {
namespace {

// Calls fn with a pointer of the endpoint's generated type.
template <typename Fn>
void WithType(Endpoint endpoint, void* sample, Fn&& fn) {
  switch (endpoint) {
    case Endpoint::kScene:
      return fn(static_cast<curb_msgs::msg::dds_::Scene_*>(sample));
    case Endpoint::kDrivableArea:
      return fn(static_cast<curb_msgs::msg::dds_::DrivableArea_*>(sample));
    case Endpoint::kDrivableAreaGrid:
      return fn(static_cast<nav_msgs::msg::dds_::OccupancyGrid_*>(sample));
    case Endpoint::kHealth:
      return fn(static_cast<curb_msgs::msg::dds_::Health_*>(sample));
    case Endpoint::kCheckRequest:
      return fn(static_cast<curb_msgs::srv::dds_::CheckTrajectories_Request_*>(sample));
    case Endpoint::kCheckReply:
      return fn(static_cast<curb_msgs::srv::dds_::CheckTrajectories_Response_*>(sample));
    case Endpoint::kGetAreaRequest:
      return fn(static_cast<curb_msgs::srv::dds_::GetDrivableArea_Request_*>(sample));
    case Endpoint::kGetAreaReply:
      return fn(static_cast<curb_msgs::srv::dds_::GetDrivableArea_Response_*>(sample));
    case Endpoint::kDiagnostics:
      return fn(static_cast<diagnostic_msgs::msg::dds_::DiagnosticArray_*>(sample));
  }
}

}  // namespace

Status DecodeSample(Endpoint endpoint, const std::uint8_t* data, std::size_t size, const WireLimits& limits,
                    void* sample, PreflightInfo* info) {
  Status status = PreflightSample(endpoint, data, size, limits, info);
  if (status.ok()) {
    WithType(endpoint, sample, [&](auto* typed) {
      try {
        // FastBuffer does not write through its pointer when deserializing.
        eprosima::fastcdr::FastBuffer buffer(reinterpret_cast<char*>(const_cast<std::uint8_t*>(data)), size);
        eprosima::fastcdr::Cdr cdr(buffer, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
        cdr.read_encapsulation();
        typed->deserialize(cdr);
      } catch (const eprosima::fastcdr::exception::Exception& e) {
        status = InvalidArgumentError(std::string("sample: the generated deserializer refused it: ") + e.what());
      } catch (const std::bad_alloc&) {
        status = ResourceExhaustedError("sample: out of memory while deserializing it");
      } catch (const std::exception& e) {
        status = InvalidArgumentError(std::string("sample: the generated deserializer failed: ") + e.what());
      } catch (...) {
        status = InvalidArgumentError("sample: the generated deserializer threw an unknown exception");
      }
    });
  }
  if (!status.ok()) {
    WithType(endpoint, sample, [](auto* typed) {
      using T = std::remove_pointer_t<decltype(typed)>;
      *typed = T();
    });
  }
  return status;
}

void* NewSample(Endpoint endpoint) {
  void* out = nullptr;
  WithType(endpoint, nullptr, [&out](auto* typed) {
    using T = std::remove_pointer_t<decltype(typed)>;
    out = new T();
  });
  return out;
}

void DeleteSample(Endpoint endpoint, void* sample) {
  WithType(endpoint, sample, [](auto* typed) { delete typed; });
}

}  // namespace curb::msgs
