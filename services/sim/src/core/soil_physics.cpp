#include "iwm/sim/soil_physics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "random.hpp"

namespace iwm::sim {

namespace {

/// Cell constant of the two pads, 1/m: R = K / sigma_b (two 25 mm pads, 10 mm apart).
constexpr double kCellConstantPerM = 50.0;
/// Organic matter darkens the dry soil: reflectance x exp(-kOmDarkening (OM - OM_ref)).
constexpr double kOmDarkeningPerPct = 0.10;
/// Bulk density exponent of the stiffness (cone index ~ rho_b^c, c ~ 3-6 in Busscher 1990).
constexpr double kBulkDensityExponent = 4.0;
/// Per-channel exponent of the wet darkening (R, G, B): wet soils lose more blue than red.
constexpr std::array<double, 3> kChannelDarkening{0.92, 1.0, 1.12};
/// Relative water content is held in [0, this] (ponding after irrigation changes nothing more).
constexpr double kMaxRelativeWater = 1.3;

void require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("PhysicsParams: ") + what);
}

}  // namespace

TextureConstants texture_constants(common::Texture t) {
  using common::Texture;
  switch (t) {
    case Texture::Coarse:  // sand / loamy sand: light, yellowish, loose, resistive
      return {{0.44, 0.355, 0.25}, 1.0, 0.62, 1.2, 0.25, 2000.0, 1.58, 1.55, 2.0, 0.0005, 3000.0};
    case Texture::ModeratelyCoarse:  // sandy loam
      return {{0.37, 0.295, 0.21}, 1.5, 0.62, 1.2, 0.25, 1500.0, 2.8, 1.50, 1.9, 0.001, 2400.0};
    case Texture::Medium:  // loam / silt loam
      return {{0.33, 0.252, 0.18}, 2.0, 0.62, 1.2, 0.25, 1200.0, 3.8, 1.40, 1.85, 0.002, 1800.0};
    case Texture::Fine:  // clay loam / clay: dark, reddish, hard when dry, conductive
      return {{0.28, 0.19, 0.135}, 2.5, 0.62, 1.2, 0.25, 900.0, 7.5, 1.25, 1.7, 0.005, 1200.0};
  }
  return texture_constants(Texture::Medium);
}

void validate(const PhysicsParams& p) {
  require(std::isfinite(p.colour_scale) && p.colour_scale > 0.0 && p.colour_scale <= 2.0,
          "colour_scale must be in (0, 2]");
  require(std::isfinite(p.stiffness_scale) && p.stiffness_scale > 0.0 && p.stiffness_scale <= 100.0,
          "stiffness_scale must be in (0, 100]");
  require(std::isfinite(p.probe_exponent_scale) && p.probe_exponent_scale >= 0.5 &&
              p.probe_exponent_scale <= 2.0,
          "probe_exponent_scale must be in [0.5, 2]");
  require(std::isfinite(p.light_gain) && p.light_gain > 0.0 && p.light_gain <= 3.0,
          "light_gain must be in (0, 3]");
  for (double s : {p.light_visit_sigma, p.organic_matter_sigma_pct, p.bulk_density_sigma,
                   p.stiffness_container_sigma, p.stiffness_visit_sigma, p.salinity_sigma,
                   p.soil_temperature_sigma_c, p.soil_temperature_swing_c}) {
    require(std::isfinite(s) && s >= 0.0 && s <= 10.0, "spreads must be in [0, 10]");
  }
  require(std::isfinite(p.pore_water_ec_ds_per_m) && p.pore_water_ec_ds_per_m > 0.0,
          "pore_water_ec_ds_per_m must be > 0");
  require(std::isfinite(p.soil_temperature_c) && p.soil_temperature_c > -5.0 &&
              p.soil_temperature_c < 50.0,
          "soil_temperature_c must be in (-5, 50)");
}

