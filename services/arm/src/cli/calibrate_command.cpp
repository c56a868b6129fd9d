#include "calibrate_command.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "iwm/arm/hand_eye.hpp"

namespace iwm::arm::cli {

namespace {

nlohmann::json row_major(const Eigen::Isometry3d& T) {
  nlohmann::json a = nlohmann::json::array();
  const Eigen::Matrix4d M = T.matrix();
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) a.push_back(i == 3 ? (j == 3 ? 1.0 : 0.0) : M(i, j));
  return a;
}

/// The simulated camera's true mounting: the nominal one turned by `deg` about a seeded axis
/// and shifted by `mm` in a seeded direction.
Eigen::Isometry3d simulated_mounting(const Eigen::Isometry3d& nominal, double deg, double mm,
                                     std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
  const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  d.linear() = Eigen::AngleAxisd(deg * M_PI / 180.0, axis).toRotationMatrix();
  d.translation() = dir * mm * 1e-3;
  return nominal * d;
}

/// What the arm reports of its flange pose: the true one with the encoders' and the kinematic
/// model's error (default 0.05 mm per axis and 0.005 deg per axis; a Panda repeats to 0.1 mm).
Eigen::Isometry3d measured_flange(const Eigen::Isometry3d& T, double mm, double deg,
                                  std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Isometry3d m = T;
  const Eigen::Vector3d w = deg * M_PI / 180.0 * Eigen::Vector3d(g(rng), g(rng), g(rng));
  if (w.norm() > 0.0) m.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).matrix() * T.rotation();
  m.translation() += mm * 1e-3 * Eigen::Vector3d(g(rng), g(rng), g(rng));
  return m;
}

}  // namespace

