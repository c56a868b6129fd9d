// libFuzzer: the climate topics as they arrive over DDS. The first byte picks the topic
// (even: a ClimateSample, odd: a ClimateForecast), the rest is the serialized payload (CDR with
// its encapsulation header), deserialized by the generated type support as a DataReader does,
// converted as the scheduler node converts it (climate_convert.hpp) and given to a
// ClimateRecord that already holds a day of valid samples. Whatever it accepts or refuses, the
// ETo it then gives for any interval must be finite and not negative.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include <fastcdr/exceptions/Exception.h>

#include "climate_convert.hpp"
#include "greenhousePubSubTypes.h"

namespace {
template <class PubSub, class Msg>
bool deserialize(const std::uint8_t* data, std::size_t size, Msg& msg) {
  static PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  try {
    return type.deserialize(&payload, &msg);
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;  // the participant's guard drops such a sample (fuzz.hardening_dds)
  }
}

void check(const iwm::scheduler::ClimateRecord& r, double t0, double t1) {
  const double e = r.eto_mm(t0, t1);
  if (!std::isfinite(e) || e < 0.0) __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 5 || size > (1u << 16)) return 0;
  iwm::scheduler::ClimateRecord record{iwm::scheduler::ClimateSite{}};
  for (int i = 0; i <= 144; ++i) {
    const double t = 86400.0 + 600.0 * i;
    const double h = std::fmod(t, 86400.0) / 3600.0;
    const double sun = std::max(0.0, std::sin(M_PI * (h - 6.5) / 13.0));
    if (!record.offer({t, 20.0 + 6.0 * sun, 70.0 - 20.0 * sun, 600.0 * sun, 0.3}).empty()) {
      __builtin_trap();  // the record must take a plain day of climate
    }
  }
  double lo = 86400.0, hi = 3.0 * 86400.0;
  if (data[0] % 2 == 0) {
    iwm::msg::ClimateSample s;
    if (!deserialize<iwm::msg::ClimateSamplePubSubType>(data + 1, size - 1, s)) return 0;
    const auto o = iwm::scheduler::climate_obs_from(s);
    record.offer(o);
    if (std::isfinite(o.t_s)) hi = std::max(hi, std::min(o.t_s + 3600.0, 400.0 * 86400.0));
  } else {
    iwm::msg::ClimateForecast f;
    if (!deserialize<iwm::msg::ClimateForecastPubSubType>(data + 1, size - 1, f)) return 0;
    const auto hours = iwm::scheduler::forecast_hours_from(f);
    record.set_forecast(iwm::scheduler::climate_seconds(f.header().stamp()), hours);
    if (!hours.empty() && std::isfinite(hours.back().t_s)) {
      hi = std::max(hi, std::min(hours.back().t_s + 7200.0, 400.0 * 86400.0));
    }
  }
  check(record, lo, hi);
  check(record, lo + 1234.5, lo + 5000.0);
  check(record, 2.0 * 86400.0 - 100.0, hi);
  return 0;
}
