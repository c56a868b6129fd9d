#include "iwm/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "random.hpp"

namespace iwm::sim {

namespace {

constexpr double kDay = 86400.0;

using detail::hash_string;
using detail::mix;
using detail::normal;
using detail::uniform;

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("WorldParams: " + what);
}

void validate(const WorldParams& p) {
  require(std::isfinite(p.eto_mm_per_day) && p.eto_mm_per_day >= 0.0,
          "eto_mm_per_day must be >= 0");
  require(std::isfinite(p.eto_variation) && p.eto_variation >= 0.0 && p.eto_variation <= 1.0,
          "eto_variation must be in [0, 1]");
  require(p.sunrise_h >= 0.0 && p.sunset_h <= 24.0 && p.sunrise_h < p.sunset_h,
          "need 0 <= sunrise_h < sunset_h <= 24");
  require(std::isfinite(p.start_time_s) && p.start_time_s >= 0.0, "start_time_s must be >= 0");
  for (double d : p.crop.stage_days) require(d >= 0.0, "crop stage_days must be >= 0");
  require(std::isfinite(p.et_factor_sigma) && p.et_factor_sigma >= 0.0 && p.et_factor_sigma <= 1.0,
          "et_factor_sigma must be in [0, 1]");
  require(p.crop.kc_ini >= 0.0 && p.crop.kc_mid >= 0.0 && p.crop.kc_end >= 0.0,
          "crop coefficients must be >= 0");
  const auto& pl = p.plant;
  require(std::isfinite(pl.leaf_area_max_m2) && pl.leaf_area_max_m2 > 0.0 &&
              pl.leaf_area_max_m2 <= 2.0,
          "plant leaf_area_max_m2 must be in (0, 2]");
  require(std::isfinite(pl.half_growth_age_days) && pl.half_growth_age_days > 0.0,
          "plant half_growth_age_days must be > 0");
  require(std::isfinite(pl.growth_days) && pl.growth_days > 0.0, "plant growth_days must be > 0");
  require(std::isfinite(pl.vigour_sigma) && pl.vigour_sigma >= 0.0 && pl.vigour_sigma <= 1.0,
          "plant vigour_sigma must be in [0, 1]");
  require(std::isfinite(pl.height_max_m) && pl.height_max_m > 0.0 && pl.height_max_m <= 1.0,
          "plant height_max_m must be in (0, 1]");
  require(std::isfinite(pl.kc_full) && pl.kc_full >= 0.0 && std::isfinite(pl.kc_soil) &&
              pl.kc_soil >= 0.0 && std::isfinite(pl.extinction) && pl.extinction > 0.0,
          "plant kc_full, kc_soil must be >= 0 and extinction > 0");
  require(p.initial_depletion_raw_min >= 0.0 &&
              p.initial_depletion_raw_min <= p.initial_depletion_raw_max,
          "need 0 <= initial_depletion_raw_min <= initial_depletion_raw_max");
  require(p.initial_freeboard_m >= 0.0 && p.surface_jitter_m >= 0.0,
          "freeboard and jitter must be >= 0");
  require(p.settle_per_irrigation_m >= 0.0 && p.settle_per_day_m >= 0.0 && p.max_settling_m >= 0.0,
          "settling parameters must be >= 0");
  require(p.stone_probability >= 0.0 && p.stone_probability <= 1.0,
          "stone_probability must be in [0, 1]");
  require(p.stone_depth_min_m > 0.0 && p.stone_depth_min_m <= p.stone_depth_max_m,
          "need 0 < stone_depth_min_m <= stone_depth_max_m");
  require(p.max_substep_s > 0.0, "max_substep_s must be > 0");
  try {
    validate(p.physics);
  } catch (const std::invalid_argument& e) {
    require(false, e.what());
  }
}

}  // namespace

double leaf_area_m2(const PlantGrowthParams& p, double age_days, double vigour) {
  if (!(age_days > 0.0)) return 0.0;
  const double x = (age_days - p.half_growth_age_days) / p.growth_days;
  // Planted as a seedling of a few leaves: the logistic less its value at age 0.
  const double at0 = 1.0 / (1.0 + std::exp(p.half_growth_age_days / p.growth_days));
  const double f = (1.0 / (1.0 + std::exp(-x)) - at0) / (1.0 - at0);
  return p.leaf_area_max_m2 * vigour * std::max(0.0, f);
}

double plant_height_m(const PlantGrowthParams& p, double leaf_area, double vigour) {
  if (!(leaf_area > 0.0)) return 0.0;
  const double share = leaf_area / (p.leaf_area_max_m2 * std::max(vigour, 1e-6));
  // A vigorous plant is taller too, but not in proportion to its leaf area.
  return p.height_max_m * std::sqrt(std::clamp(share, 0.0, 1.0)) * std::pow(vigour, 0.3);
}

