#include "iwm/common/config.hpp"
#include "iwm/common/greenhouse.hpp"
#include "iwm/common/workstation.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

namespace iwm::common {
namespace {

Schema test_schema() {
  Schema s("camera");
  s.add_double("fx", 384.0, "px", 1.0, 5000.0, "focal length")
      .add_int("width", 640, "px", 1, 4096, "image width")
      .add_bool("noise", true, "add D435 noise")
      .add_string("backend", "sim", "backend", {"sim", "file"})
      .add_double_list("pose", {0, 0, 0}, "m", 3, -2.0, 2.0, "a point")
      .add_double("scene.pot.top_diameter_m", 0.2, "m", 0.05, 1.0, "pot top diameter");
  return s;
}

// Expects load to throw ConfigError whose message names `key` (and returns the message).
std::string rejected(const std::string& yaml, const std::string& key) {
  try {
    test_schema().load_string(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), key) << e.what();
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("test.yaml"), std::string::npos) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << yaml;
  return "";
}

TEST(Config, DefaultsWhenEmpty) {
  const Params p = test_schema().load_string("");
  EXPECT_DOUBLE_EQ(p.get_double("fx"), 384.0);
  EXPECT_EQ(p.get_int("width"), 640);
  EXPECT_TRUE(p.get_bool("noise"));
  EXPECT_EQ(p.get_string("backend"), "sim");
  EXPECT_FALSE(p.is_set("fx"));
}

TEST(Config, ReadsOwnSectionAndNestedKeys) {
  const Params p = test_schema().load_string(
      "workstation: {table_z_m: 0.1}\n"
      "camera:\n  fx: 400\n  width: 848\n  noise: false\n  backend: file\n  pose: [1, 2, 0.5]\n"
      "  scene:\n    pot:\n      top_diameter_m: 0.25\n");
  EXPECT_DOUBLE_EQ(p.get_double("fx"), 400.0);
  EXPECT_EQ(p.get_int("width"), 848);
  EXPECT_FALSE(p.get_bool("noise"));
  EXPECT_EQ(p.get_string("backend"), "file");
  EXPECT_EQ(p.get_double_list("pose"), (std::vector<double>{1, 2, 0.5}));
  EXPECT_DOUBLE_EQ(p.get_double("scene.pot.top_diameter_m"), 0.25);
  EXPECT_TRUE(p.is_set("fx"));
}

TEST(Config, SectionAbsentGivesDefaults) {
  const Params p = test_schema().load_string("arm: {}\n");
  EXPECT_DOUBLE_EQ(p.get_double("fx"), 384.0);
}

TEST(Config, RejectsWrongType) {
  const auto msg = rejected("camera: {fx: abc}", "camera.fx");
  EXPECT_NE(msg.find("expected a number"), std::string::npos) << msg;
}

TEST(Config, RejectsOutOfBounds) {
  const auto msg = rejected("camera: {fx: 0.5}", "camera.fx");
  EXPECT_NE(msg.find(">= 1"), std::string::npos) << msg;
  rejected("camera: {width: 10000}", "camera.width");
}

TEST(Config, RejectsNonInteger) { rejected("camera: {width: 640.5}", "camera.width"); }

TEST(Config, RejectsNonFinite) { rejected("camera: {fx: .nan}", "camera.fx"); }

TEST(Config, RejectsUnknownKeyAndSection) {
  rejected("camera: {fxx: 1}", "camera.fxx");
  rejected("camera: {scene: {pot: {height: 1}}}", "camera.scene.pot.height");
  rejected("cmaera: {fx: 1}\ncamera: {}\n", "cmaera");
}

TEST(Config, RejectsBadChoiceBoolAndList) {
  const auto msg = rejected("camera: {backend: realsense}", "camera.backend");
  EXPECT_NE(msg.find("one of"), std::string::npos);
  rejected("camera: {noise: maybe}", "camera.noise");
  rejected("camera: {pose: [1, 2]}", "camera.pose");
  rejected("camera: {pose: [1, 2, 9]}", "camera.pose[2]");
  rejected("camera: {pose: 3}", "camera.pose");
}

TEST(Config, RejectsBrokenYaml) {
  const auto msg = rejected("camera: {fx: [1, 2", "camera");
  EXPECT_NE(msg.find("not valid YAML"), std::string::npos) << msg;
}

// Found by tests/fuzz: a key that is not a scalar made yaml-cpp throw past the loader.
TEST(Config, RejectsAKeyThatIsNotAScalar) {
  const auto msg = rejected("camera:\n  ? [fx]\n  : 1\n", "camera");
  EXPECT_NE(msg.find("malformed"), std::string::npos) << msg;
}

TEST(Config, MissingFileNamesThePath) {
  try {
    test_schema().load_file("/nonexistent/iwm.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/iwm.yaml"), std::string::npos);
  }
}

