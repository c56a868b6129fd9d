#pragma once
// What the simulated probe needs and a real one does not: each container's soil as the world
// has it (iwm/sim/truth: texture, VWC, the world's own pad resistance, soil temperature), fed
// into the SimProbeBackend. Only a probe service with the sim backend makes one; the node holds
// no simulation code.

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "greenhouse.h"
#include "iwm/dds/endpoint.hpp"
#include "iwm/probe/probe.hpp"

namespace iwm::probe {

class SimSoilFeed {
 public:
  /// Subscribes to iwm/sim/truth and sets `sim`'s truth per container (`soil_temperature_c`
  /// when the world publishes no resistance).
  SimSoilFeed(dds::Participant& p, SimProbeBackend& sim, double soil_temperature_c);
  ~SimSoilFeed();
  /// The texture the world gives the container, when it has told.
  std::optional<Texture> texture(const std::string& container_id) const;

 private:
  void on_truth(const msg::SimTruth& t);

  SimProbeBackend& sim_;
  double soil_temperature_c_;
  mutable std::mutex mutex_;
  std::map<std::string, Texture> textures_;
  std::unique_ptr<dds::Reader<msg::SimTruth>> reader_;  // last: its callback uses the above
};

}  // namespace iwm::probe
