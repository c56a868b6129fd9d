#include "iwm/common/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace iwm::common {
namespace {

std::string type_name(ParamType t) {
  switch (t) {
    case ParamType::Bool: return "bool";
    case ParamType::Int: return "integer";
    case ParamType::Double: return "number";
    case ParamType::String: return "string";
    case ParamType::DoubleList: return "list of numbers";
    case ParamType::Node: return "structure";
  }
  return "?";
}

std::string scalar_text(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a map";
  return "nothing";
}

// Parses a YAML scalar as a finite double; nullopt when it is not a number.
std::optional<double> as_number(const YAML::Node& n) {
  if (!n.IsScalar()) return std::nullopt;
  const std::string& s = n.Scalar();
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) {
    // YAML spellings of special floats are refused on purpose: config must be finite.
    return std::nullopt;
  }
  return v;
}

std::string format_number(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

void check_bounds(const ParamSpec& spec, double v, const std::string& key) {
  if (!std::isfinite(v)) throw ConfigError(key, "must be finite, got " + format_number(v));
  if (spec.min && v < *spec.min) {
    throw ConfigError(key, "must be >= " + format_number(*spec.min) +
                               (spec.unit.empty() ? "" : " " + spec.unit) + ", got " +
                               format_number(v));
  }
  if (spec.max && v > *spec.max) {
    throw ConfigError(key, "must be <= " + format_number(*spec.max) +
                               (spec.unit.empty() ? "" : " " + spec.unit) + ", got " +
                               format_number(v));
  }
}

ParamValue convert(const ParamSpec& spec, const YAML::Node& n, const std::string& key) {
  switch (spec.type) {
    case ParamType::Bool: {
      if (n.IsScalar()) {
        const std::string& s = n.Scalar();
        if (s == "true" || s == "True" || s == "yes" || s == "on") return true;
        if (s == "false" || s == "False" || s == "no" || s == "off") return false;
      }
      throw ConfigError(key, "expected true or false, got " + scalar_text(n));
    }
    case ParamType::Int: {
      auto v = as_number(n);
      if (!v || std::floor(*v) != *v) {
        throw ConfigError(key, "expected an integer, got " + scalar_text(n));
      }
      check_bounds(spec, *v, key);
      return static_cast<std::int64_t>(*v);
    }
    case ParamType::Double: {
      auto v = as_number(n);
      if (!v) throw ConfigError(key, "expected a number, got " + scalar_text(n));
      check_bounds(spec, *v, key);
      return *v;
    }
    case ParamType::String: {
      if (!n.IsScalar()) throw ConfigError(key, "expected a string, got " + scalar_text(n));
      const std::string s = n.Scalar();
      if (!spec.choices.empty()) {
        bool ok = false;
        for (const auto& c : spec.choices) ok = ok || c == s;
        if (!ok) {
          std::string list;
          for (const auto& c : spec.choices) list += (list.empty() ? "" : ", ") + c;
          throw ConfigError(key, "must be one of {" + list + "}, got '" + s + "'");
        }
      }
      return s;
    }
    case ParamType::DoubleList: {
      if (!n.IsSequence()) throw ConfigError(key, "expected a list of numbers, got " + scalar_text(n));
      std::vector<double> out;
      for (std::size_t i = 0; i < n.size(); ++i) {
        const std::string ik = key + "[" + std::to_string(i) + "]";
        auto v = as_number(n[i]);
        if (!v) throw ConfigError(ik, "expected a number, got " + scalar_text(n[i]));
        check_bounds(spec, *v, ik);
        out.push_back(*v);
      }
      if (spec.list_size && out.size() != *spec.list_size) {
        throw ConfigError(key, "expected " + std::to_string(*spec.list_size) + " numbers, got " +
                                   std::to_string(out.size()));
      }
      return out;
    }
    case ParamType::Node:
      return YAML::Clone(n);
  }
  throw ConfigError(key, "unsupported type");
}

// Collects "a.b.c" paths of the leaves (and of declared Node keys) in `node`.
void collect_keys(const YAML::Node& node, const std::string& prefix,
                  const std::set<std::string>& node_keys, std::vector<std::string>& out) {
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string k = prefix.empty() ? it->first.as<std::string>()
                                         : prefix + "." + it->first.as<std::string>();
    if (it->second.IsMap() && node_keys.count(k) == 0) {
      collect_keys(it->second, k, node_keys, out);
    } else {
      out.push_back(k);
    }
  }
}

