#include "iwm/probe/sim_soil_feed.hpp"

#include <cmath>

#include "iwm/common/log.hpp"
#include "iwm/dds/topics.hpp"

namespace iwm::probe {

SimSoilFeed::SimSoilFeed(dds::Participant& p, SimProbeBackend& sim, double soil_temperature_c)
    : sim_(sim), soil_temperature_c_(soil_temperature_c) {
  reader_ = std::make_unique<dds::Reader<msg::SimTruth>>(
      p, dds::topics::kSimTruth, [this](const msg::SimTruth& t) { on_truth(t); });
}

SimSoilFeed::~SimSoilFeed() { reader_.reset(); }

void SimSoilFeed::on_truth(const msg::SimTruth& t) {
  Texture texture;
  try {
    texture = common::texture_from_name(t.texture());
  } catch (const std::invalid_argument&) {
    IWM_LOG_WARN("bad_truth", "container={} texture={}", t.container_id(), t.texture());
    return;
  }
  // The world's own resistance of this soil now and its temperature (the simulated thermistor
  // reads it); a world that publishes no resistance (0) leaves the nominal model at the
  // configured soil temperature.
  const bool world_resistance =
      std::isfinite(t.probe_resistance_ohm()) && t.probe_resistance_ohm() > 0.0;
  const double r = world_resistance ? t.probe_resistance_ohm() : 0.0;
  const double temp = world_resistance && std::isfinite(t.soil_temperature_c())
                          ? t.soil_temperature_c()
                          : soil_temperature_c_;
  sim_.set_truth(t.container_id(), {texture, t.vwc(), temp, r});
  std::lock_guard<std::mutex> lock(mutex_);
  textures_[t.container_id()] = texture;
}

std::optional<Texture> SimSoilFeed::texture(const std::string& container_id) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = textures_.find(container_id);
  if (it == textures_.end()) return std::nullopt;
  return it->second;
}

}  // namespace iwm::probe
