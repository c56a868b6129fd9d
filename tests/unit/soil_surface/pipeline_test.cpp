#include "iwm/soil_surface/pipeline.hpp"

#include <gtest/gtest.h>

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