YAML::Node lookup(const YAML::Node& root, const std::string& dotted) {
  // yaml-cpp's Node::operator= writes through to the referenced node; reset() rebinds.
  YAML::Node cur;
  cur.reset(root);
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', start);
    const std::string part = dotted.substr(start, dot == std::string::npos ? dot : dot - start);
    if (!cur.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node next = static_cast<const YAML::Node&>(cur)[part];
    if (!next.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    cur.reset(next);
    if (dot == std::string::npos) return cur;
    start = dot + 1;
  }
}

// Sections a config file may hold; a typo in a section name is an error, not a silent default.
const std::set<std::string>& known_sections() {
  static const std::set<std::string> s{"workstation", "greenhouse", "sim",   "camera",
                                       "soil_surface", "arm",        "probe", "ugv",
                                       "scheduler",    "assessment", "dashboard",
                                       "ros2"};
  return s;
}

}  // namespace

ConfigError::ConfigError(std::string key, std::string problem, std::string origin)
    : std::runtime_error((origin.empty() ? "" : origin + ": ") + "key '" + key + "': " + problem),
      key_(std::move(key)),
      problem_(std::move(problem)),
      origin_(std::move(origin)) {}

Schema::Schema(std::string section) : section_(std::move(section)) {}

Schema& Schema::add(ParamSpec spec) {
  for (const auto& s : specs_) {
    if (s.key == spec.key) throw std::logic_error("duplicate schema key " + spec.key);
  }
  specs_.push_back(std::move(spec));
  return *this;
}

Schema& Schema::add_bool(const std::string& key, bool def, const std::string& description) {
  return add({key, ParamType::Bool, def, "", description, {}, {}, {}, {}});
}
Schema& Schema::add_int(const std::string& key, std::int64_t def, const std::string& unit,
                        std::optional<double> min, std::optional<double> max,
                        const std::string& description) {
  return add({key, ParamType::Int, def, unit, description, min, max, {}, {}});
}
Schema& Schema::add_double(const std::string& key, double def, const std::string& unit,
                           std::optional<double> min, std::optional<double> max,
                           const std::string& description) {
  return add({key, ParamType::Double, def, unit, description, min, max, {}, {}});
}
Schema& Schema::add_string(const std::string& key, const std::string& def,
                           const std::string& description, std::vector<std::string> choices) {
  return add({key, ParamType::String, def, "", description, {}, {}, std::move(choices), {}});
}
Schema& Schema::add_double_list(const std::string& key, std::vector<double> def,
                                const std::string& unit, std::optional<std::size_t> size,
                                std::optional<double> min, std::optional<double> max,
                                const std::string& description) {
  return add({key, ParamType::DoubleList, std::move(def), unit, description, min, max, {}, size});
}
Schema& Schema::add_node(const std::string& key, const std::string& description, YAML::Node def) {
  return add({key, ParamType::Node, def, "", description, {}, {}, {}, {}});
}

Params Schema::defaults() const {
  Params p;
  p.origin_ = "defaults";
  for (const auto& s : specs_) {
    // A YAML::Node copy is a reference to the same node: clone so a loaded file can never
    // write through into the schema's default.
    if (const auto* n = std::get_if<YAML::Node>(&s.default_value)) {
      p.values_.emplace(s.key, YAML::Clone(*n));
    } else {
      p.values_.emplace(s.key, s.default_value);
    }
    p.specs_[s.key] = s;
  }
  return p;
}

