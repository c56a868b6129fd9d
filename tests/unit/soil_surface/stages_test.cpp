#include "iwm/soil_surface/stages.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "iwm/soil_surface/pipeline.hpp"
#include "iwm/soil_surface/soil_surface_config.hpp"

namespace iwm::soil_surface {
namespace {

constexpr float kNan = std::numeric_limits<float>::quiet_NaN();

Points disk(double cx, double cy, double z, double r, double step) {
  Points p;
  for (double x = -r; x <= r; x += step)
    for (double y = -r; y <= r; y += step)
      if (x * x + y * y <= r * r) p.emplace_back(cx + x, cy + y, z);
  return p;
}

TEST(CloudView, CheckRejectsInconsistentLayouts) {
  std::vector<Eigen::Vector3f> xyz(12, Eigen::Vector3f::Zero());
  auto v = CloudView::from_points(xyz, 4, 3);
  EXPECT_TRUE(v.check().empty());
  auto bad = v;
  bad.size_bytes -= 1;
  EXPECT_FALSE(bad.check().empty());
  bad = v;
  bad.z_offset = 10;
  EXPECT_FALSE(bad.check().empty());
  bad = v;
  bad.width = 0;
  EXPECT_FALSE(bad.check().empty());
  bad = v;
  bad.data = nullptr;
  EXPECT_FALSE(bad.check().empty());
}

// Found by tests/fuzz (tests/fuzz/crashes/pointcloud_x_offset_wraps): header fields near 2^32
// must not wrap in the checks and pass a layout that reads far outside the sample.
TEST(CloudView, CheckDoesNotWrapOnHostileHeaders) {
  std::vector<Eigen::Vector3f> xyz(12, Eigen::Vector3f::Zero());
  const auto v = CloudView::from_points(xyz, 4, 3);
  auto bad = v;
  bad.x_offset = 0xFFFFFFFEu;  // off + 4 wraps to 2 in 32 bits
  EXPECT_FALSE(bad.check().empty());
  bad = v;
  bad.row_step = 0;
  bad.width = 0x40000000u;  // width * point_step wraps in 32 bits
  bad.height = 1;
  EXPECT_FALSE(bad.check().empty());
  RgbView img;
  std::vector<std::uint8_t> px(12, 0);
  img.data = px.data();
  img.size_bytes = px.size();
  img.width = 0x55555556u;  // 3 * width wraps to 2
  img.height = 1;
  EXPECT_FALSE(img.check().empty());
}

TEST(CropFilter, Eq1WithTransformAndPixelIndices) {
  CropSettings s;
  s.table_z = 0.1;
  s.pot_height_m = 0.2;
  s.epsilon_m = 0.01;
  s.table_margin_m = 0.005;
  std::vector<Eigen::Vector3f> xyz = {
      {0.0f, 0.5f, 0.2f},    // in
      {0.0f, 0.5f, 0.104f},  // table + noise: out (margin)
      {0.0f, 0.5f, 0.32f},   // above pot + eps: out
      {0.4f, 0.5f, 0.2f},    // x out of reach
      {0.0f, 0.9f, 0.2f},    // y out of reach
      {kNan, 0.5f, 0.2f},    // NaN
      {0.1f, 0.6f, 0.305f},  // in (below z_TT + z_pot + eps)
  };
  // Camera frame = base shifted by (0, 0, -1): T_base_camera translates +1 in z.
  for (auto& p : xyz) p.z() -= 1.0f;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation().z() = 1.0;
  const auto c = CropFilter(s).apply(CloudView::from_points(xyz, 7, 1), T);
  ASSERT_EQ(c.points.size(), 2u);
  EXPECT_EQ(c.pixels[0], 0u);
  EXPECT_EQ(c.pixels[1], 6u);
  EXPECT_NEAR(c.points[0].z(), 0.2f, 1e-6);
  EXPECT_EQ(c.finite_points, 6u);
  EXPECT_EQ(c.input_points, 7u);
  s.pot_radius_m = 0.05;
  s.pot_center = {0.0, 0.5};
  EXPECT_EQ(CropFilter(s).apply(CloudView::from_points(xyz, 7, 1), T).points.size(), 1u);
}

// The crop is bounded in y on both sides: a crafted point far behind the robot (which would
// stretch the octree's box past its 21-bit keys) is dropped.
TEST(CropFilter, BoundedBelowInY) {
  CropSettings s;
  s.table_z = 0.0;
  s.pot_height_m = 0.2;
  std::vector<Eigen::Vector3f> xyz = {
      {0.0f, 0.5f, 0.1f},       // in
      {0.0f, -1e30f, 0.1f},     // far behind: out
      {0.0f, -0.01f, 0.1f},     // just behind the base plane: out
      {0.0f, 0.01f, 0.1f},      // in
  };
  const auto c = CropFilter(s).apply(CloudView::from_points(xyz, 4, 1), Eigen::Isometry3d::Identity());
  ASSERT_EQ(c.points.size(), 2u);
  EXPECT_EQ(c.pixels[0], 0u);
  EXPECT_EQ(c.pixels[1], 3u);
  s.y_min = -2.0;
  EXPECT_EQ(CropFilter(s).apply(CloudView::from_points(xyz, 4, 1), Eigen::Isometry3d::Identity())
                .points.size(),
            3u);
}

TEST(CropFilter, ThreadsSplitTheRowsAndJoinThemInOrder) {
  std::vector<Eigen::Vector3f> xyz;
  for (int v = 0; v < 5; ++v) {
    for (int u = 0; u < 4; ++u) {
      const float nan = std::numeric_limits<float>::quiet_NaN();
      xyz.emplace_back(0.01f * u, 0.5f + 0.01f * v, (u + v) % 3 == 0 ? nan : 0.1f);
    }
  }
  const auto view = CloudView::from_points(xyz, 4, 5);
  CropSettings s;
  const auto one = CropFilter(s).apply(view, Eigen::Isometry3d::Identity());
  ASSERT_GT(one.points.size(), 5u);
  for (int k : {2, 3, 5, 9}) {  // 9 > rows: as many threads as rows
    s.threads = k;
    const auto r = CropFilter(s).apply(view, Eigen::Isometry3d::Identity());
    EXPECT_EQ(r.points, one.points) << k;
    EXPECT_EQ(r.pixels, one.pixels) << k;
    EXPECT_EQ(r.finite_points, one.finite_points) << k;
    EXPECT_EQ(r.input_points, 20u) << k;
  }
}

TEST(OctreeFilter, RemovesIsolatedPointsAndDownsamples) {
  Points p = disk(0.0, 0.5, 0.1, 0.05, 0.001);
  const std::size_t dense = p.size();
  p.emplace_back(0.0f, 0.5f, 0.2f);  // isolated points 10 cm above
  p.emplace_back(0.02f, 0.51f, 0.15f);
  p.emplace_back(0.021f, 0.51f, 0.15f);
  const auto f = OctreeFilter().apply(p);
  EXPECT_LT(f.points.size(), dense / 10);
  EXPECT_GT(f.points.size(), 250u);
  EXPECT_GE(f.removed_voxels, 2u);
  for (const auto& q : f.points) EXPECT_NEAR(q.z(), 0.1f, 1e-4);
  OctreeSettings off;
  off.enabled = false;
  EXPECT_EQ(OctreeFilter(off).apply(p).points.size(), p.size());
}

// A stray point 1 m away stretches the octree's box to millions of cells while only a few
// thousand are occupied; the points at the box's lowest corner have key 0 in some axis.
TEST(OctreeFilter, FarStrayPointsAreRemovedAndEveryKeptPointBelongsToAKeptVoxel) {
  Points p = disk(0.0, 0.5, 0.1, 0.05, 0.001);
  const std::size_t dense = p.size();
  p.emplace_back(-0.9f, -0.4f, -0.6f);  // the lowest corner, alone
  p.emplace_back(-0.9f, -0.4f, -0.6f);  // twice: enough points, no neighbours
  for (int i = 0; i < 20; ++i) p.emplace_back(0.5f + 0.01f * i, 0.9f, 0.5f);  // a sparse line
  const auto f = OctreeFilter().apply(p);
  // The disk (less the odd edge voxel with a single point) and nothing else.
  EXPECT_LE(f.kept.size(), dense);
  EXPECT_GT(f.kept.size(), dense * 99 / 100);
  for (const auto& q : f.kept) EXPECT_NEAR(q.z(), 0.1f, 1e-6);
  EXPECT_GE(f.removed_voxels, 21u);
  // Each centroid is near the kept points of its voxel, so within a voxel's diagonal of one.
  for (const auto& c : f.points) {
    float best = 1e9f;
    for (const auto& q : f.kept) best = std::min(best, (q - c).norm());
    EXPECT_LT(best, 0.005f * 1.74f);
  }
  // Grouped by voxel: consecutive kept points are in one voxel or start another, so the
  // same input gives the same output, in the same order.
  const auto again = OctreeFilter().apply(p);
  EXPECT_EQ(again.kept, f.kept);
  EXPECT_EQ(again.points, f.points);
}

TEST(BinSegmentation, ScoresFollowEq2) {
  const auto s = BinSegmentation::scores({10, 100, 20});
  // c = 1: s1 = 90/111*100, s2 = 80/121*100
  EXPECT_NEAR(s[1], 0.5 * (90.0 / 111.0 * 100.0 + 80.0 / 121.0 * 100.0), 1e-9);
  EXPECT_NEAR(s[0], 0.5 * (10.0 / 11.0 * 10.0 + 90.0 / 111.0 * 10.0), 1e-9);
}

TEST(BinSegmentation, FindsTheDenseLayerAmongWallsAndStopsBelow1cm) {
  Points p = disk(0.0, 0.55, 0.14, 0.09, 0.004);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int i = 0; i < 800; ++i) {  // a wall from the table to the rim, and a plant above
    const float a = 6.28f * u(rng);
    p.emplace_back(0.1f * std::cos(a), 0.55f + 0.1f * std::sin(a), 0.005f + 0.175f * u(rng));
  }
  for (int i = 0; i < 200; ++i) p.emplace_back(0.02f * u(rng), 0.55f, 0.15f + 0.05f * u(rng));
  const auto r = BinSegmentation().apply(p);
  ASSERT_FALSE(r.history.empty());
  EXPECT_LT(r.history.back().dz, 0.0134);
  EXPECT_GE(r.history.back().dz, 0.01 - 1e-12);
  EXPECT_EQ(r.history.size(), 7u);  // 7, 5.25, 3.94, 2.95, 2.21, 1.66, 1.25 cm
  EXPECT_LT(r.z_lo, 0.14);
  EXPECT_GT(r.z_hi, 0.14);
  EXPECT_LT(r.z_hi - r.z_lo, 2 * 0.0125 + 1e-3);  // best bin of the last dz plus dz/2 each side
  for (const auto& q : r.points) EXPECT_NEAR(q.z(), 0.14, 0.02);
}

TEST(PlaneFitter, FitsNoisyTiltedPlane) {
  std::mt19937 rng(5);
  std::normal_distribution<float> n(0.0f, 0.001f);
  Points p;
  const double slope = std::tan(5.0 * M_PI / 180.0);
  for (const auto& q : disk(0.0, 0.5, 0.0, 0.08, 0.004)) {
    p.emplace_back(q.x(), q.y(), 0.1 + slope * q.x() + n(rng));
  }
  p.emplace_back(0.0f, 0.5f, 0.3f);
  const auto f = PlaneFitter().fit(p);
  ASSERT_TRUE(f.found);
  EXPECT_NEAR(f.tilt_deg, 5.0, 0.5);
  EXPECT_GT(f.coeffs[2], 0.0);
  EXPECT_NEAR(plane_z(f.coeffs, 0.0, 0.5), 0.1, 0.001);
  EXPECT_LT(f.residual_rms_m, 0.002);
  EXPECT_GT(f.inliers.size(), p.size() * 9 / 10);
  EXPECT_FALSE(PlaneFitter().fit(Points(2, Eigen::Vector3f::Zero())).found);
}

TEST(PaperEstimate, MedianAndMinimumY) {
  const Points p = {{0.0f, 0.5f, 0.1f}, {0.1f, 0.4f, 0.2f}, {-0.1f, 0.6f, 0.3f}};
  const auto e = paper_estimate(p);
  ASSERT_TRUE(e.valid);
  EXPECT_NEAR(e.center.x(), 0.0, 1e-6);
  EXPECT_NEAR(e.center.y(), 0.5, 1e-6);
  EXPECT_NEAR(e.center.z(), 0.2, 1e-6);
  EXPECT_NEAR(e.g_min.y(), 0.4, 1e-6);
  EXPECT_NEAR(e.g_min.x(), 0.0, 1e-6);
  EXPECT_FALSE(paper_estimate({}).valid);
}

TEST(RimEstimator, CircleFromAnArcWithOutliers) {
  std::vector<Eigen::Vector2d> xy;
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 0.0005);
  for (int i = 0; i < 200; ++i) {
    const double a = -2.5 + 3.5 * i / 200.0;  // an arc of 200 degrees
    xy.emplace_back(0.01 + 0.1 * std::cos(a) + n(rng), 0.55 + 0.1 * std::sin(a) + n(rng));
  }
  for (int i = 0; i < 60; ++i) xy.emplace_back(0.01 + 0.001 * i, 0.55);  // a stem-like line
  const auto c = RimEstimator().fit_circle(xy, 0.08, 0.12);
  ASSERT_TRUE(c.has_value());
  EXPECT_NEAR(c->c.x(), 0.01, 0.001);
  EXPECT_NEAR(c->c.y(), 0.55, 0.001);
  EXPECT_NEAR(c->r, 0.1, 0.001);
}

