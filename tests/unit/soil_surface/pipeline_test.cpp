#include "iwm/soil_surface/pipeline.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

#include "iwm/camera/sim_renderer.hpp"
#include "iwm/common/workstation.hpp"
#include "iwm/soil_surface/soil_surface_config.hpp"

namespace iwm::soil_surface {
namespace {

using camera::SceneParams;

Eigen::Isometry3d view(double dx, double dy, double dz) {
  return common::look_at(Eigen::Vector3d(0.0 + dx, 0.22 + dy, 0.62 + dz),
                         Eigen::Vector3d(0.0, 0.55, 0.12));
}

struct Run {
  camera::Frame frame;
  Detection det;
};

Run run(const SceneParams& scene, const Eigen::Isometry3d& pose, bool noise,
        std::uint64_t frame_seed = 0, const PipelineSettings& ps = {}) {
  camera::NoiseParams n;
  n.enabled = noise;
  camera::SimRenderer r(camera::Intrinsics::d435(640, 480), n);
  Run out;
  out.frame = r.render(scene, pose, frame_seed);
  const auto& c = out.frame.cloud;
  RgbView rgb{reinterpret_cast<const std::uint8_t*>(c.rgb.data()), c.rgb.size() * 3, c.width,
              c.height, 0};
  PotContext pot{scene.table_z, scene.pot.height_m, scene.pot.top_diameter_m};
  out.det = SoilSurfacePipeline(ps).detect(CloudView::from_points(c.xyz, c.width, c.height),
                                           out.frame.T_base_camera, pot, &rgb);
  return out;
}

void print(const char* name, const Run& r) {
  const auto& t = *r.frame.truth;
  const auto& d = r.det;
  std::printf("%s status=%s (%s) inl=%zu tilt=%.2f\n", name, to_string(d.status), d.reason.c_str(),
              d.inliers, d.tilt_deg);
  for (const auto* e : {&d.paper, &d.improved}) {
    std::printf("  %-5s valid=%d dc=(%+.1f %+.1f %+.1f) mm dymin=%+.1f mm r=%.1f safe=%d %s\n",
                e->method.c_str(), e->valid, 1e3 * (e->center.x() - t.soil_center.x()),
                1e3 * (e->center.y() - t.soil_center.y()),
                1e3 * (e->center.z() - t.soil_center.z()), 1e3 * (e->g_min.y() - t.g_min.y()),
                1e3 * e->soil_radius_m, e->target_safe, e->target_reason.c_str());
  }
  std::printf("  timings:");
  for (const auto& s : d.timings) std::printf(" %s=%.2f", s.stage.c_str(), s.ms);
  std::printf("  L*=%.1f px=%zu\n", d.appearance.lightness, d.appearance.pixels);
}

TEST(Pipeline, RenderedSceneWithoutNoise) {
  SceneParams s;
  const auto r = run(s, view(0, 0, 0), false);
  print("clean", r);
  const auto& t = *r.frame.truth;
  ASSERT_EQ(r.det.status, Status::Ok) << r.det.reason;
  EXPECT_NEAR(r.det.center.z(), t.soil_center.z(), 0.002);
  EXPECT_NEAR(r.det.center.x(), t.soil_center.x(), 0.004);
  EXPECT_NEAR(r.det.center.y(), t.soil_center.y(), 0.004);
  EXPECT_NEAR(r.det.g_min.y(), t.g_min.y(), 0.004);
  EXPECT_LT(r.det.tilt_deg, 3.0);
  EXPECT_EQ(r.det.method, "rim");
  EXPECT_GT(r.det.appearance.pixels, 1000u);
}

TEST(Pipeline, RenderedSceneWithD435Noise) {
  SceneParams s;
  for (int k = 0; k < 4; ++k) {
    s.seed = 10 + k;
    const auto r = run(s, view(0.03 * k - 0.05, 0.02 * (k % 2), -0.02 * k), true, k);
    print("noisy", r);
    const auto& t = *r.frame.truth;
    ASSERT_EQ(r.det.status, Status::Ok) << r.det.reason;
    EXPECT_NEAR(r.det.center.z(), t.soil_center.z(), 0.002);
    EXPECT_NEAR(r.det.center.x(), t.soil_center.x(), 0.004);
    EXPECT_NEAR(r.det.center.y(), t.soil_center.y(), 0.004);
    EXPECT_NEAR(r.det.g_min.y(), t.g_min.y(), 0.004);
  }
}

// crop.threads only splits the pass over the rows: any number gives the same detection.
TEST(Pipeline, SameDetectionWithAnyNumberOfCropThreads) {
  SceneParams s;
  s.seed = 21;
  PipelineSettings ps;
  const auto one = run(s, view(0.02, 0.01, -0.01), true, 3, ps);
  ASSERT_EQ(one.det.status, Status::Ok) << one.det.reason;
  for (int k : {2, 3, 7}) {
    ps.crop.threads = k;
    const auto r = run(s, view(0.02, 0.01, -0.01), true, 3, ps);
    SCOPED_TRACE(k);
    EXPECT_EQ(r.det.status, one.det.status);
    EXPECT_EQ(r.det.cropped_points, one.det.cropped_points);
    EXPECT_EQ(r.det.finite_points, one.det.finite_points);
    EXPECT_EQ(r.det.inliers, one.det.inliers);
    EXPECT_EQ(r.det.plane, one.det.plane);
    EXPECT_EQ(r.det.center, one.det.center);
    EXPECT_EQ(r.det.target, one.det.target);
    EXPECT_EQ(r.det.appearance.lightness, one.det.appearance.lightness);
  }
}

TEST(Pipeline, NeighbourPotDoesNotPullTheRimEstimate) {
  SceneParams s;
  s.neighbour = true;
  s.seed = 21;
  const auto r = run(s, view(0.04, 0.0, 0.0), true, 2);
  print("neighbour", r);
  const auto& t = *r.frame.truth;
  ASSERT_TRUE(r.det.status == Status::Ok || r.det.status == Status::NoSafeTarget) << r.det.reason;
  ASSERT_TRUE(r.det.improved.valid) << r.det.improved.target_reason;
  EXPECT_NEAR(r.det.improved.center.x(), t.soil_center.x(), 0.004);
  EXPECT_NEAR(r.det.improved.center.y(), t.soil_center.y(), 0.004);
}

TEST(Pipeline, PaperMethodSelectable) {
  SceneParams s;
  PipelineSettings ps;
  ps.method = "paper";
  const auto r = run(s, view(0, 0, 0), false, 0, ps);
  ASSERT_EQ(r.det.status, Status::Ok) << r.det.reason;
  EXPECT_EQ(r.det.method, "paper");
  EXPECT_EQ(r.det.center, r.det.paper.center);
  EXPECT_TRUE(r.det.improved.valid);
}

TEST(Pipeline, MeasuresTheWhiteReferencePatch) {
  SceneParams s;
  const auto with = run(s, view(0, 0, 0), true, 3);
  ASSERT_EQ(with.det.status, Status::Ok) << with.det.reason;
  EXPECT_GT(with.det.appearance.reference_lightness, 60.0);
  EXPECT_LT(with.det.appearance.reference_lightness, 100.0);
  EXPECT_GT(with.det.appearance.reference_lightness, with.det.appearance.lightness + 20.0);
  s.reference_patch = false;
  const auto without = run(s, view(0, 0, 0), true, 3);
  ASSERT_EQ(without.det.status, Status::Ok) << without.det.reason;
  EXPECT_EQ(without.det.appearance.reference_lightness, 0.0) << "no patch: nothing to report";
  EXPECT_NEAR(without.det.appearance.lightness, with.det.appearance.lightness, 1.0);
}

// A synthetic pot in the base frame (identity pose, 2 mm grid): the rim's flat top at 18 cm
// (r 100-108 mm) and, inside, whatever the caller adds.
std::vector<Eigen::Vector3f> pot_rim() {
  std::vector<Eigen::Vector3f> pts;
  for (double x = -0.11; x <= 0.11; x += 0.002) {
    for (double y = -0.11; y <= 0.11; y += 0.002) {
      const double r = std::hypot(x, y);
      if (r >= 0.100 && r <= 0.108) pts.emplace_back(x, 0.55 + y, 0.18);
    }
  }
  return pts;
}
void add_disk(std::vector<Eigen::Vector3f>& pts, double r_out, double z, double r_in = 0.0) {
  for (double x = -r_out; x <= r_out; x += 0.002) {
    for (double y = -r_out; y <= r_out; y += 0.002) {
      const double r = std::hypot(x, y);
      if (r <= r_out && r >= r_in) pts.emplace_back(x, 0.55 + y, z);
    }
  }
}

TEST(Pipeline, LeafLayerThatHidesTheSoilIsAmbiguousNotOk) {
  // Only a flat layer of leaves (r 35 mm, 6 cm under the rim) is seen inside the pot: a plane
  // is fitted and the rim is found, but the "soil disk" is a third of the rim: no safe target.
  auto pts = pot_rim();
  add_disk(pts, 0.035, 0.12);
  PotContext pot{0.0, 0.18, 0.20};
  pot.expected_center = Eigen::Vector2d(0.0, 0.55);
  const auto view = CloudView::from_points(pts, static_cast<std::uint32_t>(pts.size()), 1);
  const auto d = SoilSurfacePipeline().detect(view, Eigen::Isometry3d::Identity(), pot);
  ASSERT_EQ(d.status, Status::Ambiguous) << d.reason;
  EXPECT_STREQ(to_string(d.status), "ambiguous");
  EXPECT_NE(d.reason.find("soil disk"), std::string::npos) << d.reason;
  EXPECT_TRUE(d.improved.valid);
  EXPECT_GT(d.improved.soil_radius_m, 0.025);  // filtered points end a few mm inside the edge
  EXPECT_LT(d.improved.soil_radius_m, 0.036);
  EXPECT_FALSE(d.improved.target_safe);
  EXPECT_FALSE(d.paper.target_safe) << "neither estimator's target is given as safe";
  EXPECT_NE(d.improved.target_reason.find("ambiguous"), std::string::npos);

  // The check is what refuses it: without it the leaf layer is reported as soil.
  PipelineSettings off;
  off.rim.min_soil_radius_fraction = 0.0;
  const auto d_off = SoilSurfacePipeline(off).detect(view, Eigen::Isometry3d::Identity(), pot);
  EXPECT_EQ(d_off.status, Status::Ok) << d_off.reason;
  EXPECT_NEAR(d_off.center.z(), 0.12, 0.002);

  // With the soil visible round the leaves (2 cm under them), the soil is found and is ok.
  add_disk(pts, 0.095, 0.10, 0.04);
  const auto v2 = CloudView::from_points(pts, static_cast<std::uint32_t>(pts.size()), 1);
  const auto d2 = SoilSurfacePipeline().detect(v2, Eigen::Isometry3d::Identity(), pot);
  ASSERT_EQ(d2.status, Status::Ok) << d2.reason;
  EXPECT_NEAR(d2.center.z(), 0.10, 0.002);
  EXPECT_NEAR(d2.improved.soil_radius_m, 0.095, 0.004);
}

TEST(Pipeline, RingOfThePotWallIsAmbiguousNotSoil) {
  // A 1 cm slice of the inner wall seen all round (r 85-95 mm) and nothing inside: a level
  // "plane" whose disk reaches the wall, but it is a ring.
  auto pts = pot_rim();
  for (double z = 0.145; z <= 0.155; z += 0.002) add_disk(pts, 0.095, z, 0.085);
  PotContext pot{0.0, 0.18, 0.20};
  pot.expected_center = Eigen::Vector2d(0.0, 0.55);
  const auto view = CloudView::from_points(pts, static_cast<std::uint32_t>(pts.size()), 1);
  const auto d = SoilSurfacePipeline().detect(view, Eigen::Isometry3d::Identity(), pot);
  ASSERT_EQ(d.status, Status::Ambiguous) << d.reason;
  EXPECT_NE(d.reason.find("ring"), std::string::npos) << d.reason;
  PipelineSettings off;
  off.rim.min_inner_fraction = 0.0;
  EXPECT_EQ(SoilSurfacePipeline(off).detect(view, Eigen::Isometry3d::Identity(), pot).status,
            Status::Ok);
}

TEST(Pipeline, GreenPlaneIsLeavesNotSoil) {
  // A canopy that spans the pot (r 95 mm, 3 cm under the rim) hides all the soil: geometry
  // alone cannot tell it from soil, its colour can.
  auto pts = pot_rim();
  const std::size_t n_rim = pts.size();
  add_disk(pts, 0.095, 0.15);
  PotContext pot{0.0, 0.18, 0.20};
  pot.expected_center = Eigen::Vector2d(0.0, 0.55);
  const auto view = CloudView::from_points(pts, static_cast<std::uint32_t>(pts.size()), 1);
  auto image_of = [&](std::array<std::uint8_t, 3> inside) {
    std::vector<std::uint8_t> px;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const std::array<std::uint8_t, 3> c =
          i < n_rim ? std::array<std::uint8_t, 3>{60, 60, 66} : inside;
      px.insert(px.end(), c.begin(), c.end());
    }
    return px;
  };
  const auto leaves = image_of({45, 120, 40}), soil = image_of({110, 85, 62});
  const RgbView green{leaves.data(), leaves.size(), static_cast<std::uint32_t>(pts.size()), 1, 0};
  const RgbView brown{soil.data(), soil.size(), static_cast<std::uint32_t>(pts.size()), 1, 0};
  const SoilSurfacePipeline pipe;
  const auto d = pipe.detect(view, Eigen::Isometry3d::Identity(), pot, &green);
  ASSERT_EQ(d.status, Status::Ambiguous) << d.reason;
  EXPECT_NE(d.reason.find("green"), std::string::npos) << d.reason;
  EXPECT_FALSE(d.improved.target_safe);
  const auto d2 = pipe.detect(view, Eigen::Isometry3d::Identity(), pot, &brown);
  EXPECT_EQ(d2.status, Status::Ok) << d2.reason;
  EXPECT_NEAR(d2.center.z(), 0.15, 0.002);
  EXPECT_EQ(AppearanceExtractor().green_fraction(green, {}), 0.0);
}

TEST(Pipeline, BadInputGetsAStatusNotACrash) {
  const SoilSurfacePipeline pipe;
  const PotContext pot;
  std::vector<Eigen::Vector3f> nan(640 * 480, Eigen::Vector3f::Constant(std::nan("")));
  auto d = pipe.detect(CloudView::from_points(nan, 640, 480), Eigen::Isometry3d::Identity(), pot);
  EXPECT_EQ(d.status, Status::NoPoints);
  EXPECT_NE(d.reason.find("NaN"), std::string::npos);

  d = pipe.detect(CloudView{}, Eigen::Isometry3d::Identity(), pot);
  EXPECT_EQ(d.status, Status::BadInput);

  auto v = CloudView::from_points(nan, 640, 480);
  v.size_bytes -= 12;
  EXPECT_EQ(pipe.detect(v, Eigen::Isometry3d::Identity(), pot).status, Status::BadInput);

  Eigen::Isometry3d sheared = Eigen::Isometry3d::Identity();
  sheared.matrix()(0, 1) = 0.3;
  d = pipe.detect(CloudView::from_points(nan, 640, 480), sheared, pot);
  EXPECT_EQ(d.status, Status::BadInput);
  EXPECT_NE(d.reason.find("rigid"), std::string::npos);

  PotContext bad_pot;
  bad_pot.pot_height_m = -1.0;
  EXPECT_EQ(
      pipe.detect(CloudView::from_points(nan, 640, 480), Eigen::Isometry3d::Identity(), bad_pot)
          .status,
      Status::BadInput);

  // Points, but all on the table (outside the Eq. 1 band).
  std::vector<Eigen::Vector3f> table;
  for (int i = 0; i < 1000; ++i) table.emplace_back(0.001f * i - 0.5f, 0.5f, 0.0f);
  EXPECT_EQ(pipe.detect(CloudView::from_points(table, 1000, 1), Eigen::Isometry3d::Identity(), pot)
                .status,
            Status::NoPoints);

  // A steep slope only: tilted.
  std::vector<Eigen::Vector3f> slope;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j)
      slope.emplace_back(-0.05f + 0.002f * i, 0.5f + 0.002f * j, 0.05f + 0.001f * j);
  d = pipe.detect(CloudView::from_points(slope, 3600, 1), Eigen::Isometry3d::Identity(), pot);
  EXPECT_EQ(d.status, Status::Tilted) << to_string(d.status) << " " << d.reason;
  EXPECT_GT(d.tilt_deg, 15.0);
}

}  // namespace
}  // namespace iwm::soil_surface