namespace {

/// Deep merge: maps merge key by key, anything else in `src` replaces what `dst` had.
void merge_into(YAML::Node dst, const YAML::Node& src) {
  for (auto it = src.begin(); it != src.end(); ++it) {
    const auto key = it->first.as<std::string>();
    YAML::Node d = dst[key];
    if (d.IsMap() && it->second.IsMap()) {
      merge_into(d, it->second);
    } else {
      dst[key] = YAML::Clone(it->second);
    }
  }
}

}  // namespace

#ifndef IWM_DEFAULT_CONFIG_DIR
#define IWM_DEFAULT_CONFIG_DIR "config"
#endif

std::string config_dir() {
  if (const char* env = std::getenv("IWM_CONFIG_DIR"); env != nullptr && *env != '\0') return env;
  return IWM_DEFAULT_CONFIG_DIR;
}

Params Schema::load_file(const std::string& path) const {
  if (path.empty()) return defaults();
  std::ifstream in(path);
  if (!in) throw ConfigError(section_, "cannot open the config file", path);
  std::stringstream ss;
  ss << in.rdbuf();
  // A section may name a calibration file (`calibration_file`, relative to this file): the
  // values of our section in it are laid over the config's before everything is checked, so a
  // calibration is validated like the config and named in any error.
  const bool takes_calibration =
      std::any_of(specs_.begin(), specs_.end(),
                  [](const ParamSpec& s) { return s.key == "calibration_file"; });
  if (!takes_calibration) return load_string(ss.str(), path);
  YAML::Node root;
  try {
    root = YAML::Load(ss.str());
  } catch (const YAML::Exception&) {
    return load_string(ss.str(), path);  // reports the syntax error
  }
  const YAML::Node croot = root;
  if (!croot.IsMap() || !croot[section_].IsMap() || !croot[section_]["calibration_file"] ||
      !croot[section_]["calibration_file"].IsScalar()) {
    return load_node(root, path);
  }
  const auto name = croot[section_]["calibration_file"].as<std::string>();
  if (name.empty()) return load_node(root, path);
  // Relative: beside this config file, else the shipped config directory (config_dir(): a
  // section file such as config/sections/probe.yaml names the shipped calibration too).
  std::filesystem::path cal(name);
  if (cal.is_relative()) {
    const auto beside = std::filesystem::path(path).parent_path() / cal;
    const auto shipped = std::filesystem::path(config_dir()) / cal;
    cal = std::filesystem::exists(beside) || !std::filesystem::exists(shipped) ? beside : shipped;
  }
  const std::string key = section_ + ".calibration_file";
  YAML::Node calib;
  try {
    calib = YAML::LoadFile(cal.string());
  } catch (const YAML::BadFile&) {
    throw ConfigError(key, "cannot open the calibration file " + cal.string(), path);
  } catch (const YAML::Exception& e) {
    throw ConfigError(key, cal.string() + " is not valid YAML at line " +
                               std::to_string(e.mark.line + 1) + ": " + e.msg, path);
  }
  const YAML::Node ccal = calib;
  if (!ccal.IsMap()) throw ConfigError(key, cal.string() + " must be a map of sections", path);
  if (ccal[section_]) {
    if (!ccal[section_].IsMap()) {
      throw ConfigError(key, cal.string() + ": section '" + section_ + "' must be a map", path);
    }
    merge_into(root[section_], ccal[section_]);
  }
  return load_node(root, path + " (with " + cal.string() + ")");
}

Params Schema::load_string(const std::string& yaml, const std::string& origin) const {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw ConfigError(section_, "not valid YAML at line " + std::to_string(e.mark.line + 1) +
                                    ": " + e.msg, origin);
  }
  return load_node(root, origin);
}