TEST(RimEstimator, LargestClusterDropsTheNeighbour) {
  Points p = disk(0.0, 0.55, 0.14, 0.09, 0.005);
  const auto n_main = p.size();
  for (const auto& q : disk(0.24, 0.55, 0.14, 0.05, 0.005)) p.push_back(q);
  EXPECT_EQ(RimEstimator().largest_cluster(p).size(), n_main);
  EXPECT_EQ(RimEstimator().nearest_cluster(p, {0.2, 0.5}).size(), p.size() - n_main);
  EXPECT_EQ(RimEstimator().nearest_cluster(p, {0.01, 0.5}).size(), n_main);
}

TEST(TargetPlanner, StepsAwayFromTheStemOrGivesUp) {
  SurfaceEstimate e;
  e.valid = true;
  e.center = {0.0, 0.55, 0.14};
  e.g_min = {0.0, 0.46, 0.14};
  e.soil_radius_m = 0.09;
  const Eigen::Vector4d plane(0.0, 0.0, 1.0, -0.14);
  const Points soil = disk(0.0, 0.55, 0.14, 0.09, 0.005);
  TargetPlanner tp;
  tp.plan(e, plane, {}, soil);
  ASSERT_TRUE(e.target_safe);
  EXPECT_NEAR(e.target.y(), 0.49, 1e-9);
  EXPECT_NEAR(e.target.z(), 0.14, 1e-9);
  Points stem;  // a stem 2-4 cm above the soil right at the first target
  for (int i = 0; i < 5; ++i) stem.emplace_back(0.0f, 0.49f, 0.16f + 0.005f * i);
  tp.plan(e, plane, stem, soil);
  ASSERT_TRUE(e.target_safe);
  EXPECT_GE((e.target.head<2>() - Eigen::Vector2d(0.0, 0.49)).norm(), 0.02 - 1e-6);
  Points block;  // plant everywhere the planner may look
  for (double y = 0.44; y < 0.58; y += 0.004)
    for (double x = -0.06; x <= 0.06; x += 0.004) block.emplace_back(x, y, 0.17f);
  tp.plan(e, plane, block, soil);
  EXPECT_FALSE(e.target_safe);
  EXPECT_NE(e.target_reason.find("stem"), std::string::npos);
  // Paper mode (no disk): the target must have observed soil around it.
  SurfaceEstimate p = e;
  p.soil_radius_m = 0.0;
  tp.plan(p, plane, {}, {});
  EXPECT_FALSE(p.target_safe);
  EXPECT_NE(p.target_reason.find("soil"), std::string::npos);
}

