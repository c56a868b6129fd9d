#include "iwm/common/greenhouse.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <set>
#include <stdexcept>

namespace iwm::common {

const std::vector<std::string>& texture_names() {
  static const std::vector<std::string> names{"coarse", "moderately_coarse", "medium", "fine"};
  return names;
}

const char* texture_name(Texture t) {
  switch (t) {
    case Texture::Coarse: return "coarse";
    case Texture::ModeratelyCoarse: return "moderately_coarse";
    case Texture::Medium: return "medium";
    case Texture::Fine: return "fine";
  }
  return "medium";
}

Texture texture_from_name(const std::string& name) {
  if (name == "coarse") return Texture::Coarse;
  if (name == "moderately_coarse") return Texture::ModeratelyCoarse;
  if (name == "medium") return Texture::Medium;
  if (name == "fine") return Texture::Fine;
  throw std::invalid_argument("unknown soil texture '" + name +
                              "' (coarse, moderately_coarse, medium, fine)");
}

SoilHydraulics typical_hydraulics(Texture t) {
  // FAO-56 Table 19 midpoints for the texture classes of each NRCS group:
  // coarse = sand / loamy sand, moderately coarse = sandy loam, medium = loam / silt loam,
  // fine = clay loam / clay.
  switch (t) {
    case Texture::Coarse: return {0.12, 0.05};
    case Texture::ModeratelyCoarse: return {0.23, 0.11};
    case Texture::Medium: return {0.27, 0.13};
    case Texture::Fine: return {0.36, 0.22};
  }
  return {0.27, 0.13};
}

double ContainerSpec::soil_area_m2() const {
  const double r = 0.5 * pot_top_diameter_m;
  return std::numbers::pi * r * r;
}
double ContainerSpec::taw_mm() const { return 1000.0 * (field_capacity - wilting_point) * root_depth_m; }
double ContainerSpec::raw_mm() const { return depletion_fraction * taw_mm(); }
// 1 mm over 1 m2 is 1 litre.
double ContainerSpec::litres_for_mm(double mm) const { return mm * soil_area_m2(); }

const ContainerSpec* Greenhouse::find(const std::string& id) const {
  for (const auto& c : containers) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

namespace {

Eigen::Vector2d xy(const YAML::Node& n, const std::string& path) {
  if (!n.IsSequence() || n.size() != 2) throw ConfigError(path, "expected [x, y] in metres");
  Eigen::Vector2d v;
  for (std::size_t i = 0; i < 2; ++i) {
    try {
      v[static_cast<Eigen::Index>(i)] = n[i].as<double>();
    } catch (const YAML::Exception&) {
      throw ConfigError(path + "[" + std::to_string(i) + "]", "expected a number");
    }
    if (!std::isfinite(v[static_cast<Eigen::Index>(i)])) throw ConfigError(path, "must be finite");
  }
  return v;
}

YAML::Node default_layout() {
  return YAML::Load(
      "workstation: [0.0, 0.0]\n"
      "ugv_home: [0.0, -1.0]\n"
      "slots: {A1: [2.0, 1.0], A2: [2.0, 2.0], B1: [4.0, 1.0], B2: [4.0, 2.0]}\n");
}

YAML::Node default_containers() {
  return YAML::Load(
      "- {id: pepper-01, slot: A1, texture: medium}\n"
      "- {id: pepper-02, slot: A2, texture: moderately_coarse}\n"
      "- {id: pepper-03, slot: B1, texture: fine}\n"
      "- {id: pepper-04, slot: B2, texture: coarse}\n");
}

ContainerSpec container_from(const YAML::Node& n, const std::string& path) {
  if (!n.IsMap()) throw ConfigError(path, "expected a map of container fields");
  static const std::set<std::string> known{
      "id", "slot", "plant", "texture", "field_capacity", "wilting_point", "pot_height_m",
      "pot_top_diameter_m", "pot_bottom_diameter_m", "root_depth_m", "depletion_fraction",
      "planted_day"};
  for (auto it = n.begin(); it != n.end(); ++it) {
    const auto k = it->first.as<std::string>();
    if (known.count(k) == 0) throw ConfigError(path + "." + k, "unknown container field");
  }
  ContainerSpec c;
  c.id = require_string(n, "id", path);
  if (c.id.empty()) throw ConfigError(path + ".id", "must not be empty");
  c.slot = require_string(n, "slot", path);
  c.plant = optional_string(n, "plant", path, c.plant);
  c.texture = texture_from_name(require_string(n, "texture", path, texture_names()));
  const auto h = typical_hydraulics(c.texture);
  c.field_capacity = optional_double(n, "field_capacity", path, h.field_capacity, 0.01, 0.7);
  c.wilting_point = optional_double(n, "wilting_point", path, h.wilting_point, 0.0, 0.6);
  if (c.wilting_point >= c.field_capacity) {
    throw ConfigError(path + ".wilting_point", "must be below field_capacity");
  }
  c.pot_height_m = optional_double(n, "pot_height_m", path, c.pot_height_m, 0.05, 1.0);
  c.pot_top_diameter_m = optional_double(n, "pot_top_diameter_m", path, c.pot_top_diameter_m, 0.05, 1.0);
  c.pot_bottom_diameter_m =
      optional_double(n, "pot_bottom_diameter_m", path, c.pot_bottom_diameter_m, 0.03, 1.0);
  c.root_depth_m = optional_double(n, "root_depth_m", path, c.root_depth_m, 0.02, c.pot_height_m);
  c.depletion_fraction = optional_double(n, "depletion_fraction", path, c.depletion_fraction, 0.1, 0.9);
  c.planted_day = optional_double(n, "planted_day", path, c.planted_day, -365.0, 365.0);
  return c;
}

}  // namespace

const Schema& greenhouse_schema() {
  static const Schema schema = [] {
    Schema s("greenhouse");
    s.add_node("layout",
               "workstation: [x, y], ugv_home: [x, y], slots: {name: [x, y]} (greenhouse frame, m)",
               default_layout());
    s.add_node("containers",
               "list of {id, slot, texture (coarse|moderately_coarse|medium|fine), field_capacity, "
               "wilting_point, pot_height_m, pot_top_diameter_m, pot_bottom_diameter_m, "
               "root_depth_m, depletion_fraction, planted_day, plant}",
               default_containers());
    return s;
  }();
  return schema;
}

Greenhouse greenhouse_from(const Params& p) {
  Greenhouse g;
  try {
    const YAML::Node& layout = p.get_node("layout");
    if (!layout.IsMap()) throw ConfigError("greenhouse.layout", "expected a map");
    if (layout["workstation"]) g.layout.workstation = xy(layout["workstation"], "greenhouse.layout.workstation");
    if (layout["ugv_home"]) g.layout.ugv_home = xy(layout["ugv_home"], "greenhouse.layout.ugv_home");
    const YAML::Node slots = layout["slots"];
    if (!slots || !slots.IsMap() || slots.size() == 0) {
      throw ConfigError("greenhouse.layout.slots", "expected a non-empty map {name: [x, y]}");
    }
    for (auto it = slots.begin(); it != slots.end(); ++it) {
      const auto name = it->first.as<std::string>();
      g.layout.slots[name] = xy(it->second, "greenhouse.layout.slots." + name);
    }
    const YAML::Node& list = p.get_node("containers");
    if (!list.IsSequence() || list.size() == 0) {
      throw ConfigError("greenhouse.containers", "expected a non-empty list of containers");
    }
    std::set<std::string> ids;
    std::set<std::string> used_slots;
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string path = "greenhouse.containers[" + std::to_string(i) + "]";
      ContainerSpec c = container_from(list[i], path);
      if (!ids.insert(c.id).second) throw ConfigError(path + ".id", "duplicate id '" + c.id + "'");
      if (g.layout.slots.count(c.slot) == 0) {
        throw ConfigError(path + ".slot", "slot '" + c.slot + "' is not in greenhouse.layout.slots");
      }
      if (!used_slots.insert(c.slot).second) {
        throw ConfigError(path + ".slot", "slot '" + c.slot + "' holds another container already");
      }
      g.containers.push_back(std::move(c));
    }
  } catch (const ConfigError& e) {
    if (!e.origin().empty()) throw;
    throw ConfigError(e.key(), e.problem(), p.origin());
  } catch (const std::invalid_argument& e) {
    throw ConfigError("greenhouse.containers", e.what(), p.origin());
  }
  return g;
}

Greenhouse load_greenhouse(const std::string& path) {
  return greenhouse_from(greenhouse_schema().load_file(path));
}

Greenhouse make_greenhouse(int n, unsigned seed) {
  if (n <= 0) throw std::invalid_argument("make_greenhouse: n must be positive");
  Greenhouse g;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.02, 0.02);
  const int per_row = 12;
  for (int i = 0; i < n; ++i) {
    const int row = i / per_row;
    const int col = i % per_row;
    ContainerSpec c;
    char buf[32];
    std::snprintf(buf, sizeof(buf), "c%04d", i + 1);
    c.id = buf;
    std::snprintf(buf, sizeof(buf), "R%02dS%02d", row + 1, col + 1);
    c.slot = buf;
    c.texture = static_cast<Texture>(i % 4);
    const auto h = typical_hydraulics(c.texture);
    c.field_capacity = h.field_capacity + jitter(rng);
    c.wilting_point = h.wilting_point + 0.5 * jitter(rng);
    c.planted_day = -static_cast<double>(rng() % 30);
    g.layout.slots[c.slot] = {2.0 + 0.6 * col, 1.0 + 1.5 * row};
    g.containers.push_back(c);
  }
  return g;
}

}  // namespace iwm::common
