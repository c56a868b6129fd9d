#include "iwm/arm/params.hpp"

#include <gtest/gtest.h>

#include <string>

namespace iwm::arm {
namespace {

using iwm::common::ConfigError;
using iwm::common::ParamType;

TEST(ArmParams, ShippedSectionEqualsTheSchemaDefaults) {
  const auto& schema = arm_schema();
  const auto file = schema.load_file(IWM_ARM_SECTION_FILE);
  const auto def = schema.defaults();
  for (const auto& spec : schema.specs()) {
    EXPECT_TRUE(file.is_set(spec.key)) << spec.key << " missing from arm.yaml";
    switch (spec.type) {
      case ParamType::Double:
        EXPECT_DOUBLE_EQ(file.get_double(spec.key), def.get_double(spec.key)) << spec.key;
        break;
      case ParamType::Int:
        EXPECT_EQ(file.get_int(spec.key), def.get_int(spec.key)) << spec.key;
        break;
      case ParamType::String:
        EXPECT_EQ(file.get_string(spec.key), def.get_string(spec.key)) << spec.key;
        break;
      case ParamType::DoubleList:
        EXPECT_EQ(file.get_double_list(spec.key), def.get_double_list(spec.key)) << spec.key;
        break;
      default:
        break;
    }
  }
  const ArmConfig c = arm_config_from(file);
  EXPECT_DOUBLE_EQ(c.sampler.dt, 1e-3);
  EXPECT_DOUBLE_EQ(c.sampler.adaptation.impedance_stiffness, 12500.0);
}

TEST(ArmParams, RejectsBadValuesNamingTheKey) {
  const auto& schema = arm_schema();
  auto key_of = [&](const std::string& yaml) -> std::string {
    try {
      arm_config_from(schema.load_string(yaml));
    } catch (const ConfigError& e) {
      return e.key();
    }
    return "";
  };
  EXPECT_NE(key_of("arm: {safety: {force_limit_n: -3}}").find("force_limit_n"), std::string::npos);
  EXPECT_NE(key_of("arm: {no_such_key: 1}").find("no_such_key"), std::string::npos);
  EXPECT_NE(
      key_of("arm: {safety: {max_set_force_n: 30, force_limit_n: 25}}").find("max_set_force_n"),
      std::string::npos);
  EXPECT_NE(key_of("arm: {sim: {soil_model: mud}}").find("soil_model"), std::string::npos);
  EXPECT_EQ(key_of("arm: {adaptation: {p1: 8.0}}"), "");
  // backend franka: the robot must be named, its reflex above the sampler's force limit.
  EXPECT_EQ(key_of("arm: {backend: franka}"), "arm.franka.address");
  EXPECT_EQ(key_of("arm: {backend: franka, franka: {address: 172.16.0.2, collision_force_n: 20}}"),
            "arm.franka.collision_force_n");
  EXPECT_EQ(key_of("arm: {franka: {force_sign: 0}}"), "arm.franka.force_sign");
  EXPECT_NE(key_of("arm: {franka: {realtime: maybe}}").find("franka.realtime"), std::string::npos);
  EXPECT_EQ(key_of("arm: {backend: franka, franka: {address: 172.16.0.2, realtime: ignore}}"), "");
  const ArmConfig f = arm_config_from(schema.load_string(
      "arm: {backend: franka, franka: {address: panda.local, force_sign: -1, realtime: ignore}}"));
  EXPECT_EQ(f.franka.address, "panda.local");
  EXPECT_EQ(f.franka.force_sign, -1.0);
  EXPECT_FALSE(f.franka.realtime_enforce);
}

}  // namespace
}  // namespace iwm::arm