TEST(Appearance, LabOfAUniformPatch) {
  std::vector<std::uint8_t> img(4 * 4 * 3);
  for (std::size_t i = 0; i < img.size(); i += 3) {
    img[i] = 255;
    img[i + 1] = 255;
    img[i + 2] = 255;
  }
  std::vector<std::uint32_t> px(16);
  for (std::uint32_t i = 0; i < 16; ++i) px[i] = i;
  AppearanceSettings s;
  s.min_pixels = 4;
  RgbView v{img.data(), img.size(), 4, 4, 0};
  auto a = AppearanceExtractor(s).compute(v, px);
  EXPECT_EQ(a.pixels, 16u);
  EXPECT_NEAR(a.lightness, 100.0, 0.5);
  EXPECT_NEAR(a.chroma, 0.0, 0.5);
  EXPECT_NEAR(a.texture, 0.0, 1e-3);
  for (std::size_t i = 0; i < img.size(); ++i) img[i] = 0;
  a = AppearanceExtractor(s).compute(v, px);
  EXPECT_NEAR(a.lightness, 0.0, 0.5);
  EXPECT_EQ(AppearanceExtractor().compute(v, px).pixels, 0u);  // fewer than 30
}

TEST(Pipeline, RigidityCheck) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  EXPECT_TRUE(is_rigid(T));
  T(0, 0) = 2.0;
  EXPECT_FALSE(is_rigid(T));
  T = Eigen::Matrix4d::Identity();
  T(3, 0) = 1.0;
  EXPECT_FALSE(is_rigid(T));
  T = Eigen::Matrix4d::Identity();
  T(1, 3) = std::nan("");
  EXPECT_FALSE(is_rigid(T));
  T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = -Eigen::Matrix3d::Identity();  // det -1
  EXPECT_FALSE(is_rigid(T));
}

