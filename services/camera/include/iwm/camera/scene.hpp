#pragma once
// Parameters of the simulated workstation scene and of the simulated D435 depth errors.
// Base frame L_0: +y towards the container, +z up, metres.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace iwm::camera {

/// \brief A tapered plastic pot with a rolled rim.
struct PotGeometry {
  double height_m = 0.18;           ///< table to top of rim
  double top_diameter_m = 0.20;     ///< outer diameter of the wall at the top (rim excluded)
  double bottom_diameter_m = 0.15;  ///< outer diameter at the bottom
  double wall_thickness_m = 0.003;
  double rim_width_m = 0.008;   ///< radial overhang of the rim beyond the wall
  double rim_height_m = 0.015;  ///< vertical extent of the rim band
  bool operator==(const PotGeometry&) const = default;
};

/// \brief A pepper-like plant: a stem and leaves (flattened ellipsoids) around it.
struct PlantParams {
  bool enabled = true;
  double stem_height_m = 0.22;  ///< above the soil
  double stem_radius_m = 0.005;
  double stem_offset_max_m = 0.015;  ///< max random offset of the stem from the pot axis
  int leaves = 8;
  double leaf_length_m = 0.07;
  double leaf_width_m = 0.04;
  double leaf_thickness_m = 0.003;
  double leaf_height_min = 0.35;  ///< lowest leaf attachment, fraction of the stem height
  bool operator==(const PlantParams&) const = default;
};

/// \brief The whole scene. The soil's colour is `soil_reflectance` when set (the world's truth
/// of that container), else a dry-to-wet blend by `wetness` (0 dry .. 1 at field capacity).
struct SceneParams {
  double table_z = 0.0;                   ///< table top z_TT
  Eigen::Vector2d pot_center{0.0, 0.55};  ///< pot axis (x, y)
  PotGeometry pot;
  double soil_surface_height_m = 0.14;  ///< mean soil surface above the pot bottom
  double soil_relief_m = 0.01;          ///< peak-to-peak bound of the soil relief
  double wetness = 0.5;
  /// Linear sRGB reflectance of the soil surface, 0..1 per channel (SimTruth), if known.
  std::optional<std::array<double, 3>> soil_reflectance;
  /// Illuminance of the workstation: linear radiance = reflectance x this x shading.
  double light_gain = 1.0;
  PlantParams plant;
  bool back_wall = true;
  double wall_distance_m = 0.45;       ///< wall plane y = pot_center.y + this
  bool neighbour = false;              ///< a second pot beside the first
  double neighbour_offset_x_m = 0.24;  ///< its axis at pot_center + (this, 0)
  /// A white reference label wrapped over the rim on the side facing the robot (-y): the
  /// rim's flat top and its outer band. The soil-surface service measures its L* to
  /// normalise the soil lightness.
  bool reference_patch = true;
  double reference_patch_width_m = 0.04;    ///< chord along x, m
  double reference_patch_height_m = 0.015;  ///< down the rim band (at most the band), m
  double table_half_width_m = 0.6;          ///< table spans x in [-w, w]
  double table_y_min_m = 0.25;              ///< and y in [y_min, y_max]
  double table_y_max_m = 1.1;
  double floor_drop_m = 0.75;  ///< floor at table_z - this
  std::uint32_t seed = 1;      ///< plant shape and soil relief
  bool operator==(const SceneParams&) const = default;
};

/// \brief D435 depth error model.
struct NoiseParams {
  bool enabled = true;
  double subpixel = 0.08;  ///< disparity RMS, pixels: sigma_z = z^2 * this / (f * b)
  double baseline_m = 0.050;
  double hole_probability = 0.003;        ///< random dropouts per pixel
  double flying_pixel_probability = 0.5;  ///< per pixel on a depth edge
  double edge_threshold_m = 0.015;        ///< depth step that makes an edge
  double grazing_cos_min = 0.10;          ///< |cos(view, normal)| below this: no return
  double rgb_sigma = 3.0;                 ///< colour noise, 8-bit levels
};

/// Wetness 0..1 from volumetric water content between wilting point and field capacity.
double wetness_from_vwc(double vwc, double field_capacity, double wilting_point);

/// What the simulated world says of one container that the scene needs (SimTruth's fields).
struct ContainerScene {
  double pot_height_m = 0.0;
  double pot_top_diameter_m = 0.0;
  double pot_bottom_diameter_m = 0.0;  ///< <= 0 or wider than the top: 0.75 x top
  double soil_surface_height_m = 0.0;  ///< above the pot bottom
  double vwc = 0.0, field_capacity = 0.0, wilting_point = 0.0;
  /// Linear sRGB reflectance of the soil; all zero: a world without optics (the scene's own
  /// wetness colour model is kept).
  std::array<double, 3> soil_reflectance{0.0, 0.0, 0.0};
  double light_gain = 1.0;
  std::uint32_t seed = 1;
  /// The plant the world grew (SimTruth); 0: the scene's configured plant is kept.
  double leaf_area_m2 = 0.0;
  double plant_height_m = 0.0;
};

/// A plant of `leaf_area_m2` (one-sided) and stem `height_m` above the soil in the renderer's
/// terms: more leaves as it grows (4 + 100 per m2, 3..14), each as long as makes their expected
/// area the total (width 0.57 of the length, the renderer's leaf-size draws included).
/// Unchanged when either is not a finite positive value.
void plant_from_growth(double leaf_area_m2, double height_m, PlantParams& plant);

/// Puts one container's pot, soil and light into `scene`. Returns the problem with the
/// container's values (and leaves the scene unchanged), empty when they were usable.
std::string apply_container(const ContainerScene& c, SceneParams& scene);

}  // namespace iwm::camera
