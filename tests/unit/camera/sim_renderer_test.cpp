#include "iwm/camera/sim_renderer.hpp"
#include "iwm/camera/backend.hpp"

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

TEST(SimRenderer, RenderIsCleanFramePlusNoise) {
  SimRenderer r(Intrinsics::d435(640, 480), NoiseParams{});
  SceneParams s;
  const auto f = r.render(s, observe_pose(), 5);
  const auto clean = r.render_clean(s, observe_pose());
  const auto g = r.add_noise(clean, s.seed, 5);
  ASSERT_EQ(f.cloud.size(), g.cloud.size());
  std::size_t same = 0;
  for (std::size_t i = 0; i < f.cloud.size(); ++i) {
    const auto& a = f.cloud.xyz[i];
    const auto& b = g.cloud.xyz[i];
    same += (a == b || (!std::isfinite(a.z()) && !std::isfinite(b.z()))) &&
            f.cloud.rgb[i] == g.cloud.rgb[i];
  }
  EXPECT_EQ(same, f.cloud.size());
  SimRenderer other(Intrinsics::d435(848, 480), NoiseParams{});
  EXPECT_THROW(other.add_noise(clean, s.seed, 5), std::invalid_argument);
}

TEST(SimBackend, RayCastsOncePerSceneAndPoseWithFreshNoisePerFrame) {
  SceneParams s;
  SimBackend b(Intrinsics::d435(640, 480), NoiseParams{}, s);
  CaptureContext ctx;
  ctx.frame_seed = 1;
  const auto f1 = b.capture(observe_pose(), ctx);
  ctx.frame_seed = 2;
  const auto f2 = b.capture(observe_pose(), ctx);
  EXPECT_EQ(b.clean_renders(), 1u);
  int differ = 0;
  for (std::size_t i = 0; i < f1.cloud.size(); i += 31) {
    if (std::isfinite(f1.cloud.xyz[i].z()) && f1.cloud.xyz[i] != f2.cloud.xyz[i]) ++differ;
  }
  EXPECT_GT(differ, 1000) << "every frame needs its own sensor noise";
  ctx.frame_seed = 1;
  const auto f1b = b.capture(observe_pose(), ctx);
  for (std::size_t i = 0; i < f1.cloud.size(); i += 97) {
    if (std::isfinite(f1.cloud.xyz[i].z())) {
      EXPECT_EQ(f1.cloud.xyz[i], f1b.cloud.xyz[i]);
    }
  }
  // The same as an uncached render of that frame.
  const auto ref =
      SimRenderer(Intrinsics::d435(640, 480), NoiseParams{}).render(s, observe_pose(), 1);
  for (std::size_t i = 0; i < ref.cloud.size(); i += 97) {
    if (std::isfinite(ref.cloud.xyz[i].z())) {
      EXPECT_EQ(ref.cloud.xyz[i], f1.cloud.xyz[i]);
    }
  }
  b.capture(common::look_at(Eigen::Vector3d(0.02, 0.22, 0.62), Eigen::Vector3d(0.0, 0.55, 0.12)),
            ctx);
  EXPECT_EQ(b.clean_renders(), 2u) << "another pose is another ray-cast";
  s.wetness = 0.9;
  ctx.scene = s;
  b.capture(common::look_at(Eigen::Vector3d(0.02, 0.22, 0.62), Eigen::Vector3d(0.0, 0.55, 0.12)),
            ctx);
  EXPECT_EQ(b.clean_renders(), 3u) << "another scene is another ray-cast";
}

TEST(SimRenderer, WhiteReferencePatchOnThePotWall) {
  SceneParams with, without;
  without.reference_patch = false;
  with.plant.enabled = without.plant.enabled = false;
  SimRenderer r(Intrinsics::d435(640, 480), no_noise());
  const auto a = r.render(with, observe_pose(), 0);
  const auto b = r.render(without, observe_pose(), 0);
  std::size_t changed = 0, brighter = 0, on_wall = 0;
  const Eigen::Isometry3d T = observe_pose();
  for (std::size_t i = 0; i < a.cloud.size(); ++i) {
    if (a.cloud.rgb[i] == b.cloud.rgb[i]) continue;
    ++changed;
    brighter += a.cloud.rgb[i][0] > b.cloud.rgb[i][0] + 100 && a.cloud.rgb[i][2] > 130;
    if (!std::isfinite(a.cloud.xyz[i].z())) continue;
    const Eigen::Vector3d q = T * a.cloud.xyz[i].cast<double>();
    const double rxy = (q.head<2>() - with.pot_center).norm();
    on_wall += q.y() < with.pot_center.y() && std::abs(q.x() - with.pot_center.x()) < 0.021 &&
               rxy > 0.5 * with.pot.top_diameter_m - 0.005 &&
               rxy < 0.5 * with.pot.top_diameter_m + with.pot.rim_width_m + 0.002 &&
               q.z() > with.pot.height_m - with.pot.rim_height_m - 0.002;
  }
  EXPECT_GT(changed, 200u);
  EXPECT_EQ(brighter, changed);
  EXPECT_EQ(on_wall, changed) << "the label is over the near side of the rim";
}