TEST(SoilSurfaceConfig, DefaultsMatchTheShippedSection) {
  const auto& schema = soil_surface_schema();
  const auto p =
      schema.load_file(std::string(IWM_SOURCE_DIR) + "/config/sections/soil_surface.yaml");
  for (const auto& spec : schema.specs()) {
    EXPECT_TRUE(p.is_set(spec.key)) << "config/sections/soil_surface.yaml lacks " << spec.key;
  }
  const auto a = settings_from(p, common::Workstation{});
  const auto d = settings_from(schema.defaults(), common::Workstation{});
  const PipelineSettings code;
  for (const auto* s : {&a, &d}) {
    EXPECT_EQ(s->method, code.method);
    EXPECT_EQ(s->plane.distance_threshold_m, code.plane.distance_threshold_m);
    EXPECT_EQ(s->octree.min_neighbours, code.octree.min_neighbours);
    EXPECT_EQ(s->rim.soil_radius_quantile, code.rim.soil_radius_quantile);
    EXPECT_EQ(s->rim.band_below_m, code.rim.band_below_m);
    EXPECT_EQ(s->rim.min_sectors, code.rim.min_sectors);
    EXPECT_EQ(s->rim.inlier_threshold_m, code.rim.inlier_threshold_m);
    EXPECT_EQ(s->target.max_offset_m, code.target.max_offset_m);
    EXPECT_EQ(s->bins.initial_dz_m, code.bins.initial_dz_m);
    // The service shares the crop's pass between 2 threads; the library, unless asked, uses
    // the calling thread only (the one-core benchmark).
    EXPECT_EQ(s->crop.threads, 2);
  }
  EXPECT_EQ(code.crop.threads, 1);
  EXPECT_THROW(schema.load_string("soil_surface:\n  method: magic\n"), common::ConfigError);
  EXPECT_THROW(schema.load_string("soil_surface:\n  plane:\n    max_tilt_deg: -1\n"),
               common::ConfigError);
  EXPECT_THROW(schema.load_string("soil_surface:\n  unknown_key: 1\n"), common::ConfigError);
}