// A function-try-block: yaml-cpp throws from as<>() on a document whose keys are not scalars
// (`? [a]: 1`, found by tests/fuzz); every such document is refused as malformed.
Params Schema::load_node(const YAML::Node& root, const std::string& origin) const try {
  Params p = defaults();
  p.origin_ = origin;
  if (!root.IsDefined() || root.IsNull()) return p;
  if (!root.IsMap()) throw ConfigError(section_, "the document must be a map", origin);

  // A file with section keys: check them all, take ours (absent: defaults).
  bool sectioned = false;
  for (auto it = root.begin(); it != root.end(); ++it) {
    if (known_sections().count(it->first.as<std::string>()) != 0) sectioned = true;
  }
  YAML::Node section;
  section.reset(root);
  if (sectioned) {
    for (auto it = root.begin(); it != root.end(); ++it) {
      const auto name = it->first.as<std::string>();
      if (known_sections().count(name) == 0) {
        throw ConfigError(name,
                          "unknown section (known: workstation, greenhouse, sim, camera, "
                          "soil_surface, arm, probe, ugv, scheduler, assessment, dashboard, ros2)",
                          origin);
      }
    }
    // Const access: a non-const operator[] of a missing key yields an invalid node.
    const YAML::Node found = static_cast<const YAML::Node&>(root)[section_];
    if (!found.IsDefined() || found.IsNull()) return p;
    section.reset(found);
    if (!section.IsMap()) throw ConfigError(section_, "the section must be a map", origin);
  }

  std::set<std::string> node_keys;
  for (const auto& s : specs_) {
    if (s.type == ParamType::Node) node_keys.insert(s.key);
  }
  std::vector<std::string> present;
  collect_keys(section, "", node_keys, present);
  for (const auto& k : present) {
    if (p.specs_.count(k) == 0) {
      throw ConfigError(section_ + "." + k, "unknown parameter", origin);
    }
  }
  for (const auto& s : specs_) {
    YAML::Node n = lookup(section, s.key);
    if (!n.IsDefined()) continue;
    const std::string full = section_ + "." + s.key;
    try {
      // erase + emplace, not assignment: YAML::Node's operator= writes through.
      ParamValue v = convert(s, n, full);
      p.values_.erase(s.key);
      p.values_.emplace(s.key, std::move(v));
    } catch (const ConfigError& e) {
      throw ConfigError(e.key(), e.problem(), origin);
    }
    p.set_keys_.push_back(s.key);
  }
  return p;
} catch (const YAML::Exception& e) {
  throw ConfigError(section_, "malformed document (a key that is not a scalar?): " + e.msg, origin);
}

std::string Schema::describe() const {
  std::ostringstream os;
  os << "Configuration (section '" << section_ << "'):\n";
  for (const auto& s : specs_) {
    os << "  " << section_ << "." << s.key << " (" << type_name(s.type);
    if (!s.unit.empty()) os << ", " << s.unit;
    if (s.min || s.max) {
      os << ", " << (s.min ? format_number(*s.min) : "-inf") << ".."
         << (s.max ? format_number(*s.max) : "inf");
    }
    os << ")";
    std::visit(
        [&os](const auto& v) {
          using V = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<V, bool>) {
            os << " = " << (v ? "true" : "false");
          } else if constexpr (std::is_same_v<V, std::int64_t> || std::is_same_v<V, double>) {
            os << " = " << v;
          } else if constexpr (std::is_same_v<V, std::string>) {
            os << " = '" << v << "'";
          } else if constexpr (std::is_same_v<V, std::vector<double>>) {
            os << " = [";
            for (std::size_t i = 0; i < v.size(); ++i) os << (i ? ", " : "") << v[i];
            os << "]";
          }
        },
        s.default_value);
    if (!s.choices.empty()) {
      os << " one of {";
      for (std::size_t i = 0; i < s.choices.size(); ++i) os << (i ? ", " : "") << s.choices[i];
      os << "}";
    }
    os << "\n      " << s.description << "\n";
  }
  return os.str();
}

const ParamValue& Params::at(const std::string& key) const {
  auto it = values_.find(key);
  if (it == values_.end()) throw ConfigError(key, "not declared in the schema");
  return it->second;
}