SoilProperties draw_soil_properties(common::Texture t, const PhysicsParams& p, std::uint64_t key) {
  using detail::normal;
  const TextureConstants c = texture_constants(t);
  SoilProperties s;
  s.texture = t;
  s.organic_matter_pct =
      std::max(0.2, c.organic_matter_ref_pct + p.organic_matter_sigma_pct * normal(key, 101));
  s.bulk_density_g_cm3 = std::clamp(c.bulk_density_ref_g_cm3 + p.bulk_density_sigma * normal(key, 102),
                                    0.9, 1.9);
  s.stiffness_factor = std::exp(p.stiffness_container_sigma * normal(key, 103));
  s.pore_water_ec_ds_per_m =
      p.pore_water_ec_ds_per_m * std::max(0.3, 1.0 + p.salinity_sigma * normal(key, 104));
  s.temperature_offset_c = p.soil_temperature_sigma_c * normal(key, 105);
  return s;
}

std::array<double, 3> soil_reflectance(const SoilProperties& s, const PhysicsParams& p,
                                       const SoilState& st) {
  const TextureConstants c = texture_constants(s.texture);
  const double theta_ad = c.air_dry_fraction * st.wilting_point;
  const double span = std::max(1e-6, st.field_capacity - theta_ad);
  const double w = std::clamp((st.vwc - theta_ad) / span, 0.0, kMaxRelativeWater);
  // Exponential darkening normalised so that it reaches darkening_max at field capacity.
  const double g = (1.0 - std::exp(-c.darkening_shape * w)) / (1.0 - std::exp(-c.darkening_shape));
  const double wet = std::max(0.05, 1.0 - c.darkening_max * g);
  const double om = std::exp(-kOmDarkeningPerPct * (s.organic_matter_pct - c.organic_matter_ref_pct));
  std::array<double, 3> rho{};
  for (std::size_t i = 0; i < 3; ++i) {
    rho[i] = std::clamp(c.dry_reflectance[i] * p.colour_scale * om * std::pow(wet, kChannelDarkening[i]),
                        0.0, 1.0);
  }
  return rho;
}

double soil_stiffness(const SoilProperties& s, const PhysicsParams& p, const SoilState& st,
                      double insertion_factor) {
  const TextureConstants c = texture_constants(s.texture);
  const double theta_ad = c.air_dry_fraction * st.wilting_point;
  const double theta = std::clamp(st.vwc, std::max(theta_ad, 1e-3), kMaxRelativeWater * st.field_capacity);
  const double moisture = std::pow(theta / st.field_capacity, -c.stiffness_exponent);
  const double density = std::pow(s.bulk_density_g_cm3 / c.bulk_density_ref_g_cm3, kBulkDensityExponent);
  return c.stiffness_fc_n_per_m * moisture * density * s.stiffness_factor * p.stiffness_scale *
         insertion_factor;
}

double probe_resistance_ohm(const SoilProperties& s, const PhysicsParams& p, const SoilState& st) {
  const TextureConstants c = texture_constants(s.texture);
  constexpr double kThetaRef = 0.25;
  const double sigma_w_mean = 0.1 * p.pore_water_ec_ds_per_m;  // dS/m -> S/m
  // A is fixed so that the mean soil of the texture has resistance_ref_ohm at theta_ref, 25 degC.
  const double sigma_ref = kCellConstantPerM / c.resistance_ref_ohm;
  const double a = (sigma_ref - c.surface_conductivity_s_per_m) /
                   (sigma_w_mean * std::pow(kThetaRef, c.archie_exponent));
  const double n = c.archie_exponent * p.probe_exponent_scale;
  const double theta = std::max(st.vwc, 1e-3);
  const double sigma25 =
      0.1 * s.pore_water_ec_ds_per_m * a * std::pow(theta, n) + c.surface_conductivity_s_per_m;
  // Sheets & Hendrickx (1995): sigma_25 = sigma_T (0.4470 + 1.4034 exp(-T / 26.815)), scaled
  // by its value at 25 degC (0.99945) so that it is exactly 1 there.
  auto sheets = [](double t) { return 0.4470 + 1.4034 * std::exp(-t / 26.815); };
  const double f_t = sheets(st.temperature_c) / sheets(25.0);
  const double sigma_t = sigma25 / f_t;
  return std::min(1.0e7, kCellConstantPerM / sigma_t);
}

double soil_temperature_c(const SoilProperties& s, const PhysicsParams& p, double t_s) {
  const double hour = std::fmod(t_s / 3600.0, 24.0);
  return p.soil_temperature_c + s.temperature_offset_c +
         p.soil_temperature_swing_c * std::sin(2.0 * std::numbers::pi * (hour - 9.0) / 24.0);
}

}  // namespace iwm::sim