// The occupancy keys: the shipped section equals the code's defaults; a box too large to hold
// densely is refused naming the key.
TEST(SoilSurfaceConfig, OccupancyKeysAndABoxTooLargeIsRefused) {
  const auto& schema = soil_surface_schema();
  const auto p =
      schema.load_file(std::string(IWM_SOURCE_DIR) + "/config/sections/soil_surface.yaml");
  const common::Workstation ws =
      common::load_workstation(std::string(IWM_SOURCE_DIR) + "/config/iwm.yaml");
  const MultiViewSettings shipped = multiview_settings_from(p, ws), code;
  EXPECT_EQ(shipped.occupancy.resolution_m, code.occupancy.resolution_m);
  EXPECT_EQ(shipped.occupancy.box_half_width_m, code.occupancy.box_half_width_m);
  EXPECT_EQ(shipped.occupancy.box_height_m, code.occupancy.box_height_m);
  EXPECT_EQ(shipped.occupancy.edge_filter_m, code.occupancy.edge_filter_m);
  EXPECT_EQ(shipped.occupancy.body_radius_m, code.occupancy.body_radius_m);
  EXPECT_EQ(shipped.occupancy.tool_length_m, code.occupancy.tool_length_m);
  EXPECT_EQ(shipped.occupancy.insertion_depth_m, code.occupancy.insertion_depth_m);
  EXPECT_EQ(shipped.carve, code.carve);
  EXPECT_EQ(shipped.single_view_uses_map, code.single_view_uses_map);
  // The shipped camera body: the D435 (90 x 25 x 25 mm) 5 cm beside the flange axis and 4 cm
  // below the flange: its footprint from 3.75 to 6.25 cm in x at yaw 0, +-4.5 cm in y, its
  // lowest point tool length - 4 cm above the tip.
  EXPECT_NEAR(shipped.occupancy.camera_radius_m, 0.0125, 1e-9);
  EXPECT_NEAR(shipped.occupancy.camera_a.x(), 0.05, 1e-9);
  EXPECT_NEAR(shipped.occupancy.camera_b.x(), 0.05, 1e-9);
  EXPECT_NEAR(std::abs(shipped.occupancy.camera_a.y() - shipped.occupancy.camera_b.y()), 0.09, 1e-9);
  EXPECT_NEAR(shipped.occupancy.camera_bottom_m, 0.25 - 0.04, 1e-9);
  EXPECT_EQ(shipped.occupancy.approach_yaws_rad.size(), 6u);
  EXPECT_EQ(shipped.occupancy.approach_yaws_rad.front(), 0.0);
  const auto no_yaws =
      schema.load_string("soil_surface:\n  occupancy:\n    approach_yaws_deg: []\n");
  EXPECT_THROW(multiview_settings_from(no_yaws, ws), common::ConfigError);
  const auto big = schema.load_string(
      "soil_surface:\n  occupancy:\n    resolution_m: 0.002\n    box_half_width_m: 0.5\n");
  try {
    multiview_settings_from(big, ws);
    FAIL() << "a 500 x 500 x 200 voxel box was accepted";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("soil_surface.occupancy.resolution_m"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace iwm::soil_surface
