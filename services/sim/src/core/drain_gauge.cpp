#include "iwm/sim/drain_gauge.hpp"

#include <algorithm>
#include <cmath>

#include "random.hpp"

namespace iwm::sim {

DrainGaugeParams drain_gauge_params_from(const common::Params& p) {
  DrainGaugeParams g;
  g.enabled = p.get_bool("drain_gauge.enabled");
  g.sigma_l = p.get_double("drain_gauge.sigma_l");
  g.detect_l = p.get_double("drain_gauge.detect_l");
  g.window_s = p.get_double("drain_gauge.window_s");
  return g;
}

double drain_gauge_reading(double drained_l, const std::string& command_id, std::uint64_t seed,
                           const DrainGaugeParams& p) {
  if (!std::isfinite(drained_l)) return 0.0;
  const std::uint64_t key = detail::mix(seed ^ 0xd7a1ba6e5eedULL) ^ detail::hash_string(command_id);
  const double reading = std::max(0.0, drained_l) + p.sigma_l * detail::normal(key, 0);
  return reading < p.detect_l ? 0.0 : reading;
}

}  // namespace iwm::sim