double canopy_crop_coefficient(const PlantGrowthParams& p, double lai) {
  const double lit = std::exp(-p.extinction * std::max(0.0, lai));
  return p.kc_full * (1.0 - lit) + p.kc_soil * lit;
}

double World::kc_of(const State& s, double day) const {
  const auto& spec = spec_of(s);
  if (!params_.plant.enabled) return crop_coefficient(params_.crop, day - spec.planted_day);
  const double area = leaf_area_m2(params_.plant, day - spec.planted_day, s.vigour);
  return canopy_crop_coefficient(params_.plant, area / spec.soil_area_m2());
}

double crop_coefficient(const CropParams& c, double age) {
  const double l0 = c.stage_days[0];
  const double l1 = l0 + c.stage_days[1];
  const double l2 = l1 + c.stage_days[2];
  const double l3 = l2 + c.stage_days[3];
  if (age < l0) return c.kc_ini;
  if (age < l1) return c.kc_ini + (c.kc_mid - c.kc_ini) * (age - l0) / (l1 - l0);
  if (age < l2) return c.kc_mid;
  if (age < l3) return c.kc_mid + (c.kc_end - c.kc_mid) * (age - l2) / (l3 - l2);
  return c.kc_end;
}

double water_stress_coefficient(double dr, double taw, double raw) {
  if (dr <= raw) return 1.0;
  if (taw <= raw) return 0.0;
  return std::clamp((taw - dr) / (taw - raw), 0.0, 1.0);
}

World::World(const common::Greenhouse& gh, WorldParams params, std::uint64_t seed)
    : gh_(gh), params_(std::move(params)), seed_(seed), climate_(params_.climate, seed) {
  validate(params_);
  start_s_ = now_s_ = params_.start_time_s;
  states_.reserve(gh_.containers.size());
  for (const auto& spec : gh_.containers) {
    if (index_.count(spec.id) != 0) {
      throw std::invalid_argument("World: duplicate container id '" + spec.id + "'");
    }
    if (!(spec.field_capacity > spec.wilting_point) || !(spec.root_depth_m > 0.0) ||
        !(spec.pot_height_m > 0.0) || !(spec.soil_area_m2() > 0.0)) {
      throw std::invalid_argument("World: container '" + spec.id + "' has invalid soil or pot");
    }
    const std::uint64_t key = mix(seed_ ^ hash_string(spec.id));
    State s;
    s.spec_index = states_.size();
    const double u = uniform(key, 1);
    s.depletion_mm = spec.raw_mm() *
                     (params_.initial_depletion_raw_min +
                      u * (params_.initial_depletion_raw_max - params_.initial_depletion_raw_min));
    const double jitter = (2.0 * uniform(key, 2) - 1.0) * params_.surface_jitter_m;
    s.surface0_m = std::clamp(spec.pot_height_m - params_.initial_freeboard_m + jitter,
                              0.3 * spec.pot_height_m, spec.pot_height_m);
    if (auto it = params_.stones.find(spec.id); it != params_.stones.end()) {
      s.stone_depth_m = it->second;
    } else if (uniform(key, 3) < params_.stone_probability) {
      s.stone_depth_m = params_.stone_depth_min_m +
                        uniform(key, 4) * (params_.stone_depth_max_m - params_.stone_depth_min_m);
    }
    if (s.stone_depth_m > 0.0) s.stone_depth_m = std::min(s.stone_depth_m, 0.9 * s.surface0_m);
    s.seed = static_cast<std::uint32_t>(mix(key ^ 0x5ce9eULL) & 0xffffffffULL);
    s.key = key;
    s.et_factor = std::exp(params_.et_factor_sigma * normal(key, 17) -
                           0.5 * params_.et_factor_sigma * params_.et_factor_sigma);
    s.vigour = std::exp(params_.plant.vigour_sigma * normal(key, 23) -
                        0.5 * params_.plant.vigour_sigma * params_.plant.vigour_sigma);
    s.soil = draw_soil_properties(spec.texture, params_.physics, mix(key ^ 0x5011ULL));
    index_[spec.id] = states_.size();
    ids_.push_back(spec.id);
    states_.push_back(s);
  }
}

double World::eto_of_day(long day_index) const {
  if (params_.climate.enabled) {
    const double d0 = static_cast<double>(day_index) * kDay;
    return climate_.eto_between(d0, d0 + kDay);
  }
  if (params_.eto_variation <= 0.0) return params_.eto_mm_per_day;
  const double z = normal(mix(seed_ ^ 0xe70ULL), static_cast<std::uint64_t>(day_index));
  return params_.eto_mm_per_day * std::clamp(1.0 + params_.eto_variation * z, 0.2, 1.8);
}

