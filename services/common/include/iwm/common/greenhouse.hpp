#pragma once
// The greenhouse registry (section `greenhouse` of the config): the containers, their slots and
// soils, and the layout the UGV drives. Shared by the scheduler (its registry), the simulated
// world (the truth it starts from) and the UGV (travel distances). Pure: no DDS.

#include <Eigen/Core>

#include <map>
#include <string>
#include <vector>

#include "iwm/common/config.hpp"

namespace iwm::common {

/// NRCS feel-and-appearance soil texture groups.
enum class Texture { Coarse, ModeratelyCoarse, Medium, Fine };
const char* texture_name(Texture t);  ///< "coarse", "moderately_coarse", "medium", "fine"
/// Throws std::invalid_argument naming the value when unknown.
Texture texture_from_name(const std::string& name);
const std::vector<std::string>& texture_names();

/// Typical hydraulic properties of a texture group (FAO-56 Table 19 midpoints), m3/m3.
struct SoilHydraulics {
  double field_capacity;
  double wilting_point;
};
SoilHydraulics typical_hydraulics(Texture t);

struct ContainerSpec {
  std::string id;
  std::string slot;                 ///< slot name; its position is in Layout::slots
  std::string plant = "sweet_pepper";
  Texture texture = Texture::Medium;
  double field_capacity = 0.30;     ///< theta_FC, m3/m3
  double wilting_point = 0.15;      ///< theta_WP, m3/m3
  double pot_height_m = 0.18;
  double pot_top_diameter_m = 0.20;
  double pot_bottom_diameter_m = 0.15;
  double root_depth_m = 0.15;       ///< Z_r
  double depletion_fraction = 0.5;  ///< p of FAO-56 (RAW = p TAW)
  double planted_day = 0.0;         ///< day of the season the crop was planted (growth stage)

  /// Surface of the soil, m2 (top of the pot; water depth mm <-> litres uses this).
  double soil_area_m2() const;
  /// Total available water TAW = 1000 (theta_FC - theta_WP) Z_r, mm.
  double taw_mm() const;
  /// Readily available water RAW = p TAW, mm.
  double raw_mm() const;
  /// Litres for a depth of water in mm over the soil area.
  double litres_for_mm(double mm) const;
};

struct Layout {
  Eigen::Vector2d workstation{0.0, 0.0};  ///< where the UGV hands over, greenhouse frame, m
  Eigen::Vector2d ugv_home{0.0, -1.0};
  std::map<std::string, Eigen::Vector2d> slots;  ///< slot name -> position, m
};

struct Greenhouse {
  Layout layout;
  std::vector<ContainerSpec> containers;
  const ContainerSpec* find(const std::string& id) const;  ///< nullptr when unknown
};

/// Schema of the `greenhouse` section: `layout` (workstation [x,y], ugv_home [x,y], slots
/// {name: [x,y]}) and `containers` (list of maps with the ContainerSpec fields; field_capacity and
/// wilting_point default to the texture's typical values).
const Schema& greenhouse_schema();
/// Validates and converts; ConfigError names e.g. "greenhouse.containers[2].texture".
Greenhouse greenhouse_from(const Params& p);
Greenhouse load_greenhouse(const std::string& path);
/// A generated greenhouse of n containers in rows (for simulate-season and benchmarks),
/// textures cycling through the four groups, deterministic in `seed`.
Greenhouse make_greenhouse(int n, unsigned seed);

}  // namespace iwm::common
