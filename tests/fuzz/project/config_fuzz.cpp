// libFuzzer: the config loader (services/common config.hpp) on arbitrary YAML. Every input must
// either load or be refused with ConfigError; anything else escaping (a YAML exception, a
// crash, undefined behaviour) is a bug.
#include <cstddef>
#include <cstdint>
#include <string>

#include "iwm/common/config.hpp"

namespace {

const iwm::common::Schema& schema() {
  // Every kind of entry the services use: scalars with bounds, choices, lists, nested keys
  // and a structured node.
  static const iwm::common::Schema s = [] {
    iwm::common::Schema x("svc");
    x.add_double("rate_hz", 100.0, "Hz", 1.0, 1000.0, "a rate")
        .add_double("scene.pot.top_diameter_m", 0.2, "m", 0.05, 1.0, "nested")
        .add_int("frames", 1, "", 1, 100, "an int")
        .add_bool("enabled", true, "a flag")
        .add_string("backend", "sim", "a choice", {"sim", "file", "real"})
        .add_double_list("offsets", {0.0, 0.1}, "m", std::nullopt, -1.0, 1.0, "a list")
        .add_node("containers", "a structured node");
    return x;
  }();
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  try {
    const iwm::common::Params p = schema().load_string(yaml, "<fuzz>");
    // What a service reads after a successful load must hold the schema's bounds.
    const double rate = p.get_double("rate_hz");
    if (!(rate >= 1.0 && rate <= 1000.0)) __builtin_trap();
    const auto frames = p.get_int("frames");
    if (frames < 1 || frames > 100) __builtin_trap();
    const std::string b = p.get_string("backend");
    if (b != "sim" && b != "file" && b != "real") __builtin_trap();
    for (double v : p.get_double_list("offsets")) {
      if (!(v >= -1.0 && v <= 1.0)) __builtin_trap();
    }
    (void)p.get_bool("enabled");
    (void)p.get_double("scene.pot.top_diameter_m");
  } catch (const iwm::common::ConfigError&) {
  }
  return 0;
}
