#pragma once
// What iwm_arm drives: the backend of the 1 kHz exchange (iwm/arm/backend.hpp) and what it
// must be told of each sampling before it starts. make_arm_device() picks it by `arm.backend`;
// only the simulated device reads the world's truth (iwm/sim/truth), so the node holds no
// simulation code. The real arm (FrankaArmDevice in arm_device.cpp, built with libfranka) tells
// the robot nothing of the soil: its prepare() turns the flange to the request's yaw.

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "greenhouse.h"
#include "iwm/arm/backend.hpp"
#include "iwm/arm/params.hpp"
#include "iwm/arm/sampler.hpp"
#include "iwm/arm/sim_backend.hpp"
#include "iwm/common/workstation.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"

namespace iwm::arm {

class ArmDevice {
 public:
  /// What the device needs before a sampling: run on the control thread between jobs.
  struct Preparation {
    std::function<void()> apply;  ///< empty: nothing to do
    std::string log;              ///< what it was told, for the `sample_accepted` log line
  };
  virtual ~ArmDevice() = default;
  virtual const char* name() const = 0;
  /// The control loop's backend (control thread only).
  virtual ArmBackend& backend() = 0;
  /// Called on the publisher thread when a request is admitted.
  virtual Preparation prepare(const SampleRequest& r) = 0;
  /// Whether the device goes to the views of a multi-view capture (ViewRequest beyond view 0);
  /// false: they are answered `unreachable` and the camera captures the observation pose only.
  virtual bool moves_between_views() const { return false; }
};

/// The simulated arm and soil: each container's soil (stiffness, true surface, stone) from
/// SimTruth; without it the configured default stiffness under the requested target.
class SimArmDevice final : public ArmDevice {
 public:
  SimArmDevice(const ArmConfig& config, const iwm::common::Workstation& ws,
               iwm::dds::Participant& participant);
  const char* name() const override { return "sim"; }
  ArmBackend& backend() override { return arm_; }
  bool moves_between_views() const override { return true; }
  Preparation prepare(const SampleRequest& r) override;

 private:
  SoilSpec soil_for(const SampleRequest& r);

  ServiceConfig service_;
  double table_z_;
  SimArm arm_;
  std::mutex truth_mutex_;
  std::map<std::string, iwm::msg::SimTruth> truth_;
  std::unique_ptr<iwm::dds::Reader<iwm::msg::SimTruth>> truth_reader_;  // last: uses the above
};

/// The device `config.service.backend` names; std::runtime_error with the reason when it
/// cannot be made (an unknown name: the schema already refuses it).
std::unique_ptr<ArmDevice> make_arm_device(const ArmConfig& config,
                                           const iwm::common::Workstation& ws,
                                           iwm::dds::Participant& participant);

}  // namespace iwm::arm
