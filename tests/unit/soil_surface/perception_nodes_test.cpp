// The camera and soil-surface nodes over real Fast DDS on loopback (domain 162): a capture
// request from the arm's pose ends in a SoilSurface near the truth; a malformed cloud ends in
// bad_input.
#include <gtest/gtest.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "adapter/camera_node.hpp"
#include "adapter/soil_surface_node.hpp"
#include "iwm/camera/sim_renderer.hpp"
#include "iwm/dds/convert.hpp"
#include "iwm/dds/endpoint.hpp"
#include "iwm/dds/participant.hpp"

namespace iwm {
namespace {

using namespace std::chrono_literals;
constexpr int kDomain = 162;

std::optional<msg::SoilSurface> wait_for(dds::Reader<msg::SoilSurface>& r, const std::string& id,
                                         std::chrono::seconds timeout = 20s) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    auto s = r.take_one(200ms);
    if (s && s->request_id() == id) return s;
  }
  return std::nullopt;
}

/// Container c1 as the simulated world publishes it: soil 13 cm above the table in a 20 cm pot.
msg::SimTruth c1_truth() {
  msg::SimTruth t;
  t.container_id("c1");
  t.vwc(0.25);
  t.field_capacity(0.30);
  t.wilting_point(0.10);
  t.soil_surface_height_m(0.13);
  t.pot_height_m(0.18);
  t.pot_top_diameter_m(0.20);
  t.pot_bottom_diameter_m(0.15);
  t.seed(9);
  return t;
}

