#include "iwm/camera/sim_renderer.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "iwm/common/workstation.hpp"

namespace iwm::camera {
namespace {

Eigen::Isometry3d observe_pose() {
  return common::look_at(Eigen::Vector3d(0.0, 0.22, 0.62), Eigen::Vector3d(0.0, 0.55, 0.12));
}

NoiseParams no_noise() {
  NoiseParams n;
  n.enabled = false;
  return n;
}

std::size_t count_valid(const OrganizedCloud& c) {
  std::size_t n = 0;
  for (const auto& p : c.xyz) n += std::isfinite(p.z()) ? 1 : 0;
  return n;
}

TEST(Intrinsics, D435Resolutions) {
  const auto a = Intrinsics::d435(640, 480);
  EXPECT_DOUBLE_EQ(a.fx, 384.0);
  EXPECT_DOUBLE_EQ(a.cx, 319.5);
  EXPECT_DOUBLE_EQ(a.cy, 236.0);
  EXPECT_EQ(Intrinsics::d435(848, 480).width, 848u);
  EXPECT_THROW(Intrinsics::d435(1280, 720), std::invalid_argument);
}

TEST(SimRenderer, OrganisedOutputAndDeterminism) {
  SimRenderer r(Intrinsics::d435(640, 480), NoiseParams{});
  SceneParams s;
  const auto f1 = r.render(s, observe_pose(), 3);
  const auto f2 = r.render(s, observe_pose(), 3);
  ASSERT_EQ(f1.cloud.width, 640u);
  ASSERT_EQ(f1.cloud.height, 480u);
  ASSERT_TRUE(f1.cloud.valid_layout());
  ASSERT_TRUE(f1.cloud.has_rgb());
  for (std::size_t i = 0; i < f1.cloud.size(); i += 97) {
    const auto& a = f1.cloud.xyz[i];
    const auto& b = f2.cloud.xyz[i];
    if (std::isfinite(a.z())) {
      EXPECT_EQ(a, b);
    } else {
      EXPECT_FALSE(std::isfinite(b.z()));
    }
  }
  const auto f3 = r.render(s, observe_pose(), 4);
  int differ = 0;
  for (std::size_t i = 0; i < f1.cloud.size(); i += 97) {
    if (std::isfinite(f1.cloud.xyz[i].z()) && f1.cloud.xyz[i] != f3.cloud.xyz[i]) ++differ;
  }
  EXPECT_GT(differ, 100) << "another frame seed must change the sensor noise";
  EXPECT_GT(count_valid(f1.cloud), f1.cloud.size() * 8 / 10);
}

TEST(SimRenderer, CentrePixelHitsTheSoilAtTheRightDepth) {
  SceneParams s;
  s.plant.enabled = false;
  s.soil_relief_m = 0.0;
  // Camera straight above the pot axis looking down (optical z = -base z).
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T.translation() = Eigen::Vector3d(s.pot_center.x(), s.pot_center.y(), 0.6);
  SimRenderer r(Intrinsics::d435(640, 480), no_noise());
  const auto f = r.render(s, T, 0);
  const auto& p = f.cloud.xyz[236 * 640 + 320];
  const double soil_z = s.table_z + s.soil_surface_height_m;
  EXPECT_NEAR(p.z(), 0.6 - soil_z, 1e-4);
  ASSERT_TRUE(f.truth.has_value());
  EXPECT_NEAR(f.truth->soil_center.z(), soil_z, 1e-9);
  EXPECT_NEAR(f.truth->soil_center.y(), s.pot_center.y(), 1e-12);
  const double r_in = 0.5 * s.pot.bottom_diameter_m +
                      (s.pot.top_diameter_m - s.pot.bottom_diameter_m) * 0.5 *
                          s.soil_surface_height_m / s.pot.height_m -
                      s.pot.wall_thickness_m;
  EXPECT_NEAR(f.truth->soil_radius_m, r_in, 1e-9);
  EXPECT_NEAR(f.truth->g_min.y(), s.pot_center.y() - r_in, 1e-9);
}

TEST(SimRenderer, DepthNoiseFollowsTheD435Model) {
  SceneParams s;
  s.plant.enabled = false;
  s.soil_relief_m = 0.0;
  s.back_wall = false;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const double h = 0.5;  // camera 0.5 m above the table, looking at the table beside the pot
  T.translation() = Eigen::Vector3d(0.3, 0.55, s.table_z + h);
  NoiseParams n;
  n.hole_probability = 0.0;
  n.flying_pixel_probability = 0.0;
  SimRenderer r(Intrinsics::d435(640, 480), n);
  const auto f = r.render(s, T, 1);
  double sum = 0.0, sum2 = 0.0;
  int cnt = 0;
  for (int v = 200; v < 280; ++v) {
    for (int u = 400; u < 480; ++u) {
      const float z = f.cloud.xyz[v * 640 + u].z();
      if (!std::isfinite(z)) continue;
      sum += z - h;
      sum2 += (z - h) * (z - h);
      ++cnt;
    }
  }
  ASSERT_GT(cnt, 5000);
  const double sd = std::sqrt(sum2 / cnt - (sum / cnt) * (sum / cnt));
  const double expected = h * h * 0.08 / (384.0 * 0.050);
  EXPECT_NEAR(sd, expected, 0.15 * expected);
  EXPECT_NEAR(sum / cnt, 0.0, 3e-4);
}

TEST(SimRenderer, SoilDarkensWithWetness) {
  SceneParams s;
  s.plant.enabled = false;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T.translation() = Eigen::Vector3d(s.pot_center.x(), s.pot_center.y(), 0.6);
  SimRenderer r(Intrinsics::d435(640, 480), no_noise());
  auto mean_lum = [&](double wet) {
    s.wetness = wet;
    const auto f = r.render(s, T, 0);
    double sum = 0.0;
    for (int v = 220; v < 250; ++v)
      for (int u = 300; u < 340; ++u)
        for (int k = 0; k < 3; ++k) sum += f.cloud.rgb[v * 640 + u][k];
    return sum;
  };
  EXPECT_GT(mean_lum(0.0), 1.5 * mean_lum(1.0));
  EXPECT_DOUBLE_EQ(wetness_from_vwc(0.10, 0.30, 0.10), 0.0);
  EXPECT_DOUBLE_EQ(wetness_from_vwc(0.20, 0.30, 0.10), 0.5);
  EXPECT_DOUBLE_EQ(wetness_from_vwc(0.50, 0.30, 0.10), 1.0);
}

TEST(SimRenderer, MinimumRangeMakesHoles) {
  SceneParams s;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T.translation() =
      Eigen::Vector3d(s.pot_center.x(), s.pot_center.y(), s.table_z + s.pot.height_m + 0.05);
  SimRenderer r(Intrinsics::d435(640, 480), no_noise());
  const auto f = r.render(s, T, 0);
  for (const auto& p : f.cloud.xyz) {
    if (std::isfinite(p.z())) {
      EXPECT_GE(p.z(), 0.17f);
    }
  }
}

TEST(SimRenderer, PlantOccludesSoilAndNeighbourAddsPoints) {
  SceneParams s;
  SimRenderer r(Intrinsics::d435(640, 480), no_noise());
  const auto with_plant = r.render(s, observe_pose(), 0);
  s.plant.enabled = false;
  const auto bare = r.render(s, observe_pose(), 0);
  int changed = 0;
  for (std::size_t i = 0; i < bare.cloud.size(); ++i) {
    if (std::isfinite(bare.cloud.xyz[i].z()) && std::isfinite(with_plant.cloud.xyz[i].z()) &&
        bare.cloud.xyz[i].z() - with_plant.cloud.xyz[i].z() > 0.02f) {
      ++changed;
    }
  }
  EXPECT_GT(changed, 2000);
  EXPECT_TRUE(std::isfinite(with_plant.truth->stem_xy.x()));
  EXPECT_FALSE(std::isfinite(bare.truth->stem_xy.x()));
}

}  // namespace
}  // namespace iwm::camera
