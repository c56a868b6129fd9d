// libFuzzer: a PointCloud sample as it arrives over DDS. The input is the serialized payload
// (CDR with its encapsulation header), deserialized by the generated type support exactly as
// a DataReader does, then converted by the soil-surface adapter (view_of) and, when the
// conversion accepts it, read point by point by the crop stage that runs first in the
// service. A layout view_of accepts must be safe to read in full.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include <fastcdr/exceptions/Exception.h>

#include "cameraPubSubTypes.h"
#include "convert.hpp"
#include "iwm/soil_surface/stages.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Fast DDS payloads are bounded by the transport; keep the fuzzer's inputs so too.
  if (size < 4 || size > (1u << 20)) return 0;
  static iwm::msg::PointCloudPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  iwm::msg::PointCloud msg;
  // The generated deserialize() lets fastcdr's BadParamException (an unknown encapsulation)
  // escape; services/common participant.cpp registers every type behind a guard that turns
  // any exception into a dropped sample, and fuzz.hardening_dds checks that over DDS.
  try {
    if (!type.deserialize(&payload, &msg)) return 0;
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return 0;
  }

  const iwm::soil_surface::CloudMsgView v = iwm::soil_surface::view_of(msg);
  if (!v.error.empty()) return 0;
  const iwm::soil_surface::CropFilter crop;
  const auto out = crop.apply(v.view, Eigen::Isometry3d::Identity());
  if (out.input_points != static_cast<std::size_t>(msg.width()) * msg.height()) __builtin_trap();
  if (out.points.size() != out.pixels.size()) __builtin_trap();
  return 0;
}
