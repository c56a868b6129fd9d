#pragma once
// Typed, validated configuration from YAML. A service declares a Schema (key, type, default,
// unit, bounds, description); load() checks a file against it and returns Params, or throws
// ConfigError naming the offending key. Nothing here touches DDS, so a bad config is rejected
// before any DDS entity exists.

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace iwm::common {

/// \brief Thrown for any configuration problem. what() is "<origin>: key '<key>': <problem>"
/// (without "<origin>: " when the origin is unknown).
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string key, std::string problem, std::string origin = "");
  const std::string& key() const { return key_; }
  const std::string& problem() const { return problem_; }
  const std::string& origin() const { return origin_; }

 private:
  std::string key_;
  std::string problem_;
  std::string origin_;
};

enum class ParamType { Bool, Int, Double, String, DoubleList, Node };

using ParamValue =
    std::variant<bool, std::int64_t, double, std::string, std::vector<double>, YAML::Node>;

/// \brief One declared parameter. Keys are dotted paths inside the service's section
/// ("scene.pot.top_diameter_m").
struct ParamSpec {
  std::string key;
  ParamType type = ParamType::Double;
  ParamValue default_value;
  std::string unit;         ///< "m", "N", "Hz", "" for none
  std::string description;
  std::optional<double> min;  ///< inclusive bounds for Int, Double and every DoubleList element
  std::optional<double> max;
  std::vector<std::string> choices;  ///< allowed values of a String (empty: any)
  std::optional<std::size_t> list_size;  ///< required length of a DoubleList
};

class Params;

/// \brief The declared parameters of one service section (the top-level YAML key).
class Schema {
 public:
  explicit Schema(std::string section);

  Schema& add_bool(const std::string& key, bool def, const std::string& description);
  Schema& add_int(const std::string& key, std::int64_t def, const std::string& unit,
                  std::optional<double> min, std::optional<double> max,
                  const std::string& description);
  Schema& add_double(const std::string& key, double def, const std::string& unit,
                     std::optional<double> min, std::optional<double> max,
                     const std::string& description);
  Schema& add_string(const std::string& key, const std::string& def,
                     const std::string& description, std::vector<std::string> choices = {});
  Schema& add_double_list(const std::string& key, std::vector<double> def,
                          const std::string& unit, std::optional<std::size_t> size,
                          std::optional<double> min, std::optional<double> max,
                          const std::string& description);
  /// A structured value (a list of containers, say) that the service validates itself;
  /// the default is an empty node unless given.
  Schema& add_node(const std::string& key, const std::string& description,
                   YAML::Node def = YAML::Node());

  const std::string& section() const { return section_; }
  const std::vector<ParamSpec>& specs() const { return specs_; }

  /// Defaults only.
  Params defaults() const;
  /// Reads the file; takes the node under section() when the file has that top-level key,
  /// otherwise the whole document. Unknown keys, wrong types and out-of-bound values throw.
  Params load_file(const std::string& path) const;
  /// Same for YAML text (tests, command lines). `origin` names the source in messages.
  Params load_string(const std::string& yaml, const std::string& origin = "<string>") const;
  Params load_node(const YAML::Node& root, const std::string& origin) const;

  /// Human-readable table of every parameter (for --help and docs).
  std::string describe() const;

 private:
  Schema& add(ParamSpec spec);
  std::string section_;
  std::vector<ParamSpec> specs_;
};

/// \brief Validated parameter values. Getters throw ConfigError for an undeclared key or a
/// type mismatch (a programming error: the schema and the code disagree).
class Params {
 public:
  bool get_bool(const std::string& key) const;
  std::int64_t get_int(const std::string& key) const;
  double get_double(const std::string& key) const;
  const std::string& get_string(const std::string& key) const;
  const std::vector<double>& get_double_list(const std::string& key) const;
  const YAML::Node& get_node(const std::string& key) const;
  /// Where the values came from ("defaults" or the file path).
  const std::string& origin() const { return origin_; }
  /// True when the file set this key (false: default).
  bool is_set(const std::string& key) const;

  /// Overrides one value after loading (command-line flags); checked like a file value.
  void set_double(const std::string& key, double value);
  void set_string(const std::string& key, const std::string& value);

 private:
  friend class Schema;
  const ParamValue& at(const std::string& key) const;
  std::map<std::string, ParamValue> values_;
  std::map<std::string, ParamSpec> specs_;
  std::vector<std::string> set_keys_;
  std::string origin_;
};

// Helpers for services validating their own structured nodes (lists of containers...):
// each throws ConfigError naming `path` when the value is missing, of the wrong type or out of
// bounds.
double require_double(const YAML::Node& node, const std::string& key, const std::string& path,
                      std::optional<double> min = {}, std::optional<double> max = {});
double optional_double(const YAML::Node& node, const std::string& key, const std::string& path,
                       double def, std::optional<double> min = {},
                       std::optional<double> max = {});
std::string require_string(const YAML::Node& node, const std::string& key,
                           const std::string& path, const std::vector<std::string>& choices = {});
std::string optional_string(const YAML::Node& node, const std::string& key,
                            const std::string& path, const std::string& def,
                            const std::vector<std::string>& choices = {});

/// Directory of the shipped config/ (IWM_CONFIG_DIR env, else the source tree's config/).
std::string config_dir();

}  // namespace iwm::common
