#include "arm_device.hpp"

#include <stdexcept>

#include <spdlog/fmt/fmt.h>
#include "iwm/arm/pose.hpp"
#include "iwm/common/log.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::arm {

#ifdef IWM_HAVE_FRANKA
namespace {
/// A real Panda (iwm/arm/franka_backend.hpp): the soil is what it is, so a sampling only turns
/// the flange to the request's yaw first (and recovers from a fault left by the last one).
class FrankaArmDevice final : public ArmDevice {
 public:
  FrankaArmDevice(const ArmConfig& config, const iwm::common::Workstation& ws)
      : backend_(config.franka, config.service.tool_length_m,
                 observation_flange_pose(ws).linear(),
                 tip_of(observation_flange_pose(ws), config.service.tool_length_m),
                 probe_down_rotation()) {}
  const char* name() const override { return "franka"; }
  ArmBackend& backend() override { return backend_; }
  Preparation prepare(const SampleRequest& r) override {
    Preparation p;
    const double yaw = r.approach_yaw_rad;
    p.apply = [this, yaw] {
      if (!backend_.fault().empty() && !backend_.recover()) return;
      if (!backend_.reorient(probe_down_rotation(yaw))) {
        IWM_LOG_ERROR("franka_reorient_failed", "yaw_deg={:.0f} fault=\"{}\"",
                      yaw * 180.0 / M_PI, backend_.fault());
      }
    };
    p.log = fmt::format("franka yaw_deg={:.0f}", yaw * 180.0 / M_PI);
    return p;
  }

 private:
  FrankaBackend backend_;
};
}  // namespace
#endif

SimArmDevice::SimArmDevice(const ArmConfig& config, const iwm::common::Workstation& ws,
                           iwm::dds::Participant& participant)
    : service_(config.service), table_z_(ws.table_z), arm_(config.sim, SoilSpec{}) {
  truth_reader_ = std::make_unique<iwm::dds::Reader<iwm::msg::SimTruth>>(
      participant, iwm::dds::topics::kSimTruth, [this](const iwm::msg::SimTruth& s) {
        std::lock_guard<std::mutex> lock(truth_mutex_);
        truth_[s.container_id()] = s;
      });
}

SoilSpec SimArmDevice::soil_for(const SampleRequest& r) {
  SoilSpec soil;
  soil.model = service_.soil_model;
  std::lock_guard<std::mutex> lock(truth_mutex_);
  const auto it = truth_.find(r.container_id);
  if (it == truth_.end()) {
    soil.stiffness_n_per_m = service_.default_soil_stiffness_n_per_m;
    soil.surface_z = r.target.z();
    IWM_LOG_WARN("no_sim_truth", "container={} soil_stiffness_n_per_m={} surface=estimate",
                 r.container_id, soil.stiffness_n_per_m);
    return soil;
  }
  const auto& t = it->second;
  soil.stiffness_n_per_m = t.soil_stiffness_n_per_m() > 0.0
                               ? t.soil_stiffness_n_per_m()
                               : service_.default_soil_stiffness_n_per_m;
  soil.surface_z = table_z_ + t.soil_surface_height_m();
  soil.stone_depth_m = t.stone_depth_m();
  return soil;
}

ArmDevice::Preparation SimArmDevice::prepare(const SampleRequest& r) {
  const SoilSpec soil = soil_for(r);
  Preparation p;
  p.apply = [this, soil] { arm_.set_soil(soil); };
  p.log = fmt::format("sim soil_n_per_m={} true_surface_z={:.4f} stone_depth_m={}",
                      soil.stiffness_n_per_m, soil.surface_z, soil.stone_depth_m);
  return p;
}

std::unique_ptr<ArmDevice> make_arm_device(const ArmConfig& config,
                                           const iwm::common::Workstation& ws,
                                           iwm::dds::Participant& participant) {
  if (config.service.backend == "sim") {
    return std::make_unique<SimArmDevice>(config, ws, participant);
  }
#ifdef IWM_HAVE_FRANKA
  if (config.service.backend == "franka") return std::make_unique<FrankaArmDevice>(config, ws);
  const char* built = "sim, franka";
#else
  const char* built = "sim; franka needs libfranka >= 0.13 at build time";
#endif
  throw std::runtime_error("arm.backend '" + config.service.backend +
                           "' is not built into this iwm_arm (built: " + built + ")");
}

}  // namespace iwm::arm
