#pragma once
// The simulated world's own soil physics: what each container's soil looks like, how hard it
// is and how it conducts, as functions of its water content, temperature and its own persistent
// properties (organic matter, bulk density, pore-water salinity). The simulated camera, arm and
// probe render from these through SimTruth; no estimator of iwm shares them. The forms follow
// the soil-physics literature (docs/world.md) and deliberately are not the forms the
// assessment calibrates (linear L* and log-linear stiffness in available water, a power law of
// resistance): a real soil differs from any calibrated approximation, and so does this one.
// Pure: no DDS, no estimator headers.

#include <array>
#include <cstdint>

#include "iwm/common/greenhouse.hpp"

namespace iwm::sim {

/// World-wide physics knobs (config `sim.physics.*`). The *_scale factors move the whole
/// world away from what a calibration saw (robustness runs: soil colour +-20 %, stiffness
/// x0.5 / x2, probe exponent +-15 %, light +-30 %).
struct PhysicsParams {
  double colour_scale = 1.0;          ///< multiplies every dry soil reflectance
  double stiffness_scale = 1.0;       ///< multiplies every soil stiffness
  double probe_exponent_scale = 1.0;  ///< multiplies the saturation exponent n
  double light_gain = 0.9;            ///< workstation illuminance, relative (1: white at 255)
  double light_visit_sigma = 0.03;    ///< relative 1-sigma of the light per visit (daylight)
  double organic_matter_sigma_pct = 0.6;  ///< between-container 1-sigma of organic matter, %
  double bulk_density_sigma = 0.04;       ///< between-container 1-sigma of bulk density, g/cm3
  double stiffness_container_sigma = 0.08;  ///< ln-sigma of a container's extra stiffness factor
  double stiffness_visit_sigma = 0.08;      ///< ln-sigma per insertion (where the tip lands)
  double salinity_sigma = 0.08;             ///< relative 1-sigma of pore-water EC per container
  double pore_water_ec_ds_per_m = 1.2;      ///< mean pore-water electrical conductivity, dS/m
  double soil_temperature_c = 22.0;         ///< mean soil temperature, degC
  double soil_temperature_sigma_c = 1.0;    ///< between-container 1-sigma, degC
  double soil_temperature_swing_c = 2.5;    ///< amplitude of the daily cycle, degC (peak 15 h)
};

/// One container's persistent soil properties, drawn once from the world seed.
struct SoilProperties {
  common::Texture texture = common::Texture::Medium;
  double organic_matter_pct = 2.0;   ///< soil organic matter, % by mass
  double bulk_density_g_cm3 = 1.35;  ///< dry bulk density
  double stiffness_factor = 1.0;     ///< other mechanical differences (roots, compaction)
  double pore_water_ec_ds_per_m = 1.2;
  double temperature_offset_c = 0.0;  ///< this container's mean soil temperature minus the mean
};

/// Per-texture constants of the world (see docs/world.md for the sources of each).
struct TextureConstants {
  std::array<double, 3> dry_reflectance;  ///< linear sRGB reflectance of the mineral soil, dry
  double organic_matter_ref_pct;          ///< organic matter the dry reflectance is given at
  double darkening_max;      ///< fraction of the dry reflectance lost at field capacity
  double darkening_shape;    ///< curvature c of the exponential darkening (Lobell & Asner 2002)
  double air_dry_fraction;   ///< air-dry water content as a fraction of theta_WP
  double stiffness_fc_n_per_m;   ///< contact stiffness at field capacity, reference density
  double stiffness_exponent;     ///< b of k ~ theta^-b (Busscher 1990)
  double bulk_density_ref_g_cm3;
  double archie_exponent;        ///< saturation exponent n of sigma_b ~ sigma_w theta^n
  double surface_conductivity_s_per_m;  ///< clay surface conduction (Rhoades et al. 1989)
  double resistance_ref_ohm;     ///< pad resistance at theta = 0.25, 25 degC, mean salinity
};
TextureConstants texture_constants(common::Texture t);

/// Draws a container's persistent properties (deterministic in `key`).
SoilProperties draw_soil_properties(common::Texture t, const PhysicsParams& p, std::uint64_t key);

/// The soil state the sensors see at one moment.
struct SoilState {
  double vwc = 0.2;             ///< m3/m3
  double field_capacity = 0.3;  ///< m3/m3
  double wilting_point = 0.15;  ///< m3/m3
  double temperature_c = 22.0;
};

/// Linear sRGB reflectance of the soil surface (0..1 per channel): the dry colour darkened by
/// organic matter (Baumgardner et al. 1985: reflectance falls roughly exponentially with organic
/// matter) and by water, as an exponential in the relative water content that saturates near
/// field capacity (Lobell & Asner 2002), slightly stronger in blue than in red (wet soils look
/// more saturated).
std::array<double, 3> soil_reflectance(const SoilProperties& s, const PhysicsParams& p,
                                       const SoilState& st);

/// Contact stiffness the probe tip meets, N/m: a power law of water content and bulk density
/// (Busscher 1990, cone index ~ a theta^-b rho^c), times the container's own factor, for a given
/// per-insertion factor (1: the container's mean).
double soil_stiffness(const SoilProperties& s, const PhysicsParams& p, const SoilState& st,
                      double insertion_factor = 1.0);

/// Resistance between two clean, fully inserted pads, ohm: Archie's law with a clay surface
/// conduction term (sigma_b = sigma_w A theta^n + sigma_s, Rhoades et al. 1989) and the
/// non-linear temperature response of electrolytic conduction (Sheets & Hendrickx 1995).
double probe_resistance_ohm(const SoilProperties& s, const PhysicsParams& p, const SoilState& st);

/// Soil temperature of a container at time t_s (s since day 0, 00:00), degC.
double soil_temperature_c(const SoilProperties& s, const PhysicsParams& p, double t_s);

/// Throws std::invalid_argument naming the field for a value out of its physical range.
void validate(const PhysicsParams& p);

}  // namespace iwm::sim