TEST(PlantFromGrowth, TheWorldsLeafAreaAndHeightBecomeTheRenderedPlant) {
  // One-sided leaf area of the rendered leaves (ellipses of the semi-axes), over many seeds.
  auto rendered_area = [](double area, double height) {
    double sum = 0.0;
    int n = 0;
    for (std::uint32_t seed = 1; seed <= 40; ++seed) {
      SceneParams s;
      s.seed = seed;
      plant_from_growth(area, height, s.plant);
      const SceneTruth t = SimRenderer::truth(s);
      for (const auto& l : t.plant.leaves) sum += M_PI * l.semi_axes.x() * l.semi_axes.y();
      ++n;
      EXPECT_NEAR(t.plant.stem_z_hi - t.soil_center.z(), height, 0.01);
    }
    return sum / n;
  };
  for (double area : {0.008, 0.02, 0.045}) {
    EXPECT_NEAR(rendered_area(area, 0.18), area, 0.12 * area) << area;
  }
  PlantParams small, large;
  plant_from_growth(0.008, 0.1, small);
  plant_from_growth(0.045, 0.22, large);
  EXPECT_LT(small.leaves, large.leaves);
  EXPECT_LT(small.leaf_length_m, large.leaf_length_m);
  // Not a usable plant: the configured one stays.
  PlantParams kept;
  plant_from_growth(0.0, 0.2, kept);
  plant_from_growth(std::nan(""), 0.2, kept);
  EXPECT_EQ(kept, PlantParams{});
  // Through the container's scene, with its range checks.
  ContainerScene c;
  c.pot_height_m = 0.18;
  c.pot_top_diameter_m = 0.2;
  c.soil_surface_height_m = 0.15;
  c.leaf_area_m2 = 0.02;
  c.plant_height_m = 0.15;
  SceneParams scene;
  EXPECT_EQ(apply_container(c, scene), "");
  EXPECT_DOUBLE_EQ(scene.plant.stem_height_m, 0.15);
  c.leaf_area_m2 = -1.0;
  EXPECT_EQ(apply_container(c, scene), "leaf_area_m2 out of range");
  c.leaf_area_m2 = 0.02;
  c.plant_height_m = std::nan("");
  EXPECT_EQ(apply_container(c, scene), "plant_height_m out of range");
}

TEST(PlantTruth, TheRenderersPlantWithItsVolumeCoverAndClearance) {
  SceneParams s;
  s.seed = 5;
  s.plant.leaves = 6;
  const SceneTruth t = SimRenderer::truth(s);
  ASSERT_TRUE(t.plant.present);
  ASSERT_EQ(t.plant.leaves.size(), 6u);
  EXPECT_EQ(t.plant.stem_xy, t.stem_xy);
  // Leaves: semi-axes half the configured length range, width and thickness.
  for (const auto& l : t.plant.leaves) {
    EXPECT_NEAR(l.semi_axes.z(), 0.5 * s.plant.leaf_thickness_m, 1e-12);
    EXPECT_TRUE(l.contains(l.center));
    EXPECT_FALSE(l.contains(l.center + 1.01 * l.semi_axes.x() * l.axes.col(0)));
    EXPECT_TRUE(l.contains(l.center + 0.99 * l.semi_axes.x() * l.axes.col(0)));
  }
  // Every sample lies in the stem or a leaf.
  const auto pts = t.plant.sample(0.002);
  ASSERT_GT(pts.size(), 1000u);
  for (std::size_t i = 0; i < pts.size(); i += 37) {
    const auto& q = pts[i];
    bool in = (q.head<2>() - t.plant.stem_xy).norm() <= t.plant.stem_radius_m + 1e-9;
    for (const auto& l : t.plant.leaves) in = in || l.contains(q);
    EXPECT_TRUE(in) << q.transpose();
  }
  // Analytic volume: stem cylinder above the soil plus 4/3 pi abc per leaf.
  double v = M_PI * std::pow(t.plant.stem_radius_m, 2) * (t.plant.stem_z_hi - t.soil_center.z());
  for (const auto& l : t.plant.leaves) v += 4.0 / 3.0 * M_PI * l.semi_axes.prod();
  EXPECT_NEAR(t.plant.volume_m3(t.soil_center.z()), v, 1e-12);
  EXPECT_GE(t.plant.top_z(), t.plant.stem_z_hi);
  // Cover: some, not all, of the pot's top disk; none far away.
  const double cover = PlantTruth::cover_fraction(pts, s.pot_center, 0.1);
  EXPECT_GT(cover, 0.05);
  EXPECT_LT(cover, 0.9);
  EXPECT_EQ(PlantTruth::cover_fraction(pts, s.pot_center + Eigen::Vector2d(1.0, 0.0), 0.05), 0.0);
  // The stem's axis is at distance 0; 5 cm beside a lone stem (no leaf there) it is ~5 cm.
  EXPECT_LT(PlantTruth::horizontal_clearance(pts, t.plant.stem_xy, 0.0, 1.0), 1e-9);
  EXPECT_TRUE(std::isinf(PlantTruth::horizontal_clearance(pts, t.plant.stem_xy, 5.0, 6.0)));
  SceneParams bare = s;
  bare.plant.enabled = false;
  EXPECT_FALSE(SimRenderer::truth(bare).plant.present);
  EXPECT_TRUE(SimRenderer::truth(bare).plant.sample().empty());
}

}  // namespace
}  // namespace iwm::camera
