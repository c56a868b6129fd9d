#include "iwm/common/greenhouse.hpp"

#include <gtest/gtest.h>

namespace iwm::common {
namespace {

Greenhouse load(const std::string& yaml) {
  return greenhouse_from(greenhouse_schema().load_string(yaml, "gh.yaml"));
}

std::string rejected_key(const std::string& yaml) {
  try {
    load(yaml);
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("gh.yaml"), std::string::npos) << e.what();
    return e.key();
  }
  ADD_FAILURE() << "accepted";
  return "";
}

const char* kLayout = "greenhouse:\n  layout: {slots: {A1: [1, 1], A2: [1, 2]}}\n";

TEST(Greenhouse, DefaultsHaveFourContainers) {
  const Greenhouse g = greenhouse_from(greenhouse_schema().defaults());
  ASSERT_EQ(g.containers.size(), 4u);
  EXPECT_NE(g.find("pepper-01"), nullptr);
  EXPECT_EQ(g.find("nope"), nullptr);
}

TEST(Greenhouse, TextureDefaultsAndFaoQuantities) {
  const Greenhouse g = load(std::string(kLayout) +
                            "  containers:\n  - {id: c1, slot: A1, texture: fine, root_depth_m: 0.1}\n");
  const ContainerSpec& c = g.containers.at(0);
  EXPECT_DOUBLE_EQ(c.field_capacity, typical_hydraulics(Texture::Fine).field_capacity);
  // TAW = 1000 (FC - WP) Zr
  EXPECT_NEAR(c.taw_mm(), 1000 * (0.36 - 0.22) * 0.1, 1e-9);
  EXPECT_NEAR(c.raw_mm(), 0.5 * c.taw_mm(), 1e-9);
  // 1 mm over a 0.2 m pot (0.0314 m2) is 0.0314 l.
  EXPECT_NEAR(c.litres_for_mm(1.0), 0.0314159, 1e-6);
}

TEST(Greenhouse, RejectsBadContainers) {
  const std::string l(kLayout);
  EXPECT_EQ(rejected_key(l + "  containers:\n  - {id: c1, slot: A1, texture: loamy}\n"),
            "greenhouse.containers[0].texture");
  EXPECT_EQ(rejected_key(l + "  containers:\n  - {id: c1, slot: Z9, texture: fine}\n"),
            "greenhouse.containers[0].slot");
  EXPECT_EQ(rejected_key(l + "  containers:\n  - {id: c1, slot: A1, texture: fine}\n"
                             "  - {id: c1, slot: A2, texture: fine}\n"),
            "greenhouse.containers[1].id");
  EXPECT_EQ(rejected_key(l + "  containers:\n  - {id: c1, slot: A1, texture: fine, colour: red}\n"),
            "greenhouse.containers[0].colour");
  EXPECT_EQ(rejected_key(l + "  containers:\n  - {id: c1, slot: A1, texture: fine, "
                             "field_capacity: 0.1, wilting_point: 0.2}\n"),
            "greenhouse.containers[0].wilting_point");
  EXPECT_EQ(rejected_key(l + "  containers:\n  - {slot: A1, texture: fine}\n"),
            "greenhouse.containers[0].id");
  EXPECT_EQ(rejected_key(l + "  containers: []\n"), "greenhouse.containers");
  EXPECT_EQ(rejected_key("greenhouse:\n  layout: {slots: {A1: [1]}}\n"),
            "greenhouse.layout.slots.A1");
}

TEST(Greenhouse, MakeGreenhouseIsDeterministic) {
  const Greenhouse a = make_greenhouse(30, 7);
  const Greenhouse b = make_greenhouse(30, 7);
  ASSERT_EQ(a.containers.size(), 30u);
  EXPECT_EQ(a.layout.slots.size(), 30u);
  for (std::size_t i = 0; i < 30; ++i) {
    EXPECT_EQ(a.containers[i].id, b.containers[i].id);
    EXPECT_DOUBLE_EQ(a.containers[i].field_capacity, b.containers[i].field_capacity);
    EXPECT_LT(a.containers[i].wilting_point, a.containers[i].field_capacity);
  }
}

TEST(Greenhouse, TextureNames) {
  for (const auto& n : texture_names()) EXPECT_EQ(texture_name(texture_from_name(n)), n);
  EXPECT_THROW(texture_from_name("loam"), std::invalid_argument);
}

}  // namespace
}  // namespace iwm::common
