// Hand-eye calibration: AX = XB on exact motions, the degenerate pose sets it refuses, the
// simulated ChArUco board read back, the whole estimate against the simulated mounting, and the
// estimate written into a config file.
#include "iwm/arm/hand_eye.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

namespace iwm::arm::calib {
namespace {

Eigen::Isometry3d pose(const Eigen::Vector3d& axis, double deg, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

Eigen::Isometry3d true_mounting() {
  return pose({0.2, -0.3, 1.0}, 93.0, {0.048, 0.004, 0.041});
}

TEST(HandEye, EveryMethodSolvesExactMotions) {
  const Eigen::Isometry3d X = true_mounting();
  const Eigen::Isometry3d Y = pose({0, 0, 1}, 20.0, {0.1, 0.5, 0.0});  // board in the base
  std::vector<Eigen::Isometry3d> F, C;
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < 10; ++i) {
    const Eigen::Isometry3d Fi =
        pose({g(rng), g(rng), g(rng)}, 20.0 + 15.0 * std::abs(g(rng)),
             {0.1 * g(rng), 0.4 + 0.1 * g(rng), 0.4 + 0.05 * g(rng)});
    F.push_back(Fi);
    C.push_back((Fi * X).inverse() * Y);  // T_camera_board
  }
  EXPECT_EQ(degenerate_reason(F), "");
  const auto methods = solve_ax_xb(F, C);
  ASSERT_EQ(methods.size(), 5u);
  for (const auto& m : methods) {
    ASSERT_TRUE(m.valid) << m.name << ": " << m.note;
    EXPECT_LT(rotation_angle_deg(m.T_flange_camera.rotation(), X.rotation()), 1e-4) << m.name;
    EXPECT_LT((m.T_flange_camera.translation() - X.translation()).norm(), 1e-6) << m.name;
    EXPECT_LT(m.rotation_residual_deg, 1e-4) << m.name;
  }
}

// Debian's OpenCV 4.6: with large motions between views Tsai and Daniilidis come out tens of
// degrees off (measured 39 and 18 deg here) while still rigid. Their AX = XB residuals give
// them away; the others are right to 0.01 deg.
TEST(HandEye, MethodsGoneWrongOnLargeMotionsAreMarked) {
  const Eigen::Isometry3d X = true_mounting();
  const Eigen::Isometry3d Y = pose({0, 0, 1}, 20.0, {0.1, 0.5, 0.0});
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::Isometry3d> F, C;
  for (int i = 0; i < 10; ++i) {
    const Eigen::Isometry3d Fi =
        pose({g(rng), g(rng), g(rng)}, 60.0 * std::abs(g(rng)), {0.1 * g(rng), 0.4, 0.4});
    F.push_back(Fi);
    // the board's pose as PnP gives it: 0.01 deg and 0.1 mm of noise
    C.push_back(pose({g(rng), g(rng), g(rng)}, 0.01, 1e-4 * Eigen::Vector3d(g(rng), g(rng), g(rng))) *
                (Fi * X).inverse() * Y);
  }
  int wrong = 0, right = 0;
  for (const auto& m : solve_ax_xb(F, C)) {
    const double err = rotation_angle_deg(m.T_flange_camera.rotation(), X.rotation());
    if (m.valid) {
      ++right;
      EXPECT_LT(err, 0.05) << m.name;
    } else {
      ++wrong;
      EXPECT_NE(m.note.find("inconsistent"), std::string::npos) << m.name << " " << m.note;
      EXPECT_GT(err, 1.0) << m.name;
    }
  }
  EXPECT_GE(wrong, 1);  // the fault is there (a fixed OpenCV would make this 0: then drop it)
  EXPECT_GE(right, 3);
}

TEST(HandEye, RefusesDegeneratePoseSets) {
  EXPECT_NE(degenerate_reason({}).find("at least 3"), std::string::npos);
  std::vector<Eigen::Isometry3d> small, one_axis;
  for (int i = 0; i < 6; ++i) {
    small.push_back(pose({1, 2, 3}, 1.0 * i, {0.01 * i, 0.5, 0.4}));
    one_axis.push_back(pose({0, 0, 1}, 25.0 * i, {0.05 * i, 0.5, 0.4}));
  }
  EXPECT_NE(degenerate_reason(small).find("at most 5.0 deg"), std::string::npos)
      << degenerate_reason(small);
  EXPECT_NEAR(pose_conditioning(one_axis), 0.0, 1e-9);
  EXPECT_NE(degenerate_reason(one_axis).find("nearly one axis"), std::string::npos)
      << degenerate_reason(one_axis);
  // The refusal comes before anything is solved.
  const HandEyeResult r =
      calibrate_hand_eye(one_axis, std::vector<BoardObservation>(one_axis.size()), BoardSpec{},
                         ColorCamera{});
  EXPECT_EQ(r.status, "degenerate");
  EXPECT_TRUE(r.methods.empty());
}

TEST(HandEye, SimulatedBoardIsReadBackWhereItLies) {
  const BoardSpec board;
  const ColorCamera cam;
  const Eigen::Isometry3d T_base_board = board_face_up(board, {0.0, 0.55, 0.0}, 0.2);
  // The board's printed face looks up: its frame's z, or the opposite, is the base z.
  EXPECT_NEAR(std::abs(T_base_board.rotation()(2, 2)), 1.0, 1e-12);
  const CharucoSim sim(board, cam, ImageNoise{}, T_base_board);
  const Eigen::Vector3d centre(0.0, 0.55, 0.0);
  const Eigen::Isometry3d T_base_camera =
      common::look_at(centre + Eigen::Vector3d(0.08, -0.1, 0.33), centre);
  std::mt19937 rng(1);
  const cv::Mat img = sim.render(T_base_camera, rng);
  ASSERT_EQ(img.cols, cam.width);
  ASSERT_EQ(img.rows, cam.height);
  std::string why;
  const auto obs = detect_board(img, board, cam, why);
  ASSERT_TRUE(obs) << why;
  EXPECT_EQ(obs->ids.size(), static_cast<std::size_t>((board.squares_x - 1) * (board.squares_y - 1)));
  const Eigen::Isometry3d T_true = T_base_camera.inverse() * T_base_board;
  EXPECT_LT((obs->T_camera_board.translation() - T_true.translation()).norm(), 0.5e-3);
  EXPECT_LT(rotation_angle_deg(obs->T_camera_board.rotation(), T_true.rotation()), 0.2);
  // A table without the board: nothing is invented.
  const CharucoSim away(board, cam, ImageNoise{},
                        board_face_up(board, {0.0, 3.0, 0.0}, 0.0));
  EXPECT_FALSE(detect_board(away.render(T_base_camera, rng), board, cam, why));
  EXPECT_FALSE(detect_board(cv::Mat(), board, cam, why));
}

TEST(HandEye, WholeEstimateAgainstTheSimulatedMounting) {
  const common::Workstation ws;
  const BoardSpec board;
  const ColorCamera cam;
  const Eigen::Isometry3d X_true =
      ws.T_flange_camera * pose({1, -2, 0.5}, 1.5, {0.003, -0.002, 0.004});
  const Eigen::Isometry3d T_base_board =
      board_face_up(board, {ws.pot_center.x(), ws.pot_center.y(), ws.table_z}, -0.1);
  const PandaKinematics kin;
  PoseOptions po;
  po.views = 12;
  const auto poses = generate_poses(kin, ws, ws.T_flange_camera, T_base_board, board, cam, po, 5);
  ASSERT_EQ(poses.size(), 12u);
  for (const auto& p : poses) {
    EXPECT_TRUE(kin.forward(p.q).isApprox(p.T_base_flange, 1e-9));
    EXPECT_GT(p.T_base_flange.translation().z(), ws.table_z + po.min_clearance_m);
  }
  const CharucoSim sim(board, cam, ImageNoise{}, T_base_board);
  std::mt19937 rng(5);
  std::vector<Eigen::Isometry3d> F;
  std::vector<BoardObservation> obs;
  for (const auto& p : poses) {
    std::string why;
    auto o = detect_board(sim.render(p.T_base_flange * X_true, rng), board, cam, why);
    ASSERT_TRUE(o) << why;
    F.push_back(p.T_base_flange);
    obs.push_back(*o);
  }
  const HandEyeResult r = calibrate_hand_eye(F, obs, board, cam, RobotAccuracy{0.01, 0.001});
  ASSERT_EQ(r.status, "ok") << r.reason;
  EXPECT_EQ(r.views_used, 12);
  EXPECT_LT(rotation_angle_deg(r.T_flange_camera.rotation(), X_true.rotation()), 0.05);
  EXPECT_LT((r.T_flange_camera.translation() - X_true.translation()).norm(), 0.5e-3);
  EXPECT_LT(r.reprojection_rms_px, 0.3);
  EXPECT_GT(r.rotation_sigma_deg, 0.0);
  EXPECT_LT(r.rotation_sigma_deg, 0.1);
  // The nominal mounting (the config's) is 1.5 deg and 5 mm away: the estimate moved from it.
  EXPECT_GT(rotation_angle_deg(ws.T_flange_camera.rotation(), X_true.rotation()), 1.4);
}

TEST(HandEye, WritesTheEstimateIntoTheConfigKeepingTheRest) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("iwm-hand-eye-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "iwm.yaml").string();
  std::filesystem::copy_file(IWM_WORKSTATION_SECTION, path,
                             std::filesystem::copy_options::overwrite_existing);
  const Eigen::Isometry3d X = true_mounting();
  write_hand_eye_to_config(path, X);
  EXPECT_TRUE(common::load_workstation(path).T_flange_camera.isApprox(X, 1e-7));
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("# Hand-eye calibration T_f^c"), std::string::npos);  // comments kept
  EXPECT_NE(ss.str().find("observe_look_at_m"), std::string::npos);
  std::ofstream(dir / "other.yaml") << "probe:\n  backend: sim\n";
  EXPECT_THROW(write_hand_eye_to_config((dir / "other.yaml").string(), X), std::runtime_error);
  EXPECT_THROW(write_hand_eye_to_config((dir / "missing.yaml").string(), X), std::runtime_error);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace iwm::arm::calib