bool Params::get_bool(const std::string& key) const {
  if (auto* v = std::get_if<bool>(&at(key))) return *v;
  throw ConfigError(key, "is not a bool");
}
std::int64_t Params::get_int(const std::string& key) const {
  if (auto* v = std::get_if<std::int64_t>(&at(key))) return *v;
  throw ConfigError(key, "is not an integer");
}
double Params::get_double(const std::string& key) const {
  if (auto* v = std::get_if<double>(&at(key))) return *v;
  if (auto* i = std::get_if<std::int64_t>(&at(key))) return static_cast<double>(*i);
  throw ConfigError(key, "is not a number");
}
const std::string& Params::get_string(const std::string& key) const {
  if (auto* v = std::get_if<std::string>(&at(key))) return *v;
  throw ConfigError(key, "is not a string");
}
const std::vector<double>& Params::get_double_list(const std::string& key) const {
  if (auto* v = std::get_if<std::vector<double>>(&at(key))) return *v;
  throw ConfigError(key, "is not a list of numbers");
}
const YAML::Node& Params::get_node(const std::string& key) const {
  if (auto* v = std::get_if<YAML::Node>(&at(key))) return *v;
  throw ConfigError(key, "is not a structure");
}
bool Params::is_set(const std::string& key) const {
  for (const auto& k : set_keys_) {
    if (k == key) return true;
  }
  return false;
}
void Params::set_double(const std::string& key, double value) {
  auto it = specs_.find(key);
  if (it == specs_.end()) throw ConfigError(key, "not declared in the schema");
  if (it->second.type != ParamType::Double) throw ConfigError(key, "is not a number");
  check_bounds(it->second, value, key);
  values_.erase(key);
  values_.emplace(key, value);
}

void Params::set_string(const std::string& key, const std::string& value) {
  auto it = specs_.find(key);
  if (it == specs_.end()) throw ConfigError(key, "not declared in the schema");
  if (it->second.type != ParamType::String) throw ConfigError(key, "is not a string");
  ParamValue v = convert(it->second, YAML::Node(value), key);
  values_.erase(key);
  values_.emplace(key, std::move(v));
}

namespace {
YAML::Node child(const YAML::Node& node, const std::string& key, const std::string& path,
                 bool required) {
  if (!node.IsMap()) throw ConfigError(path, "expected a map");
  YAML::Node n = node[key];
  if (!n.IsDefined() || n.IsNull()) {
    if (required) throw ConfigError(path + "." + key, "is required");
    return YAML::Node(YAML::NodeType::Undefined);
  }
  return n;
}
double number_in(const YAML::Node& n, const std::string& path, std::optional<double> min,
                 std::optional<double> max) {
  auto v = as_number(n);
  if (!v) throw ConfigError(path, "expected a number, got " + scalar_text(n));
  ParamSpec spec;
  spec.min = min;
  spec.max = max;
  check_bounds(spec, *v, path);
  return *v;
}
std::string string_in(const YAML::Node& n, const std::string& path,
                      const std::vector<std::string>& choices) {
  if (!n.IsScalar()) throw ConfigError(path, "expected a string, got " + scalar_text(n));
  ParamSpec spec;
  spec.type = ParamType::String;
  spec.choices = choices;
  return std::get<std::string>(convert(spec, n, path));
}
}  // namespace

double require_double(const YAML::Node& node, const std::string& key, const std::string& path,
                      std::optional<double> min, std::optional<double> max) {
  return number_in(child(node, key, path, true), path + "." + key, min, max);
}
double optional_double(const YAML::Node& node, const std::string& key, const std::string& path,
                       double def, std::optional<double> min, std::optional<double> max) {
  YAML::Node n = child(node, key, path, false);
  if (!n.IsDefined()) return def;
  return number_in(n, path + "." + key, min, max);
}
std::string require_string(const YAML::Node& node, const std::string& key,
                           const std::string& path, const std::vector<std::string>& choices) {
  return string_in(child(node, key, path, true), path + "." + key, choices);
}
std::string optional_string(const YAML::Node& node, const std::string& key,
                            const std::string& path, const std::string& def,
                            const std::vector<std::string>& choices) {
  YAML::Node n = child(node, key, path, false);
  if (!n.IsDefined()) return def;
  return string_in(n, path + "." + key, choices);
}

}  // namespace iwm::common