CLI::App* add_calibrate_command(CLI::App& app, CalibrateOptions& o) {
  auto* c = app.add_subcommand(
      "calibrate-hand-eye",
      "estimate the hand-eye transform T_f^c from views of a ChArUco board on the table "
      "(7x5 squares of 30 mm, 22 mm markers, DICT_5X5_250, centred on workstation.pot_center)");
  c->add_flag("--sim", o.sim, "simulated arm, camera and board (the only backend built)");
  c->add_option("--views", o.views, "number of views (poses) to take")
      ->check(CLI::Range(1, 200))
      ->capture_default_str();
  c->add_option("--seed", o.seed, "seed of the poses, the mounting error and the image noise")
      ->capture_default_str();
  c->add_flag("--json", o.json, "print one JSON object");
  c->add_option("--write-config", o.write_config,
                "YAML config whose workstation.hand_eye_T_flange_camera gets the estimate "
                "(only when status is ok; the rest of the file is kept)");
  c->add_option("--save-images", o.save_images, "write each view's image (PNG) to this directory");
  c->add_option("--mount-error-deg", o.mount_error_deg,
                "--sim: the camera's true mounting differs from the config's by this rotation")
      ->check(CLI::Range(0.0, 20.0))
      ->capture_default_str();
  c->add_option("--mount-error-mm", o.mount_error_mm, "--sim: ... and by this translation")
      ->check(CLI::Range(0.0, 50.0))
      ->capture_default_str();
  c->add_option("--noise-sigma", o.noise_sigma, "--sim: sensor noise, grey levels (8 bit)")
      ->check(CLI::Range(0.0, 50.0))
      ->capture_default_str();
  c->add_option("--blur-px", o.blur_px, "--sim: optical blur (Gaussian sigma), px")
      ->check(CLI::Range(0.0, 5.0))
      ->capture_default_str();
  c->add_option("--robot-noise-mm", o.robot_noise_mm,
                "--sim: error of the flange position the arm reports, per axis (1 sigma)")
      ->check(CLI::Range(0.0, 5.0))
      ->capture_default_str();
  c->add_option("--robot-noise-deg", o.robot_noise_deg,
                "--sim: error of the flange orientation the arm reports, per axis (1 sigma)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  return c;
}

int run_calibrate(const CalibrateOptions& o, const common::Workstation& ws) {
  using namespace calib;
  if (!o.sim) {
    std::cerr << "error: calibrate-hand-eye needs --sim: this iwm_arm has no real arm and "
                 "camera backend (arm.backend sim only)\n";
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const BoardSpec board;
  const ColorCamera camera;
  ImageNoise noise;
  noise.noise_sigma = o.noise_sigma;
  noise.blur_sigma_px = o.blur_px;
  std::mt19937 rng(o.seed * 2654435761u + 17u);
  const Eigen::Isometry3d X_nominal = ws.T_flange_camera;
  const Eigen::Isometry3d X_true =
      simulated_mounting(X_nominal, o.mount_error_deg, o.mount_error_mm, rng);
  std::uniform_real_distribution<double> yaw(-0.3, 0.3);
  const Eigen::Isometry3d T_base_board = board_face_up(
      board, Eigen::Vector3d(ws.pot_center.x(), ws.pot_center.y(), ws.table_z), yaw(rng));
  const PandaKinematics kin;
  PoseOptions po;
  po.views = o.views;
  const auto poses = generate_poses(kin, ws, X_nominal, T_base_board, board, camera, po, o.seed);
  if (!o.json) {
    std::cerr << "calibrate-hand-eye: " << poses.size() << " of " << o.views
              << " poses reachable and in view\n";
  }
  const CharucoSim sim(board, camera, noise, T_base_board);
  std::vector<Eigen::Isometry3d> flanges;
  std::vector<BoardObservation> obs;
  nlohmann::json missed = nlohmann::json::array();
  if (!o.save_images.empty()) std::filesystem::create_directories(o.save_images);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const cv::Mat img = sim.render(poses[i].T_base_flange * X_true, rng);
    if (!o.save_images.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "view-%02zu.png", i + 1);
      cv::imwrite((std::filesystem::path(o.save_images) / name).string(), img);
    }
    std::string why;
    auto ob = detect_board(img, board, camera, why);
    if (!ob) {
      missed.push_back({{"view", i + 1}, {"reason", why}});
      continue;
    }
    flanges.push_back(
        measured_flange(poses[i].T_base_flange, o.robot_noise_mm, o.robot_noise_deg, rng));
    obs.push_back(std::move(*ob));
    if (!o.json) std::cerr << "  view " << (i + 1) << ": " << obs.back().ids.size() << " corners\n";
  }
  // The solver's prior on the reported flange poses: the robot's stated accuracy (here the
  // simulated arm's).
  const HandEyeResult r = calibrate_hand_eye(flanges, obs, board, camera,
                                             RobotAccuracy{o.robot_noise_mm, o.robot_noise_deg});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  nlohmann::json j;
  j["status"] = r.status;
  if (!r.reason.empty()) j["reason"] = r.reason;
  j["method"] = r.method;
  j["refined"] = r.status == "ok";
  j["views_requested"] = o.views;
  j["views_posed"] = poses.size();
  j["views_used"] = r.views_used;
  j["views_missed"] = missed;
  j["pose_conditioning"] = r.pose_conditioning;
  if (r.status == "ok") {
    j["rotation_error_deg"] = rotation_angle_deg(r.T_flange_camera.rotation(), X_true.rotation());
    j["translation_error_m"] = (r.T_flange_camera.translation() - X_true.translation()).norm();
    j["reprojection_rms_px"] = r.reprojection_rms_px;
    j["rotation_sigma_deg"] = r.rotation_sigma_deg;
    j["translation_sigma_m"] = r.translation_sigma_m;
    j["corners_used"] = r.corners_used;
    j["corners_dropped"] = r.corners_dropped;
    j["transform"] = row_major(r.T_flange_camera);
  }
  j["truth_transform"] = row_major(X_true);
  j["nominal_transform"] = row_major(X_nominal);
  j["methods"] = nlohmann::json::array();
  for (const auto& m : r.methods) {
    nlohmann::json mj{{"name", m.name},
                      {"valid", m.valid},
                      {"rotation_residual_deg", m.rotation_residual_deg},
                      {"translation_residual_m", m.translation_residual_m},
                      {"rotation_error_deg", rotation_angle_deg(m.T_flange_camera.rotation(),
                                                                X_true.rotation())},
                      {"translation_error_m",
                       (m.T_flange_camera.translation() - X_true.translation()).norm()}};
    if (!m.note.empty()) mj["note"] = m.note;
    j["methods"].push_back(mj);
  }
  j["seconds"] = seconds;
  j["seed"] = o.seed;

  if (r.status == "ok" && !o.write_config.empty()) {
    try {
      write_hand_eye_to_config(o.write_config, r.T_flange_camera);
      j["written_to"] = o.write_config;
    } catch (const std::exception& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 2;
    }
  }
  if (o.json) {
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "status " << r.status;
    if (!r.reason.empty()) std::cout << " (" << r.reason << ")";
    std::cout << "\n";
    if (r.status == "ok") {
      std::cout << std::fixed << std::setprecision(4) << "method " << r.method
                << " + reprojection refinement, " << r.views_used << " views, "
                << r.corners_used << " corners, reprojection RMS " << r.reprojection_rms_px
                << " px\nerror against the simulated mounting: rotation "
                << j["rotation_error_deg"].get<double>() << " deg, translation "
                << 1e3 * j["translation_error_m"].get<double>() << " mm (1-sigma "
                << r.rotation_sigma_deg << " deg, " << 1e3 * r.translation_sigma_m << " mm)\n"
                << "T_f^c =\n"
                << r.T_flange_camera.matrix() << "\n";
      if (!o.write_config.empty()) std::cout << "written to " << o.write_config << "\n";
    }
  }
  return r.status == "ok" ? 0 : 1;
}

}  // namespace iwm::arm::cli
