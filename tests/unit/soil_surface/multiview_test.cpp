// The visit's occupancy map (OctoMap) and the multi-view perception (issue 13): carving, the
// flying-pixel filter, the probe path, the canopy, the map's files, and K rendered views against
// the renderer's truth.
#include "iwm/soil_surface/multiview.hpp"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "iwm/camera/sim_renderer.hpp"
#include "iwm/common/workstation.hpp"

namespace iwm::soil_surface {
namespace {

constexpr double kPotR = 0.1, kTop = 0.18, kSoil = 0.14;
const Eigen::Vector2d kPot(0.0, 0.55);
const Eigen::Vector4d kPlane(0.0, 0.0, 1.0, -kSoil);  // z = soil

/// A camera `height` above `look` looking straight down (optical z = -z of the base).
Eigen::Isometry3d down_from(const Eigen::Vector3d& eye) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  T.translation() = eye;
  return T;
}

/// An organised cloud a camera at T sees of `surface(x, y) -> z` (base frame) on a grid of
/// `n` x `n` rays spread over +-half_angle; NaN where surface returns NaN.
struct Synthetic {
  std::vector<Eigen::Vector3f> xyz;
  std::uint32_t n = 0;
  CloudView view() const { return CloudView::from_points(xyz, n, n); }
};

template <class Surface>
Synthetic look(const Eigen::Isometry3d& T, Surface surface, std::uint32_t n = 160,
               double half = 0.45) {
  Synthetic s;
  s.n = n;
  s.xyz.resize(static_cast<std::size_t>(n) * n);
  const Eigen::Vector3d o = T.translation();
  for (std::uint32_t v = 0; v < n; ++v) {
    for (std::uint32_t u = 0; u < n; ++u) {
      const Eigen::Vector3d dc(std::tan(half) * (2.0 * u / (n - 1) - 1.0),
                               std::tan(half) * (2.0 * v / (n - 1) - 1.0), 1.0);
      const Eigen::Vector3d d = T.linear() * dc;
      // March down to the surface (its z along the ray, base frame).
      float nan = std::numeric_limits<float>::quiet_NaN();
      Eigen::Vector3f out(nan, nan, nan);
      for (double t = 0.05; t < 2.0; t += 0.0005) {
        const Eigen::Vector3d p = o + t * d;
        const double z = surface(p.x(), p.y());
        if (std::isnan(z)) continue;
        if (p.z() <= z) {
          out = (T.inverse() * p).cast<float>();
          break;
        }
      }
      s.xyz[static_cast<std::size_t>(v) * n + u] = out;
    }
  }
  return s;
}

double flat_soil(double x, double y) {
  return std::hypot(x - kPot.x(), y - kPot.y()) < kPotR ? kSoil : 0.0;
}

OccupancyMap make_map(OccupancySettings s = {}) {
  return OccupancyMap(s, Eigen::Vector3d(kPot.x(), kPot.y(), 0.0), kPotR, kTop);
}

TEST(OccupancyMap, RaysCarveFreeSpaceAndReturnsAreOccupied) {
  auto map = make_map();
  const auto T = down_from(Eigen::Vector3d(kPot.x(), kPot.y(), 0.6));
  const auto c = look(T, flat_soil);
  const InsertStats st = map.insert(c.view(), T);
  map.finish();
  EXPECT_GT(st.points, 10000u);
  EXPECT_GT(st.endpoints, 500u);
  EXPECT_GT(st.free_voxels, 10000u);
  // The soil is occupied, the air over it free, under it unknown.
  EXPECT_EQ(map.cell(Eigen::Vector3f(0.0f, 0.55f, kSoil - 0.001f)), OccupancyMap::Cell::Occupied);
  EXPECT_EQ(map.cell(Eigen::Vector3f(0.0f, 0.55f, 0.25f)), OccupancyMap::Cell::Free);
  EXPECT_EQ(map.cell(Eigen::Vector3f(0.0f, 0.55f, 0.08f)), OccupancyMap::Cell::Unknown);
  EXPECT_EQ(map.cell(Eigen::Vector3f(5.0f, 0.55f, 0.25f)), OccupancyMap::Cell::Unknown);
}

TEST(OccupancyMap, AStrayReturnIsCarvedByTheViewsThatSeeThroughIt) {
  auto map = make_map();
  // View A sees a stray return 5 cm over the soil (a lone pixel: not caught by the edge
  // filter, which needs the neighbours of an organised cloud).
  const Eigen::Vector3d stray(0.02, 0.56, kSoil + 0.05);
  const auto Ta = down_from(Eigen::Vector3d(-0.1, 0.5, 0.6));
  std::vector<Eigen::Vector3f> one{(Ta.inverse() * stray).cast<float>()};
  map.insert(CloudView::from_points(one, 1, 1), Ta);
  map.finish();
  ASSERT_EQ(map.cell(stray.cast<float>()), OccupancyMap::Cell::Occupied);
  // Three views whose rays to the soil pass through it.
  for (const double dx : {0.0, 0.01, -0.01}) {
    const Eigen::Vector3d eye(stray.x() + dx, stray.y(), 0.6);
    const auto T = down_from(eye);
    const auto c = look(T, flat_soil);
    map.insert(c.view(), T);
  }
  map.finish();
  EXPECT_EQ(map.cell(stray.cast<float>()), OccupancyMap::Cell::Free);
  EXPECT_EQ(map.cell(Eigen::Vector3f(0.0f, 0.55f, kSoil - 0.001f)), OccupancyMap::Cell::Occupied);
}

TEST(OccupancyMap, FlyingPixelsBetweenTwoSurfacesAreNotInserted) {
  // Rows of a foreground at 0.3 m and a background at 0.6 m, one pixel in between on each row.
  std::vector<Eigen::Vector3f> xyz;
  const std::uint32_t w = 9, h = 5;
  for (std::uint32_t v = 0; v < h; ++v) {
    for (std::uint32_t u = 0; u < w; ++u) {
      const float z = u < 4 ? 0.3f : (u == 4 ? 0.45f : 0.6f);
      xyz.emplace_back(0.01f * u, 0.01f * v, z);
    }
  }
  OccupancySettings s;
  auto map = make_map(s);
  const auto T = down_from(Eigen::Vector3d(kPot.x(), kPot.y(), 0.6));
  const InsertStats st = map.insert(CloudView::from_points(xyz, w, h), T);
  EXPECT_EQ(st.flying, h);
  EXPECT_EQ(st.points, w * h - h);
  s.edge_filter_m = 0.0;  // off
  auto unfiltered = make_map(s);
  EXPECT_EQ(unfiltered.insert(CloudView::from_points(xyz, w, h), T).flying, 0u);
}

TEST(OccupancyMap, ThePathAvoidsALeafAndSaysWhyWhenTheSoilIsCovered) {
  // A leaf (a 6 x 6 cm slab 6 cm over the soil) over the preferred target, seen from above.
  auto with_leaf = [](double half, double height = 0.06) {
    return [half, height](double x, double y) {
      if (std::abs(x - 0.0) < half && std::abs(y - 0.50) < half) return kSoil + height;
      return flat_soil(x, y);
    };
  };
  std::vector<Eigen::Vector3f> soil;
  for (double x = -0.09; x <= 0.09; x += 0.004) {
    for (double y = 0.46; y <= 0.64; y += 0.004) {
      if (std::hypot(x - kPot.x(), y - kPot.y()) < 0.09) soil.emplace_back(x, y, kSoil);
    }
  }
  OccupancySettings s;
  s.body_radius_m = 0.0;  // the probe alone (the body is tested below)
  {
    auto map = make_map(s);
    for (const double dx : {-0.15, 0.0, 0.15}) {
      const auto T = down_from(Eigen::Vector3d(dx, 0.55, 0.6));
      map.insert(look(T, with_leaf(0.03)).view(), T);
    }
    map.finish();
    const Eigen::Vector3d preferred(0.0, 0.50, kSoil);
    const ClearPath p = map.plan_path(kPlane, kPot, 0.1, preferred, soil);
    ASSERT_TRUE(p.found) << p.reason;
    EXPECT_LT(p.preferred_clearance_m, 0.0);
    EXPECT_GE(p.clearance_m, s.margin_m);
    // Outside the leaf by the probe's radius and the margin, and as near to it as that allows.
    const double out_x = std::abs(p.target.x()) - 0.03, out_y = std::abs(p.target.y() - 0.50) - 0.03;
    EXPECT_GE(std::max(out_x, out_y), s.probe_radius_m + s.margin_m - 1e-9);
    EXPECT_LT((p.target - preferred).norm(), 0.03 + s.probe_radius_m + s.margin_m + 0.01);
    EXPECT_NEAR(p.target.z(), kSoil, 1e-9);
    EXPECT_NEAR(map.clearance_at(kPlane, p.target.head<2>()), p.clearance_m, 1e-6);
    // With a 12 cm probe the flange body (4 cm about the probe, from 6 cm over the soil) meets
    // the same leaf 9 cm over the soil at that target.
    OccupancySettings sb = s;
    sb.body_radius_m = 0.04;
    sb.tool_length_m = 0.12;  // a 12 cm probe: the flange 6 cm over the soil at full depth
    auto body = make_map(sb);
    for (const double dx : {-0.15, 0.0, 0.15}) {
      const auto T = down_from(Eigen::Vector3d(dx, 0.55, 0.6));
      body.insert(look(T, with_leaf(0.03, 0.09)).view(), T);
    }
    body.finish();
    EXPECT_LT(body.clearance_at(kPlane, p.target.head<2>()), 0.0);
  }
  {
    auto map = make_map(s);
    const auto T = down_from(Eigen::Vector3d(0.0, 0.55, 0.6));
    map.insert(look(T, with_leaf(0.12)).view(), T);
    map.finish();
    const ClearPath p = map.plan_path(kPlane, kPot, 0.1, Eigen::Vector3d(0.0, 0.5, kSoil), soil);
    EXPECT_FALSE(p.found);
    EXPECT_NE(p.reason.find("clear of occupied or unseen voxels"), std::string::npos) << p.reason;
    EXPECT_LT(p.clearance_m, s.margin_m);
  }
}

// The camera beside the flange (the shipped D435, 5 cm off the probe axis, its lowest point
// 15 cm over the soil at full depth) meets a leaf 17 cm over the soil on its side; turning the
// flange by 180 deg puts it on the free side, and the planner says so with the yaw.
TEST(OccupancyMap, TheCameraBesideTheFlangeIsTurnedToTheFreeSide) {
  auto leaf_on_plus_x = [](double x, double y) {
    if (x > 0.03 && x < 0.09 && std::abs(y - 0.55) < 0.03) return kSoil + 0.17;
    return flat_soil(x, y);
  };
  std::vector<Eigen::Vector3f> soil;
  for (double x = -0.09; x <= 0.09; x += 0.004) {
    for (double y = 0.46; y <= 0.64; y += 0.004) {
      if (std::hypot(x - kPot.x(), y - kPot.y()) < 0.09) soil.emplace_back(x, y, kSoil);
    }
  }
  const common::Workstation ws =
      common::load_workstation(std::string(IWM_SOURCE_DIR) + "/config/iwm.yaml");
  OccupancySettings s;
  s.tool_length_m = 0.25;
  // The camera alone beside the probe: the flange body about the axis (tested above) would
  // meet the unseen voxels at the leaf's edge whichever way the flange turns.
  s.body_radius_m = 0.0;
  set_camera_body(s, ws.T_flange_camera, Eigen::Vector3d(0.09, 0.025, 0.025));
  ASSERT_NEAR(s.camera_bottom_m, 0.21, 1e-9);
  auto build = [&](const OccupancySettings& st) {
    auto map = make_map(st);
    for (const double dx : {-0.15, 0.0, 0.15}) {
      const auto T = down_from(Eigen::Vector3d(dx, 0.55, 0.6));
      map.insert(look(T, leaf_on_plus_x).view(), T);
    }
    map.finish();
    return map;
  };
  const Eigen::Vector3d preferred(0.0, 0.55, kSoil);
  const Eigen::Vector2d xy = preferred.head<2>();
  {  // yaw 0 only: the camera is over the leaf at the preferred target
    auto map = build(s);

    EXPECT_LT(map.clearance_at(kPlane, xy, 0.0), 0.0);
    EXPECT_GE(map.clearance_at(kPlane, xy, M_PI), s.margin_m);
  }
  {  // without the camera the preferred target is clear at yaw 0
    OccupancySettings none = s;
    set_camera_body(none, ws.T_flange_camera, Eigen::Vector3d::Zero());
    EXPECT_EQ(none.camera_radius_m, 0.0);
    auto map = build(none);
    EXPECT_GE(map.clearance_at(kPlane, xy, 0.0), s.margin_m);
  }
  {  // yaws 0 and 180 deg: the preferred target itself, the flange turned
    OccupancySettings turned = s;
    turned.approach_yaws_rad = {0.0, M_PI};
    auto map = build(turned);
    const ClearPath p = map.plan_path(kPlane, kPot, 0.1, preferred, soil);
    ASSERT_TRUE(p.found) << p.reason;
    EXPECT_LT((p.target - preferred).norm(), 0.006);
    EXPECT_NEAR(p.yaw_rad, M_PI, 1e-12);
    EXPECT_GE(p.clearance_m, s.margin_m);
  }
  {  // yaw 0 only: the target moves away from the leaf until the camera clears it
    auto map = build(s);
    const ClearPath p = map.plan_path(kPlane, kPot, 0.1, preferred, soil);
    ASSERT_TRUE(p.found) << p.reason;
    EXPECT_EQ(p.yaw_rad, 0.0);
    EXPECT_GT((p.target - preferred).norm(), 0.01);
    EXPECT_GE(p.clearance_m, s.margin_m);
  }
}

TEST(OccupancyMap, CanopyOfABlockOverThePot) {
  // A 10 x 10 cm block whose top is 8 cm over the soil, on a stalk: cover = its share of the
  // pot's top disk (0.01 / (pi 0.1^2) = 0.32), height 8 cm.
  auto surface = [](double x, double y) {
    if (std::abs(x) < 0.05 && std::abs(y - 0.55) < 0.05) return kSoil + 0.08;
    return flat_soil(x, y);
  };
  auto map = make_map();
  const auto T = down_from(Eigen::Vector3d(0.0, 0.55, 0.6));
  map.insert(look(T, surface, 240).view(), T);
  map.finish();
  const Canopy c = map.canopy(kPlane, kPot, kPotR, kTop);
  EXPECT_NEAR(c.height_m, 0.08, 0.006);
  EXPECT_NEAR(c.cover_frac, 0.01 / (M_PI * kPotR * kPotR), 0.05);
  EXPECT_GT(c.voxels, 300u);  // the top face, one voxel thick
  EXPECT_NEAR(c.volume_m3, c.voxels * 1.25e-7, 1e-12);
  // Without a plant there is no canopy (the rim is the pot, not plant).
  auto bare = make_map();
  bare.insert(look(T, flat_soil).view(), T);
  bare.finish();
  const Canopy none = bare.canopy(kPlane, kPot, kPotR, kTop);
  EXPECT_EQ(none.voxels, 0u);
  EXPECT_EQ(none.cover_frac, 0.0);
}

TEST(OccupancyMap, BinaryAndBtFilesAreOctoMapsThatReadBack) {
  auto map = make_map();
  const auto T = down_from(Eigen::Vector3d(0.0, 0.55, 0.6));
  map.insert(look(T, flat_soil).view(), T);
  map.finish();
  const auto path = std::filesystem::temp_directory_path() / "iwm_multiview_test.bt";
  std::string err;
  ASSERT_TRUE(map.write_bt(path.string(), &err)) << err;
  octomap::OcTree back(path.string());
  EXPECT_DOUBLE_EQ(back.getResolution(), 0.005);
  EXPECT_GT(back.getNumLeafNodes(), 1000u);
  octomap::OcTree from_msg(0.005);
  std::istringstream is(map.binary());
  ASSERT_TRUE(from_msg.readBinaryData(is));
  EXPECT_EQ(from_msg.getNumLeafNodes(), back.getNumLeafNodes());
  // The soil under the pot axis is occupied in what was read back.
  const auto* node = back.search(0.0, 0.55, kSoil - 0.001);
  ASSERT_NE(node, nullptr);
  EXPECT_TRUE(back.isNodeOccupied(node));
  std::filesystem::remove(path);
  EXPECT_FALSE(map.write_bt("/nonexistent-dir/x.bt", &err));
  EXPECT_NE(err.find("/nonexistent-dir/x.bt"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// K rendered views against the renderer's truth.

struct Views {
  std::vector<camera::Frame> frames;
  std::vector<RgbView> rgb;
  std::vector<ViewInput> inputs;
};

Views render(const camera::SceneParams& s, const std::vector<Eigen::Isometry3d>& poses) {
  const camera::SimRenderer r(camera::Intrinsics::d435(640, 480), camera::NoiseParams{});
  Views v;
  for (std::size_t i = 0; i < poses.size(); ++i) v.frames.push_back(r.render(s, poses[i], 3 + i));
  for (const auto& f : v.frames) {
    v.rgb.push_back({reinterpret_cast<const std::uint8_t*>(f.cloud.rgb.data()),
                     f.cloud.rgb.size() * 3, f.cloud.width, f.cloud.height, 0});
  }
  for (std::size_t i = 0; i < v.frames.size(); ++i) {
    const auto& c = v.frames[i].cloud;
    v.inputs.push_back({CloudView::from_points(c.xyz, c.width, c.height), poses[i], &v.rgb[i]});
  }
  return v;
}

/// The observation pose and views from the left and right of the pot (as the arm's view
/// planner gives them with the shipped workstation).
std::vector<Eigen::Isometry3d> three_views() {
  const Eigen::Vector3d look(0.0, 0.55, 0.12);
  return {common::look_at(Eigen::Vector3d(0.0, 0.22, 0.62), look),
          common::look_at(Eigen::Vector3d(-0.344, 0.55, 0.611), look),
          common::look_at(Eigen::Vector3d(0.344, 0.55, 0.611), look)};
}

camera::SceneParams grown(std::uint32_t seed, int leaves, double leaf_len) {
  camera::SceneParams s;
  s.seed = seed;
  s.plant.leaves = leaves;
  s.plant.leaf_length_m = leaf_len;
  s.plant.stem_height_m = 0.2;
  return s;
}

PotContext pot_of(const camera::SceneParams& s) {
  PotContext p{s.table_z, s.pot.height_m, s.pot.top_diameter_m};
  p.expected_center = s.pot_center;
  return p;
}

TEST(MultiView, OneViewIsTodaysDetection) {
  const auto s = grown(4, 8, 0.07);
  const Views v = render(s, {three_views()[0]});
  const MultiViewPerception mv{PipelineSettings{}};
  const auto m = mv.detect(v.inputs, pot_of(s));
  const auto d = mv.pipeline().detect(v.inputs[0].cloud, v.inputs[0].T_base_camera, pot_of(s),
                                      v.inputs[0].rgb);
  EXPECT_EQ(m.detection.status, d.status);
  EXPECT_EQ(m.detection.reason, d.reason);
  EXPECT_EQ(m.detection.inliers, d.inliers);
  EXPECT_TRUE(m.detection.center.isApprox(d.center));
  EXPECT_TRUE(m.detection.target.isApprox(d.target));
  EXPECT_EQ(m.detection.appearance.pixels, d.appearance.pixels);
  ASSERT_EQ(m.views.size(), 1u);
  EXPECT_GT(m.views[0].soil_seen_frac, 0.3);
  EXPECT_DOUBLE_EQ(m.soil_seen_frac, m.views[0].soil_seen_frac);
  ASSERT_NE(m.map, nullptr);
  // The single view's target is reported with its clearance in the map.
  EXPECT_DOUBLE_EQ(m.clearance_m, m.path.preferred_clearance_m);
}

TEST(MultiView, ThreeViewsSeeMoreSoilAndTheirTargetClearsTheTruePlant) {
  MultiViewSettings ms;
  ms.occupancy.body_radius_m = 0.0;  // the probe's own path (the body is scored in the bench)
  const MultiViewPerception mv{PipelineSettings{}, ms};
  int clear = 0, tried = 0;
  for (std::uint32_t seed : {11u, 12u, 13u, 14u}) {
    const auto s = grown(seed, 10, 0.075);
    const auto truth = camera::SimRenderer::truth(s);
    const auto plant = truth.plant.sample();
    const Views v = render(s, three_views());
    const auto one = mv.detect({v.inputs[0]}, pot_of(s));
    const auto three = mv.detect(v.inputs, pot_of(s));
    SCOPED_TRACE("seed " + std::to_string(seed) + ": " + three.detection.reason);
    ASSERT_EQ(three.views.size(), 3u);
    EXPECT_GT(three.soil_seen_frac, one.soil_seen_frac);
    EXPECT_GE(three.soil_seen_frac, 0.9);
    for (const auto& r : three.views) EXPECT_GT(r.insert.endpoints, 1000u);
    EXPECT_LT((three.detection.center - truth.soil_center).head<2>().norm(), 0.004);
    ++tried;
    if (three.detection.status != Status::Ok) {
      EXPECT_EQ(three.detection.status, Status::NoClearPath);
      continue;
    }
    ++clear;
    EXPECT_GE(three.clearance_m, ms.occupancy.margin_m);
    // The truth: no plant point within the probe's radius over the target.
    const double true_clear = camera::PlantTruth::horizontal_clearance(
        plant, three.detection.target.head<2>(), truth.soil_center.z() + 0.002, 1.0);
    EXPECT_GT(true_clear, ms.occupancy.probe_radius_m);
    EXPECT_GT(three.canopy.cover_frac, 0.1);
    EXPECT_NEAR(three.canopy.height_m, truth.plant.top_z() - truth.soil_center.z(), 0.015);
  }
  EXPECT_GE(clear, 2) << "of " << tried;
}

TEST(MultiView, ABadViewIsRefusedByNumberAndAClosedCanopyHasNoClearPath) {
  const MultiViewPerception mv{PipelineSettings{}};
  const auto s = grown(21, 20, 0.11);
  Views v = render(s, three_views());
  auto bad = v.inputs;
  bad[1].T_base_camera.matrix()(0, 0) = std::nan("");
  const auto m = mv.detect(bad, pot_of(s));
  EXPECT_EQ(m.detection.status, Status::BadInput);
  EXPECT_NE(m.detection.reason.find("view 1"), std::string::npos) << m.detection.reason;
  auto empty = v.inputs;
  empty[2].cloud = CloudView{};
  EXPECT_EQ(mv.detect(empty, pot_of(s)).detection.status, Status::BadInput);
  EXPECT_EQ(mv.detect({}, pot_of(s)).detection.status, Status::BadInput);
  // Twenty 11 cm leaves close over the pot: the flange body cannot pass anywhere.
  const auto closed = mv.detect(v.inputs, pot_of(s));
  EXPECT_EQ(closed.detection.status, Status::NoClearPath) << closed.detection.reason;
  EXPECT_FALSE(closed.detection.reason.empty());
  EXPECT_GT(closed.canopy.cover_frac, 0.6);
}

}  // namespace
}  // namespace iwm::soil_surface
