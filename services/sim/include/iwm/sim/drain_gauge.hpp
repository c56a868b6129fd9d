#pragma once
// The workstation's drain gauge: a tray under the container and a load cell (or a tipping
// bucket) that weighs what leaves the bottom of the pot after an irrigation. The world knows
// what drained (World::apply_irrigation); the gauge reads it with its own noise and does not
// see less than its detection threshold. Deterministic: the noise is a function of the world
// seed and the command id, so a season and the graph read the same. Pure: no DDS.

#include <cstdint>
#include <string>

#include "iwm/common/config.hpp"

namespace iwm::sim {

struct DrainGaugeParams {
  bool enabled = true;
  double sigma_l = 0.003;   ///< 1-sigma of a reading, l
  double detect_l = 0.005;  ///< a reading below this is 0, l
  double window_s = 600.0;  ///< how long the tray collects after the irrigation, s
};

/// From the `sim` section (`drain_gauge.*`).
DrainGaugeParams drain_gauge_params_from(const common::Params& p);

/// What the gauge reads of `drained_l` litres for irrigation `command_id`, l (>= 0).
double drain_gauge_reading(double drained_l, const std::string& command_id, std::uint64_t seed,
                           const DrainGaugeParams& p);

}  // namespace iwm::sim
