#pragma once
// Forward (truth) physics of the soil as the sensors see it, per NRCS texture group. The
// simulated world, the sim camera, the sim arm and the sim probe use these as the truth; the
// assessment's inverse models have the same forms with their own (calibrated, hence slightly
// wrong) coefficients. Header-only, pure. docs/assessment.md gives the sources.
//
// available_water_frac a = (theta - theta_WP) / (theta_FC - theta_WP): 0 at the wilting point,
// 1 at field capacity (values outside 0..1 are allowed: drier than WP, wetter than FC).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "iwm/common/greenhouse.hpp"

namespace iwm::probe {

using common::Texture;

/// Coefficients of the forward models of one texture group.
struct SoilPhysics {
  // Feel: log-linear stiffness-moisture relation k(a) = k_dry exp(-beta a), beta = ln(k_dry/k_fc).
  double stiffness_dry_n_per_m;  ///< probe-tip contact stiffness at a = 0, N/m
  double stiffness_fc_n_per_m;   ///< at a = 1 (field capacity), N/m
  // Appearance: linear darkening L*(a) = L_dry - delta_l a (CIELAB L*, 0-100, D65 white).
  double lightness_dry;      ///< L* of the air-dry soil surface
  double lightness_drop_fc;  ///< L* lost between a = 0 and a = 1
  double chroma_dry;         ///< C*ab of the dry soil (chroma rises slightly when wet)
  double chroma_gain_fc;     ///< C*ab gained between a = 0 and a = 1
  // Probe: power law R(theta) = r_ref (theta / theta_ref)^-n at 25 degC (Archie-like).
  double resistance_ref_ohm;   ///< two-pad resistance at theta_ref, fully inserted, 25 degC
  double resistance_exponent;  ///< n
};

/// VWC at which resistance_ref_ohm is given, m3/m3.
inline constexpr double kThetaRef = 0.25;
/// Electrolytic conduction rises about 2 %/degC (USDA Handbook 60; Hayashi 2004).
inline constexpr double kResistanceTempCoeffPerC = 0.02;
inline constexpr double kResistanceRefTempC = 25.0;
/// Below this VWC the pads see an essentially open circuit; the power law is held here.
inline constexpr double kThetaFloor = 0.005;
/// Resistance of a probe in air / completely dry soil, ohm.
inline constexpr double kResistanceOpenOhm = 1.0e7;

/// Truth coefficients per texture. Coarse soils are less cohesive (softer when dry, less change
/// with water), lighter and more resistive; fine (clay) soils are hard when dry, plastic when
/// wet, darker, and conduct better through their exchange cations.
inline SoilPhysics soil_physics(Texture t) {
  switch (t) {
    case Texture::Coarse:
      return {8000.0, 2000.0, 62.0, 20.0, 18.0, 3.0, 3000.0, 2.0};
    case Texture::ModeratelyCoarse:
      return {12000.0, 1500.0, 55.0, 18.0, 20.0, 3.0, 2400.0, 1.9};
    case Texture::Medium:
      return {20000.0, 1200.0, 48.0, 16.0, 20.0, 2.5, 1800.0, 1.8};
    case Texture::Fine:
      return {40000.0, 800.0, 42.0, 14.0, 16.0, 2.0, 1200.0, 1.6};
  }
  return {20000.0, 1200.0, 48.0, 16.0, 20.0, 2.5, 1800.0, 1.8};
}

/// Soil contact stiffness the probe tip meets, N/m (excluding the robot's own compliance).
/// available_water_frac is clamped to [-0.2, 1.5] so the law is not extrapolated wildly.
inline double expected_stiffness_n_per_m(Texture t, double available_water_frac) {
  const SoilPhysics p = soil_physics(t);
  const double a = std::clamp(available_water_frac, -0.2, 1.5);
  const double beta = std::log(p.stiffness_dry_n_per_m / p.stiffness_fc_n_per_m);
  return p.stiffness_dry_n_per_m * std::exp(-beta * a);
}

/// Expected CIELAB L* of the soil surface under a D65-like reference illumination, 0-100.
/// Darkening saturates at field capacity (a > 1 is held at 1).
inline double expected_lightness(Texture t, double available_water_frac) {
  const SoilPhysics p = soil_physics(t);
  const double a = std::clamp(available_water_frac, 0.0, 1.0);
  return p.lightness_dry - p.lightness_drop_fc * a;
}

/// Expected CIELAB C*ab of the soil surface.
inline double expected_chroma(Texture t, double available_water_frac) {
  const SoilPhysics p = soil_physics(t);
  const double a = std::clamp(available_water_frac, 0.0, 1.0);
  return p.chroma_dry + p.chroma_gain_fc * a;
}

/// CIELAB hue angle h_ab of the soil, degrees (sands yellower, clays redder).
inline double soil_hue_deg(Texture t) {
  switch (t) {
    case Texture::Coarse:
      return 75.0;
    case Texture::ModeratelyCoarse:
      return 70.0;
    case Texture::Medium:
      return 65.0;
    case Texture::Fine:
      return 55.0;
  }
  return 65.0;
}

/// CIELAB (D65) -> 8-bit sRGB, clamped to the gamut. For renderers that want a colour of a
/// given L*, C*ab, h_ab (OpenCV's cvtColor(COLOR_BGR2Lab) of the result gives back L* within
/// about 0.5).
inline std::array<std::uint8_t, 3> lab_to_srgb8(double l, double a, double b) {
  const double fy = (l + 16.0) / 116.0, fx = fy + a / 500.0, fz = fy - b / 200.0;
  auto finv = [](double f) {
    return f > 6.0 / 29.0 ? f * f * f : 3.0 * (6.0 / 29.0) * (6.0 / 29.0) * (f - 4.0 / 29.0);
  };
  const double x = 0.95047 * finv(fx), y = finv(fy), z = 1.08883 * finv(fz);
  const double lin[3] = {3.2404542 * x - 1.5371385 * y - 0.4985314 * z,
                         -0.9692660 * x + 1.8760108 * y + 0.0415560 * z,
                         0.0556434 * x - 0.2040259 * y + 1.0572252 * z};
  std::array<std::uint8_t, 3> out{};
  for (int i = 0; i < 3; ++i) {
    const double c = std::clamp(lin[i], 0.0, 1.0);
    const double g = c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
    out[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(std::lround(255.0 * g));
  }
  return out;
}

/// The soil's expected colour as 8-bit sRGB {R, G, B} under the reference illumination:
/// L* = expected_lightness, C* = expected_chroma, h = soil_hue_deg.
inline std::array<std::uint8_t, 3> expected_soil_srgb(Texture t, double available_water_frac) {
  const double l = expected_lightness(t, available_water_frac);
  const double c = expected_chroma(t, available_water_frac);
  const double h = soil_hue_deg(t) * 3.14159265358979323846 / 180.0;
  return lab_to_srgb8(l, c * std::cos(h), c * std::sin(h));
}

/// Two-pad resistance of a fully inserted, clean probe, ohm, for VWC `vwc` (m3/m3) at soil
/// temperature `temp_c` (degC): R = r_ref (theta/theta_ref)^-n / (1 + 0.02 (T - 25)).
inline double probe_resistance_ohm(Texture t, double vwc, double temp_c) {
  const SoilPhysics p = soil_physics(t);
  const double theta = std::max(vwc, kThetaFloor);
  const double r25 = p.resistance_ref_ohm * std::pow(theta / kThetaRef, -p.resistance_exponent);
  const double temp_factor =
      std::max(0.2, 1.0 + kResistanceTempCoeffPerC * (temp_c - kResistanceRefTempC));
  return std::min(kResistanceOpenOhm, r25 / temp_factor);
}

/// a = (theta - theta_WP) / (theta_FC - theta_WP).
inline double available_water_frac(double vwc, double field_capacity, double wilting_point) {
  return (vwc - wilting_point) / (field_capacity - wilting_point);
}
inline double vwc_from_available_water(double frac, double field_capacity, double wilting_point) {
  return wilting_point + frac * (field_capacity - wilting_point);
}

}  // namespace iwm::probe