double World::eto_between(double t0, double t1) const {
  if (!(t1 > t0)) return 0.0;
  if (params_.climate.enabled) return climate_.eto_between(t0, t1);
  const double sr = params_.sunrise_h * 3600.0;
  const double ss = params_.sunset_h * 3600.0;
  // Cumulative fraction of the day's ET0 at second-of-day x.
  auto frac = [&](double x) {
    if (x <= sr) return 0.0;
    if (x >= ss) return 1.0;
    return 0.5 * (1.0 - std::cos(std::numbers::pi * (x - sr) / (ss - sr)));
  };
  double total = 0.0;
  long d = static_cast<long>(std::floor(t0 / kDay));
  const long d_end = static_cast<long>(std::floor(t1 / kDay));
  for (; d <= d_end; ++d) {
    const double day0 = static_cast<double>(d) * kDay;
    const double a = std::max(t0, day0) - day0;
    const double b = std::min(t1, day0 + kDay) - day0;
    if (b <= a) continue;
    total += eto_of_day(d) * (frac(b) - frac(a));
  }
  return total;
}

void World::step(double dt_s) {
  if (!std::isfinite(dt_s) || dt_s < 0.0) {
    throw std::invalid_argument("World::step: dt must be finite and >= 0");
  }
  const double t_end = now_s_ + dt_s;
  while (now_s_ < t_end) {
    const double next_day = (std::floor(now_s_ / kDay) + 1.0) * kDay;
    const double t1 = std::min({t_end, now_s_ + params_.max_substep_s, next_day});
    substep(now_s_, t1);
    now_s_ = t1;
  }
}

void World::advance_to(double t_s) {
  if (t_s > now_s_) step(t_s - now_s_);
}

void World::substep(double t0, double t1) {
  const double et0 = eto_between(t0, t1);
  const double dt_days = (t1 - t0) / kDay;
  const double mid_day = 0.5 * (t0 + t1) / kDay;
  const long day_index = static_cast<long>(std::floor(t0 / kDay));
  for (auto& s : states_) {
    const auto& spec = spec_of(s);
    const double taw = spec.taw_mm();
    const double raw = spec.raw_mm();
    const double kc = kc_of(s, mid_day);
    const double ks = water_stress_coefficient(s.depletion_mm, taw, raw);
    const double etc = kc * s.et_factor * et0;
    const double eta = std::min(ks * etc, taw - s.depletion_mm);
    s.depletion_mm = std::clamp(s.depletion_mm + eta, 0.0, taw);
    s.et_actual_mm += std::max(eta, 0.0);
    s.et_potential_mm += etc;
    if (s.depletion_mm > raw) {
      s.stress_days += dt_days;
      if (s.last_stress_day != day_index) {
        s.last_stress_day = day_index;
        ++s.stress_day_count;
      }
    }
    settle(s, params_.settle_per_day_m * dt_days);
  }
}

void World::settle(State& s, double amount_m) {
  if (params_.max_settling_m <= 0.0 || amount_m <= 0.0) return;
  s.settling_m += amount_m * std::max(0.0, 1.0 - s.settling_m / params_.max_settling_m);
  s.settling_m = std::min(s.settling_m, params_.max_settling_m);
}

World::State& World::state(const std::string& id) {
  auto it = index_.find(id);
  if (it == index_.end()) throw std::out_of_range("unknown container '" + id + "'");
  return states_[it->second];
}

const World::State& World::state(const std::string& id) const {
  auto it = index_.find(id);
  if (it == index_.end()) throw std::out_of_range("unknown container '" + id + "'");
  return states_[it->second];
}

bool World::has(const std::string& id) const { return index_.count(id) != 0; }

IrrigationResult World::apply_irrigation(const std::string& id, double litres) {
  State& s = state(id);
  if (!std::isfinite(litres) || litres < 0.0) {
    throw std::invalid_argument("apply_irrigation: volume must be finite and >= 0");
  }
  IrrigationResult r;
  r.applied_l = litres;
  r.depletion_before_mm = s.depletion_mm;
  const double mm = litres / spec_of(s).soil_area_m2();  // 1 L over 1 m2 = 1 mm
  double excess_mm = std::max(0.0, mm - s.depletion_mm);
  if (excess_mm < 1e-9) excess_mm = 0.0;  // refilling exactly to FC is not drainage
  s.depletion_mm = std::max(0.0, s.depletion_mm - mm);
  r.drained_l = spec_of(s).litres_for_mm(excess_mm);
  r.depletion_after_mm = s.depletion_mm;
  s.applied_l += litres;
  s.drained_l += r.drained_l;
  if (litres > 0.0) {
    ++s.irrigations;
    settle(s, params_.settle_per_irrigation_m);
  }
  return r;
}

