#include <cmath>

#include "iwm/ugv/ugv.hpp"

namespace iwm::ugv {

const common::Schema& ugv_schema() {
  static const common::Schema schema = [] {
    common::Schema s("ugv");
    s.add_string("backend", "sim",
                 "the vehicle: sim (drives the greenhouse layout at speed_m_per_s with the "
                 "configured failures); a real UGV is one more UgvBackend",
                 {"sim"})
        .add_string("ugv_id", "ugv1", "key of the UgvStatus samples")
        .add_double("speed_m_per_s", 0.5, "m/s", 0.01, 10.0, "driving speed")
        .add_double("handling_s", 15.0, "s", 0.0, 3600.0, "time to pick up or put down")
        .add_string("path", "manhattan", "path metric between layout points",
                    {"manhattan", "euclidean"})
        .add_int("capacity", 1, "", 1, 16, "containers carried at once")
        .add_double("mission_timeout_s", 900.0, "s", 1.0, 86400.0,
                    "a mission still running after this (simulated) time fails")
        .add_int("queue_limit", 8, "", 1, 1000, "missions waiting behind the active one")
        .add_double("time_scale", 10.0, "sim s / wall s", 0.01, 1e6,
                    "simulated seconds of mission execution per wall second")
        .add_double("wall_period_s", 0.02, "s", 0.001, 1.0, "mission thread period (wall)")
        .add_double("status_rate_hz", 4.0, "Hz", 2.0, 100.0,
                    "periodic UgvStatus rate besides every change")
        .add_string("irrigation.mode", "carried",
                    "carried: container on the UGV; workstation: on the UGV at the "
                    "workstation; any: any container (drip line)",
                    {"carried", "workstation", "any"})
        .add_double("irrigation.pump_l_per_min", 2.0, "l/min", 0.01, 100.0, "pump flow")
        .add_double("irrigation.max_volume_l", 5.0, "l", 0.0, 100.0,
                    "larger irrigation volumes are refused")
        .add_int("failures.seed", 1, "", 0, 4294967295.0, "seed of injected failures")
        .add_double("failures.blocked_probability", 0.0, "", 0.0, 1.0,
                    "chance a FETCH/RETURN finds its path blocked (fails, drives back)")
        .add_node("failures.blocked_slots", "list of slot names whose path is always blocked",
                  YAML::Load("[]"))
        .add_double("failures.stall_probability", 0.0, "", 0.0, 1.0,
                    "chance a mission stalls until mission_timeout_s");
    common::add_ledger_keys(s, "ugv.db");
    return s;
  }();
  return schema;
}

UgvParams ugv_params_from(const common::Params& p) {
  UgvParams u;
  u.backend = p.get_string("backend");
  u.ugv_id = p.get_string("ugv_id");
  if (u.ugv_id.empty()) throw common::ConfigError("ugv.ugv_id", "must not be empty");
  u.speed_m_per_s = p.get_double("speed_m_per_s");
  u.handling_s = p.get_double("handling_s");
  u.path = p.get_string("path") == "euclidean" ? PathMetric::Euclidean : PathMetric::Manhattan;
  u.capacity = static_cast<int>(p.get_int("capacity"));
  u.mission_timeout_s = p.get_double("mission_timeout_s");
  u.queue_limit = static_cast<int>(p.get_int("queue_limit"));
  const std::string mode = p.get_string("irrigation.mode");
  u.irrigation_mode = mode == "workstation" ? IrrigationMode::Workstation
                      : mode == "any"       ? IrrigationMode::Any
                                            : IrrigationMode::Carried;
  u.pump_l_per_min = p.get_double("irrigation.pump_l_per_min");
  u.max_volume_l = p.get_double("irrigation.max_volume_l");
  u.failures.seed = static_cast<std::uint64_t>(p.get_int("failures.seed"));
  u.failures.blocked_probability = p.get_double("failures.blocked_probability");
  u.failures.stall_probability = p.get_double("failures.stall_probability");
  const YAML::Node& slots = p.get_node("failures.blocked_slots");
  if (slots && !slots.IsNull()) {
    if (!slots.IsSequence()) {
      throw common::ConfigError("ugv.failures.blocked_slots", "must be a list of slot names");
    }
    for (std::size_t i = 0; i < slots.size(); ++i) {
      if (!slots[i].IsScalar()) {
        throw common::ConfigError("ugv.failures.blocked_slots[" + std::to_string(i) + "]",
                                  "must be a slot name");
      }
      u.failures.blocked_slots.insert(slots[i].as<std::string>());
    }
  }
  return u;
}

UgvServiceParams ugv_service_params_from(const common::Params& p) {
  UgvServiceParams s;
  s.time_scale = p.get_double("time_scale");
  s.wall_period_s = p.get_double("wall_period_s");
  s.status_rate_hz = p.get_double("status_rate_hz");
  s.state = common::ledger_options(p);
  return s;
}

}  // namespace iwm::ugv