TEST(PerceptionNodes, CaptureToSoilSurfaceAndBadInput) {
  dds::ParticipantOptions po;
  po.domain = kDomain;
  po.name = "perception_nodes_test";
  dds::Participant p(po);

  common::Workstation ws;  // T_f^c identity: the flange pose is the camera pose
  camera::CameraConfig cc;
  cc.arm_state_timeout_s = 5.0;
  cc.scene.table_z = ws.table_z;
  cc.scene.pot_center = ws.pot_center;
  camera::CameraNode cam(p, cc, ws,
                         std::make_unique<camera::SimBackend>(cc.intrinsics, cc.noise, cc.scene),
                         std::make_unique<camera::SimSceneFeed>(p, cc.scene));
  soil_surface::NodeOptions so;
  so.workstation = ws;
  soil_surface::SoilSurfaceNode soil(p, so);

  po.name = "perception_nodes_test_peer";
  dds::Participant peer(po);
  dds::Writer<msg::ArmState> arm(peer, dds::topics::kArmState);
  dds::Writer<msg::SimTruth> truth(peer, dds::topics::kSimTruth);
  dds::Writer<msg::CaptureRequest> requests(peer, dds::topics::kCaptureRequest);
  dds::Writer<msg::PointCloud> clouds(peer, dds::topics::kPointCloud);
  dds::Reader<msg::SoilSurface> surfaces(peer, dds::topics::kSoilSurface);
  dds::Reader<msg::CameraInfo> info(peer, dds::topics::kCameraInfo);
  // Every endpoint of the peer matched before anything is written (volatile topics drop
  // samples written before the match).
  ASSERT_TRUE(requests.wait_for_matched(2, 10s));
  ASSERT_TRUE(surfaces.wait_for_matched(1, 10s));
  ASSERT_TRUE(arm.wait_for_matched(1, 10s));
  ASSERT_TRUE(truth.wait_for_matched(1, 10s));
  ASSERT_TRUE(clouds.wait_for_matched(1, 10s));
  ASSERT_TRUE(info.wait_for_matched(1, 10s));
  auto ci = info.take_one(5s);  // transient local
  ASSERT_TRUE(ci);
  EXPECT_EQ(ci->width(), 640u);
  EXPECT_DOUBLE_EQ(ci->fx(), 384.0);

  ASSERT_TRUE(truth.write(c1_truth()));
  msg::ArmState a;
  a.arm_id("panda");
  a.T_base_flange(dds::to_msg(common::look_at(ws.observe_camera_position, ws.observe_look_at)));
  std::this_thread::sleep_for(300ms);
  ASSERT_TRUE(arm.write(a));
  std::this_thread::sleep_for(300ms);

  msg::CaptureRequest q;
  q.request_id("cap-1");
  q.container_id("c1");
  q.frames(1);
  q.pot_height_m(0.18);
  q.pot_top_diameter_m(0.20);
  ASSERT_TRUE(requests.write(q));
  auto s = wait_for(surfaces, "cap-1");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->container_id(), "c1");
  EXPECT_EQ(s->status(), "ok") << s->reason();
  EXPECT_NEAR(s->center().x(), ws.pot_center.x(), 0.004);
  EXPECT_NEAR(s->center().y(), ws.pot_center.y(), 0.004);
  EXPECT_NEAR(s->center().z(), ws.table_z + 0.13, 0.003);
  EXPECT_GT(s->inliers(), 100u);
  EXPECT_GT(s->soil_pixels(), 1000u);
  EXPECT_GT(s->soil_lightness(), 10.0);
  EXPECT_FALSE(s->timings().empty());
  EXPECT_GT(s->reference_lightness(), 60.0) << "the white label on the pot wall";
  EXPECT_GT(s->reference_lightness(), s->soil_lightness() + 20.0);

  // The same request id again: the previous result is republished, nothing is captured or
  // detected a second time.
  const auto frames_before = cam.frames_published();
  const auto detections_before = soil.published();
  ASSERT_TRUE(requests.write(q));
  auto again = wait_for(surfaces, "cap-1", 10s);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->header().seq(), s->header().seq());
  EXPECT_EQ(again->center().x(), s->center().x());
  EXPECT_EQ(cam.frames_published(), frames_before);
  EXPECT_EQ(soil.published(), detections_before);

  // A malformed cloud for a known request: data shorter than width*height*point_step.
  msg::CaptureRequest q2 = q;
  q2.request_id("cap-2");
  ASSERT_TRUE(requests.write(q2));
  auto first = wait_for(surfaces, "cap-2");  // the camera answers cap-2 as well
  ASSERT_TRUE(first);
  // Both nodes work through their queues in order and count before they write: a second
  // capture or detection of cap-1 would be counted by now.
  EXPECT_EQ(cam.frames_published(), frames_before + 1);
  EXPECT_EQ(soil.published(), detections_before + 1);
  msg::CaptureRequest q3 = q;
  q3.request_id("cap-bad");
  q3.container_id("");  // the camera refuses it; only our malformed cloud answers
  ASSERT_TRUE(requests.write(q3));
  msg::PointCloud bad;
  bad.request_id("cap-bad");
  bad.container_id("c1");
  bad.width(640);
  bad.height(480);
  bad.point_step(16);
  bad.row_step(16 * 640);
  msg::PointField fx, fy, fz;
  fx.name("x");
  fx.offset(0);
  fx.datatype(msg::POINT_FIELD_FLOAT32);
  fx.count(1);
  fy = fx;
  fy.name("y");
  fy.offset(4);
  fz = fx;
  fz.name("z");
  fz.offset(8);
  bad.fields({fx, fy, fz});
  bad.data(std::vector<std::uint8_t>(1000, 0));
  bad.T_base_camera(dds::to_msg(Eigen::Isometry3d::Identity()));
  ASSERT_TRUE(clouds.write(bad));
  auto b = wait_for(surfaces, "cap-bad");
  ASSERT_TRUE(b);
  EXPECT_EQ(b->status(), "bad_input");
  EXPECT_NE(b->reason().find("data size"), std::string::npos) << b->reason();
}