void World::set_at_workstation(const std::string& id, bool at) {
  State& s = state(id);
  if (at && !s.at_workstation) ++s.arrivals;  // a new visit: new light, a new spot for the tip
  s.at_workstation = at;
}

ContainerTruth World::make_truth(const State& s) const {
  const auto& spec = spec_of(s);
  ContainerTruth t;
  t.container_id = spec.id;
  t.texture = common::texture_name(spec.texture);
  t.field_capacity = spec.field_capacity;
  t.wilting_point = spec.wilting_point;
  t.depletion_mm = s.depletion_mm;
  t.taw_mm = spec.taw_mm();
  t.raw_mm = spec.raw_mm();
  t.vwc = spec.field_capacity - s.depletion_mm / (1000.0 * spec.root_depth_m);
  t.available_water_pct = t.taw_mm > 0.0 ? 100.0 * (1.0 - s.depletion_mm / t.taw_mm) : 0.0;
  t.kc = kc_of(s, day());
  if (params_.plant.enabled) {
    t.leaf_area_m2 = leaf_area_m2(params_.plant, day() - spec.planted_day, s.vigour);
    t.leaf_area_index = t.leaf_area_m2 / spec.soil_area_m2();
    t.plant_height_m = plant_height_m(params_.plant, t.leaf_area_m2, s.vigour);
  }
  t.et_factor = s.et_factor;
  t.ks = water_stress_coefficient(s.depletion_mm, t.taw_mm, t.raw_mm);
  // What the sensors see of the soil: the world's own physics of this container's soil. The
  // per-visit draws (where the tip lands, the daylight on the workstation) change on arrival.
  const PhysicsParams& ph = params_.physics;
  const SoilState st{t.vwc, spec.field_capacity, spec.wilting_point,
                     soil_temperature_c(s.soil, ph, now_s_)};
  const auto visit = static_cast<std::uint64_t>(s.arrivals);
  const std::uint64_t vkey = mix(s.key ^ 0x7151ULL);
  t.soil = s.soil;
  t.arrivals = s.arrivals;
  t.soil_temperature_c = st.temperature_c;
  t.soil_stiffness_n_per_m =
      soil_stiffness(s.soil, ph, st, std::exp(ph.stiffness_visit_sigma * normal(vkey, 2 * visit)));
  t.soil_reflectance = soil_reflectance(s.soil, ph, st);
  t.light_gain =
      ph.light_gain * std::max(0.5, 1.0 + ph.light_visit_sigma * normal(vkey, 2 * visit + 1));
  t.probe_resistance_ohm = probe_resistance_ohm(s.soil, ph, st);
  t.soil_surface_height_m = s.surface0_m - s.settling_m;
  t.pot_height_m = spec.pot_height_m;
  t.pot_top_diameter_m = spec.pot_top_diameter_m;
  t.pot_bottom_diameter_m = spec.pot_bottom_diameter_m;
  t.stone_depth_m = s.stone_depth_m;
  t.at_workstation = s.at_workstation;
  t.seed = s.seed;
  t.applied_l = s.applied_l;
  t.drained_l = s.drained_l;
  t.et_actual_mm = s.et_actual_mm;
  t.stress_days = s.stress_days;
  t.irrigations = s.irrigations;
  return t;
}

ContainerTruth World::truth(const std::string& id) const { return make_truth(state(id)); }

std::vector<ContainerTruth> World::truths() const {
  std::vector<ContainerTruth> out;
  out.reserve(states_.size());
  for (const auto& s : states_) out.push_back(make_truth(s));
  return out;
}

double World::min_available_water_pct() const {
  double m = 100.0;
  for (const auto& s : states_) {
    const double taw = spec_of(s).taw_mm();
    m = std::min(m, taw > 0.0 ? 100.0 * (1.0 - s.depletion_mm / taw) : 0.0);
  }
  return m;
}

WorldTotals World::totals() const {
  WorldTotals t;
  for (const auto& s : states_) {
    t.water_applied_l += s.applied_l;
    t.drained_l += s.drained_l;
    t.stress_days += s.stress_days;
    t.stress_day_count += s.stress_day_count;
    t.et_actual_l += spec_of(s).litres_for_mm(s.et_actual_mm);
    t.et_potential_l += spec_of(s).litres_for_mm(s.et_potential_mm);
    t.irrigations += s.irrigations;
  }
  t.sim_days = (now_s_ - start_s_) / kDay;
  return t;
}

}  // namespace iwm::sim
