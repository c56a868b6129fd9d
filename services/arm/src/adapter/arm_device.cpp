#include "arm_device.hpp"

#include <stdexcept>

#include <spdlog/fmt/fmt.h>
#include "iwm/common/log.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::arm {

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
  throw std::runtime_error("arm.backend '" + config.service.backend +
                           "' is not built into this iwm_arm (built: sim)");
}

}  // namespace iwm::arm
