#pragma once
// Every topic of the graph in one place: its name, its type and its QoS class.
// docs/architecture.md has the same table for people.

#include "common.h"
#include "commonPubSubTypes.h"
#include "camera.h"
#include "cameraPubSubTypes.h"
#include "arm.h"
#include "armPubSubTypes.h"
#include "soil.h"
#include "soilPubSubTypes.h"
#include "greenhouse.h"
#include "greenhousePubSubTypes.h"

#include <cstdint>

#include "iwm/dds/qos.hpp"

namespace iwm::dds {

/// Largest cloud and image payload the camera topics carry: 1280x720 (the D435's largest depth
/// mode) at 16 bytes per point (xyz + packed rgb, float32), and its rgb8 image.
inline constexpr std::uint32_t kMaxPointCloudDataBytes = 1280u * 720u * 16u;
inline constexpr std::uint32_t kMaxImageDataBytes = 1280u * 720u * 3u;
/// Room for everything else in a sample (header, ids, point fields, joint positions).
inline constexpr std::uint32_t kStreamMetadataBytes = 64u * 1024u;

/// A generated PubSubType declared bounded: at most `MaxBytes` serialised. The IDL keeps its
/// members unbounded (plain std::string / std::vector, the same wire format for every DDS
/// tool); declaring the bound lets Fast DDS deliver the type between processes of one host by
/// data-sharing (the reader deserialises straight from the writer's shared-memory pool)
/// instead of copying megabytes through the shared-memory transport in 64 KB fragments.
/// A larger sample fails to serialise, so write() returns false: check the size first.
template <class Base, std::uint32_t MaxBytes>
class BoundedPubSubType : public Base {
 public:
  static constexpr std::uint32_t kMaxSerializedBytes = MaxBytes;
  BoundedPubSubType() { this->m_typeSize = MaxBytes; }
  bool is_bounded() const override { return true; }
};

/// Maps a generated message type to the PubSubType its topics use.
template <class T>
struct PubSubOf;

#define IWM_DDS_PUBSUB(T)                       \
  template <>                                   \
  struct PubSubOf<::iwm::msg::T> {              \
    using type = ::iwm::msg::T##PubSubType;     \
  };
IWM_DDS_PUBSUB(Health)
IWM_DDS_PUBSUB(CameraInfo)
IWM_DDS_PUBSUB(CaptureRequest)
IWM_DDS_PUBSUB(ArmState)
IWM_DDS_PUBSUB(SampleRequest)
IWM_DDS_PUBSUB(SampleFeedback)
IWM_DDS_PUBSUB(SampleResult)
IWM_DDS_PUBSUB(SoilSurface)
IWM_DDS_PUBSUB(Canopy)
IWM_DDS_PUBSUB(OccupancyMap)
IWM_DDS_PUBSUB(ViewRequest)
IWM_DDS_PUBSUB(ViewResult)
IWM_DDS_PUBSUB(ProbeRequest)
IWM_DDS_PUBSUB(ProbeReading)
IWM_DDS_PUBSUB(SoilAssessment)
IWM_DDS_PUBSUB(ContainerStatus)
IWM_DDS_PUBSUB(Plan)
IWM_DDS_PUBSUB(UgvMission)
IWM_DDS_PUBSUB(UgvStatus)
IWM_DDS_PUBSUB(IrrigationCommand)
IWM_DDS_PUBSUB(IrrigationEvent)
IWM_DDS_PUBSUB(DrainageSample)
IWM_DDS_PUBSUB(ClimateSample)
IWM_DDS_PUBSUB(ClimateForecast)
IWM_DDS_PUBSUB(OperatorCommand)
IWM_DDS_PUBSUB(OperatorEvent)
IWM_DDS_PUBSUB(SimClock)
IWM_DDS_PUBSUB(SimTruth)
#undef IWM_DDS_PUBSUB
// CDR encapsulation (4 bytes) + sequence length (4) + data + the rest.
template <>
struct PubSubOf<::iwm::msg::PointCloud> {
  using type = BoundedPubSubType<::iwm::msg::PointCloudPubSubType,
                                 4u + 4u + kMaxPointCloudDataBytes + kStreamMetadataBytes>;
};
template <>
struct PubSubOf<::iwm::msg::Image> {
  using type = BoundedPubSubType<::iwm::msg::ImagePubSubType,
                                 4u + 4u + kMaxImageDataBytes + kStreamMetadataBytes>;
};

/// A topic: name, type T and QoS class.
template <class T>
struct Topic {
  using Type = T;
  const char* name;
  QosClass qos;
};

namespace topics {
using namespace ::iwm::msg;
// camera (workstation)
inline constexpr Topic<CameraInfo> kCameraInfo{"iwm/camera/info", QosClass::State};
inline constexpr Topic<PointCloud> kPointCloud{"iwm/camera/points", QosClass::Stream};
inline constexpr Topic<Image> kImage{"iwm/camera/image", QosClass::Stream};
inline constexpr Topic<CaptureRequest> kCaptureRequest{"iwm/camera/capture_request",
                                                       QosClass::Command};
// arm (workstation)
inline constexpr Topic<ArmState> kArmState{"iwm/arm/state", QosClass::Sensor};
inline constexpr Topic<SampleRequest> kSampleRequest{"iwm/arm/sample_request",
                                                     QosClass::Command};
inline constexpr Topic<SampleFeedback> kSampleFeedback{"iwm/arm/sample_feedback",
                                                       QosClass::Sensor};
inline constexpr Topic<SampleResult> kSampleResult{"iwm/arm/sample_result", QosClass::Event};
inline constexpr Topic<ViewRequest> kViewRequest{"iwm/arm/view_request", QosClass::Command};
inline constexpr Topic<ViewResult> kViewResult{"iwm/arm/view_result", QosClass::Event};
// soil data (what other DDS tools subscribe to)
inline constexpr Topic<SoilSurface> kSoilSurface{"iwm/soil/surface", QosClass::State};
inline constexpr Topic<Canopy> kCanopy{"iwm/soil/canopy", QosClass::State};
inline constexpr Topic<OccupancyMap> kOccupancyMap{"iwm/soil/occupancy_map", QosClass::State};
inline constexpr Topic<ProbeRequest> kProbeRequest{"iwm/probe/request", QosClass::Command};
inline constexpr Topic<ProbeReading> kProbeReading{"iwm/soil/probe_reading", QosClass::State};
inline constexpr Topic<SoilAssessment> kSoilAssessment{"iwm/soil/assessment", QosClass::State};
// greenhouse
inline constexpr Topic<ContainerStatus> kContainerStatus{"iwm/greenhouse/container_status",
                                                         QosClass::State};
inline constexpr Topic<Plan> kPlan{"iwm/greenhouse/plan", QosClass::State};
inline constexpr Topic<UgvMission> kUgvMission{"iwm/ugv/mission", QosClass::Command};
inline constexpr Topic<UgvStatus> kUgvStatus{"iwm/ugv/status", QosClass::State};
inline constexpr Topic<IrrigationCommand> kIrrigationCommand{"iwm/irrigation/command",
                                                             QosClass::Command};
inline constexpr Topic<IrrigationEvent> kIrrigationEvent{"iwm/irrigation/event",
                                                         QosClass::Event};
// the drain gauge at the workstation (the sim in simulation)
inline constexpr Topic<DrainageSample> kDrainage{"iwm/irrigation/drainage", QosClass::Event};
// every service
inline constexpr Topic<Health> kHealth{"iwm/health", QosClass::State};
// climate (the greenhouse's station and forecast; the sim in simulation)
inline constexpr Topic<ClimateSample> kClimate{"iwm/greenhouse/climate", QosClass::Sensor};
inline constexpr Topic<ClimateForecast> kClimateForecast{"iwm/greenhouse/climate_forecast",
                                                         QosClass::State};
// operator actions (the dashboard, scripts) and the scheduler's answers
inline constexpr Topic<OperatorCommand> kOperatorCommand{"iwm/operator/command",
                                                         QosClass::Command};
inline constexpr Topic<OperatorEvent> kOperatorEvent{"iwm/operator/event", QosClass::Event};
// simulation only
inline constexpr Topic<SimClock> kSimClock{"iwm/sim/clock", QosClass::Sensor};
inline constexpr Topic<SimTruth> kSimTruth{"iwm/sim/truth", QosClass::State};
}  // namespace topics

}  // namespace iwm::dds