TEST(Config, LoadsFromFile) {
  const std::string path = ::testing::TempDir() + "/iwm_config_test.yaml";
  {
    std::ofstream out(path);
    out << "camera:\n  fx: 390\n";
  }
  EXPECT_DOUBLE_EQ(test_schema().load_file(path).get_double("fx"), 390.0);
  std::remove(path.c_str());
}

TEST(Config, SetDoubleIsChecked) {
  Params p = test_schema().defaults();
  p.set_double("fx", 500.0);
  EXPECT_DOUBLE_EQ(p.get_double("fx"), 500.0);
  EXPECT_THROW(p.set_double("fx", -1.0), ConfigError);
  EXPECT_THROW(p.set_double("nope", 1.0), ConfigError);
}

TEST(Config, DescribeListsEveryKeyWithUnitAndBounds) {
  const std::string d = test_schema().describe();
  EXPECT_NE(d.find("camera.fx (number, px, 1..5000) = 384"), std::string::npos) << d;
  EXPECT_NE(d.find("camera.scene.pot.top_diameter_m"), std::string::npos);
  EXPECT_NE(d.find("one of {sim, file}"), std::string::npos);
}

TEST(Config, DuplicateSchemaKeyIsAProgrammingError) {
  Schema s("x");
  s.add_bool("a", true, "");
  EXPECT_THROW(s.add_bool("a", false, ""), std::logic_error);
}

TEST(Config, StructuredHelpersNameThePath) {
  const YAML::Node n = YAML::Load("{a: 1.5, s: medium}");
  EXPECT_DOUBLE_EQ(require_double(n, "a", "x[0]"), 1.5);
  EXPECT_DOUBLE_EQ(optional_double(n, "b", "x[0]", 7.0), 7.0);
  try {
    require_double(n, "b", "x[0]");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "x[0].b");
  }
  EXPECT_THROW(require_double(n, "a", "x[0]", 2.0), ConfigError);
  EXPECT_THROW(require_string(n, "s", "x[0]", {"fine"}), ConfigError);
}

}  // namespace
}  // namespace iwm::common

namespace iwm::common {
namespace {

TEST(Config, LoadingANodeNeverChangesTheSchemaDefault) {
  Schema s("camera");
  s.add_node("list", "a list", YAML::Load("[1, 2]"));
  const Params loaded = s.load_string("camera: {list: [7, 8, 9]}");
  EXPECT_EQ(loaded.get_node("list").size(), 3u);
  EXPECT_EQ(s.defaults().get_node("list").size(), 2u);
  EXPECT_EQ(s.defaults().get_node("list")[0].as<int>(), 1);
}

}  // namespace
}  // namespace iwm::common

namespace iwm::common {
namespace {

// config/iwm.yaml is the merge of config/sections/<section>.yaml (each service's documented
// defaults): they must not drift apart.
TEST(ShippedConfig, IwmYamlIsTheMergeOfTheSections) {
  const std::string dir = IWM_TEST_CONFIG_DIR;
  const YAML::Node merged = YAML::LoadFile(dir + "/iwm.yaml");
  for (const char* section : {"workstation", "greenhouse", "sim", "ugv", "camera", "soil_surface",
                              "arm", "probe", "scheduler", "dashboard"}) {
    const YAML::Node part = YAML::LoadFile(dir + "/sections/" + section + ".yaml");
    ASSERT_TRUE(merged[section]) << section << " missing from iwm.yaml";
    EXPECT_EQ(YAML::Dump(merged[section]), YAML::Dump(part[section]))
        << "config/iwm.yaml section '" << section << "' differs from config/sections/" << section
        << ".yaml: regenerate iwm.yaml (docs/configuration.md)";
  }
}

TEST(ShippedConfig, SharedSectionsLoad) {
  const std::string file = std::string(IWM_TEST_CONFIG_DIR) + "/iwm.yaml";
  EXPECT_NO_THROW(load_workstation(file));
  EXPECT_EQ(load_greenhouse(file).containers.size(), 4u);
}

}  // namespace
}  // namespace iwm::common
