// Seeds for climate_fuzz: serialized ClimateSample and ClimateForecast payloads written by the
// real type support, each behind the harness's topic byte (0: sample, 1: forecast).
#include <cstdio>
#include <fstream>
#include <string>

#include "greenhousePubSubTypes.h"

namespace {
template <class PubSub, class Msg>
void write(const std::string& path, unsigned char topic, Msg& m) {
  PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&m)());
  if (!type.serialize(&m, &payload)) return;
  std::ofstream out(path, std::ios::binary);
  out.put(static_cast<char>(topic));
  out.write(reinterpret_cast<const char*>(payload.data), payload.length);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: climate_seeds DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  iwm::msg::ClimateSample s;
  s.station_id("greenhouse");
  s.header().stamp().sec(2 * 86400 + 12 * 3600);
  s.air_temperature_c(27.0);
  s.relative_humidity_pct(55.0);
  s.solar_radiation_w_m2(480.0);
  s.air_speed_m_s(0.4);
  write<iwm::msg::ClimateSamplePubSubType>(dir + "/seed-sample", 0, s);
  iwm::msg::ClimateForecast f;
  f.station_id("greenhouse");
  f.header().stamp().sec(2 * 86400 + 12 * 3600);
  for (int k = 0; k < 48; ++k) {
    iwm::msg::ClimateHour h;
    h.start().sec(2 * 86400 + (12 + k) * 3600);
    h.air_temperature_c(22.0 + (k % 24 < 12 ? 5.0 : 0.0));
    h.relative_humidity_pct(65.0);
    h.solar_radiation_w_m2(k % 24 < 7 ? 400.0 : 0.0);
    h.air_speed_m_s(0.3);
    f.hours().push_back(h);
  }
  write<iwm::msg::ClimateForecastPubSubType>(dir + "/seed-forecast", 1, f);
  return 0;
}