// A multi-view capture (issue 13, domain 221): the camera has "the arm" (this test's peer)
// take the three views, the observation pose last, and captures one frame at each; the
// soil-surface service answers them with one SoilSurface, a Canopy and an OccupancyMap (the
// OctoMap a tool reads back) and writes the container's .bt.
TEST(PerceptionNodes, MultiViewCaptureAnswersTheViewsWithOneSurfaceCanopyAndMap) {
  dds::ParticipantOptions po;
  po.domain = 221;
  po.name = "perception_multiview_test";
  dds::Participant p(po);
  common::Workstation ws;  // T_f^c identity: the flange pose is the camera pose
  camera::CameraConfig cc;
  cc.arm_state_timeout_s = 5.0;
  cc.view_timeout_s = 10.0;
  cc.scene.table_z = ws.table_z;
  cc.scene.pot_center = ws.pot_center;
  camera::CameraNode cam(p, cc, ws,
                         std::make_unique<camera::SimBackend>(cc.intrinsics, cc.noise, cc.scene),
                         std::make_unique<camera::SimSceneFeed>(p, cc.scene));
  const auto maps = std::filesystem::temp_directory_path() /
                    ("iwm-multiview-maps-" + std::to_string(::getpid()));
  std::filesystem::remove_all(maps);
  soil_surface::NodeOptions so;
  so.workstation = ws;
  so.maps_dir = maps.string();
  soil_surface::SoilSurfaceNode soil(p, so);

  po.name = "perception_multiview_peer";
  dds::Participant peer(po);
  dds::Writer<msg::ArmState> arm(peer, dds::topics::kArmState);
  dds::Writer<msg::ViewResult> view_results(peer, dds::topics::kViewResult);
  dds::Writer<msg::SimTruth> truth(peer, dds::topics::kSimTruth);
  dds::Writer<msg::CaptureRequest> requests(peer, dds::topics::kCaptureRequest);
  dds::Reader<msg::SoilSurface> surfaces(peer, dds::topics::kSoilSurface);
  dds::Reader<msg::Canopy> canopies(peer, dds::topics::kCanopy);
  dds::Reader<msg::OccupancyMap> omaps(peer, dds::topics::kOccupancyMap);
  std::mutex m;
  std::condition_variable cv;
  std::deque<msg::ViewRequest> asked;
  std::vector<std::uint32_t> cloud_views;
  dds::Reader<msg::PointCloud> clouds(peer, dds::topics::kPointCloud, [&](const msg::PointCloud& c) {
    std::lock_guard<std::mutex> l(m);
    cloud_views.push_back(c.view_index());
  });
  dds::Reader<msg::ViewRequest> view_requests(peer, dds::topics::kViewRequest,
                                              [&](const msg::ViewRequest& r) {
                                                std::lock_guard<std::mutex> l(m);
                                                asked.push_back(r);
                                                cv.notify_all();
                                              });
  ASSERT_TRUE(requests.wait_for_matched(2, 10s));
  ASSERT_TRUE(arm.wait_for_matched(1, 10s));
  ASSERT_TRUE(view_results.wait_for_matched(1, 10s));
  ASSERT_TRUE(view_requests.wait_for_matched(1, 10s));
  ASSERT_TRUE(truth.wait_for_matched(1, 10s));
  ASSERT_TRUE(surfaces.wait_for_matched(1, 10s));
  ASSERT_TRUE(canopies.wait_for_matched(1, 10s));
  ASSERT_TRUE(omaps.wait_for_matched(1, 10s));

  ASSERT_TRUE(truth.write(c1_truth()));
  // The arm's views as its planner gives them with the shipped workstation.
  const std::vector<Eigen::Isometry3d> poses = {
      common::look_at(ws.observe_camera_position, ws.observe_look_at),
      common::look_at(Eigen::Vector3d(-0.344, 0.55, 0.611), ws.observe_look_at),
      common::look_at(Eigen::Vector3d(0.344, 0.55, 0.611), ws.observe_look_at)};
  auto state_at = [&](const Eigen::Isometry3d& T, const std::string& mode, const std::string& id) {
    msg::ArmState a;
    a.arm_id("panda");
    a.T_base_flange(dds::to_msg(T));
    a.mode(mode);
    a.active_request_id(id);
    return a;
  };
  ASSERT_TRUE(arm.write(state_at(poses[0], "idle", "")));
  std::atomic<bool> done{false};
  std::vector<std::uint32_t> order;
  std::thread the_arm([&] {
    while (!done) {
      std::unique_lock<std::mutex> l(m);
      if (!cv.wait_for(l, 100ms, [&] { return !asked.empty(); })) continue;
      const msg::ViewRequest r = asked.front();
      asked.pop_front();
      l.unlock();
      if (!order.empty() && order.back() == r.view_index()) continue;  // a re-sent request
      order.push_back(r.view_index());
      const auto& T = poses.at(r.view_index());
      for (int i = 0; i < 5; ++i) {  // best effort: a few times
        arm.write(state_at(T, "viewing", r.request_id()));
        std::this_thread::sleep_for(20ms);
      }
      msg::ViewResult v;
      v.request_id(r.request_id());
      v.container_id(r.container_id());
      v.status("ok");
      v.view_index(r.view_index());
      v.views(r.views());
      v.T_base_flange(dds::to_msg(T));
      view_results.write(v);
    }
  });
  std::this_thread::sleep_for(300ms);
  msg::CaptureRequest q;
  q.request_id("mv-1");
  q.container_id("c1");
  q.frames(1);
  q.pot_height_m(0.18);
  q.pot_top_diameter_m(0.20);
  q.views(3);
  ASSERT_TRUE(requests.write(q));
  auto s = wait_for(surfaces, "mv-1", 40s);
  done = true;
  the_arm.join();
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->status() == "ok" || s->status() == "no_clear_path") << s->status() << " " << s->reason();
  EXPECT_NEAR(s->center().x(), ws.pot_center.x(), 0.004);
  EXPECT_NEAR(s->center().y(), ws.pot_center.y(), 0.004);
  EXPECT_NEAR(s->center().z(), ws.table_z + 0.13, 0.003);
  EXPECT_GT(s->soil_pixels(), 1000u) << "the appearance of the observation view";
  // The views in the camera's order: the others first, the observation pose last.
  EXPECT_EQ(order, (std::vector<std::uint32_t>{1, 2, 0}));
  {
    std::lock_guard<std::mutex> l(m);
    EXPECT_EQ(cloud_views, (std::vector<std::uint32_t>{1, 2, 0}));
  }
  auto c = canopies.take_one(10s);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->container_id(), "c1");
  EXPECT_EQ(c->request_id(), "mv-1");
  EXPECT_EQ(c->views(), 3u);
  EXPECT_GT(c->soil_seen_frac(), 0.9);
  ASSERT_EQ(c->view_soil_seen_frac().size(), 3u);
  for (const double f : c->view_soil_seen_frac()) EXPECT_LT(f, c->soil_seen_frac() + 1e-9);
  EXPECT_GT(c->height_m(), 0.1);
  EXPECT_GT(c->cover_frac(), 0.05);
  EXPECT_TRUE(c->path_status() == "clear" || c->path_status() == "no_clear_path");
  EXPECT_EQ(c->path_status() == "clear", s->status() == "ok");
  auto om = omaps.take_one(10s);
  ASSERT_TRUE(om);
  EXPECT_TRUE(om->binary());
  EXPECT_EQ(om->id(), "OcTree");
  EXPECT_DOUBLE_EQ(om->resolution(), 0.005);
  EXPECT_EQ(om->header().frame_id(), "base");
  EXPECT_GT(om->data().size(), 1000u);
  EXPECT_TRUE(std::filesystem::exists(maps / "c1.bt"));
  std::filesystem::remove_all(maps);
}

}  // namespace
}  // namespace iwm
