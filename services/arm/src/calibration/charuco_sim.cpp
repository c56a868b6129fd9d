// The ChArUco board: its simulated image, its detection, and the calibration poses around it.
#include <algorithm>
#include <cmath>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "iwm/arm/hand_eye.hpp"
#include "iwm/arm/pose.hpp"

namespace iwm::arm::calib {

namespace {

cv::Ptr<cv::aruco::CharucoBoard> make_board(const BoardSpec& b) {
  return cv::aruco::CharucoBoard::create(b.squares_x, b.squares_y, static_cast<float>(b.square_m),
                                         static_cast<float>(b.marker_m),
                                         cv::aruco::getPredefinedDictionary(b.dictionary));
}

constexpr double kTexturePxPerM = 8000.0;  // 8 px/mm
constexpr int kTableGrey = 105;

/// Homography of the board plane (x, y, 1), metres, into the image of a camera at
/// T_camera_board.
cv::Matx33d image_from_board(const ColorCamera& cam, const Eigen::Isometry3d& T_camera_board) {
  const Eigen::Matrix3d R = T_camera_board.rotation();
  const Eigen::Vector3d t = T_camera_board.translation();
  const cv::Matx33d Rt(R(0, 0), R(0, 1), t.x(), R(1, 0), R(1, 1), t.y(), R(2, 0), R(2, 1), t.z());
  return cam.K() * Rt;
}

Eigen::Vector2d project(const ColorCamera& cam, const Eigen::Vector3d& p_camera) {
  return {cam.fx * p_camera.x() / p_camera.z() + cam.cx,
          cam.fy * p_camera.y() / p_camera.z() + cam.cy};
}

}  // namespace

Eigen::Vector3d board_corner(const BoardSpec& board, int id) {
  static thread_local BoardSpec cached_spec{};
  static thread_local cv::Ptr<cv::aruco::CharucoBoard> cached;
  if (!cached || cached_spec.squares_x != board.squares_x ||
      cached_spec.squares_y != board.squares_y || cached_spec.square_m != board.square_m ||
      cached_spec.marker_m != board.marker_m || cached_spec.dictionary != board.dictionary) {
    cached = make_board(board);
    cached_spec = board;
  }
  const auto& c = cached->chessboardCorners.at(static_cast<std::size_t>(id));
  return {c.x, c.y, c.z};
}

namespace {

/// The printed board (with a white margin of half a square) and where the board's own
/// coordinates lie on it: found by detecting the print itself (OpenCV's drawing convention is
/// not part of its API), fitted as a homography board metres -> texture pixels.
void print_board(const BoardSpec& board, cv::Mat& texture, cv::Matx33d& tex_from_board) {
  const auto b = make_board(board);
  const int margin = static_cast<int>(std::lround(board.square_m * kTexturePxPerM * 0.5));
  const cv::Size size(
      static_cast<int>(std::lround(board.squares_x * board.square_m * kTexturePxPerM)) + 2 * margin,
      static_cast<int>(std::lround(board.squares_y * board.square_m * kTexturePxPerM)) + 2 * margin);
  b->draw(size, texture, margin, 1);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(texture, b->dictionary, marker_corners, marker_ids);
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  if (marker_ids.empty() ||
      cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, texture, b, corners, ids) <
          4) {
    throw std::runtime_error("the printed ChArUco board cannot be read back");
  }
  std::vector<cv::Point2f> board_xy;
  for (const int id : ids) {
    const auto& c = b->chessboardCorners.at(static_cast<std::size_t>(id));
    board_xy.emplace_back(c.x, c.y);
  }
  const cv::Mat H = cv::findHomography(board_xy, corners, 0);
  if (H.empty()) throw std::runtime_error("no homography of the printed board");
  tex_from_board = cv::Matx33d(H);
}

}  // namespace

Eigen::Isometry3d board_face_up(const BoardSpec& board, const Eigen::Vector3d& centre,
                                double yaw_rad) {
  cv::Mat texture;
  cv::Matx33d H;
  print_board(board, texture, H);
  // Texture pixels: u right, v down. In (u, -v) the print's normal points at the viewer; the
  // board's z = x cross y is that normal when its (x, y) keep their handedness there.
  const double det_uv = (H(0, 0) * H(1, 1) - H(0, 1) * H(1, 0)) / (H(2, 2) * H(2, 2));
  Eigen::Matrix3d R = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (-det_uv < 0.0) R = R * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() =
      centre - R * Eigen::Vector3d(board.squares_x * board.square_m / 2.0,
                                   board.squares_y * board.square_m / 2.0, 0.0);
  return T;
}

CharucoSim::CharucoSim(const BoardSpec& board, const ColorCamera& camera,
                       const ImageNoise& noise, const Eigen::Isometry3d& T_base_board)
    : camera_(camera), noise_(noise), T_base_board_(T_base_board) {
  print_board(board, texture_, tex_from_board_);
}

cv::Mat CharucoSim::render(const Eigen::Isometry3d& T_base_camera, std::mt19937& rng) const {
  const Eigen::Isometry3d T_camera_board = T_base_camera.inverse() * T_base_board_;
  // 2x supersampled: a pixel p of the final image is 2p + 0.5 in the big one (INTER_AREA).
  const cv::Matx33d S(2, 0, 0.5, 0, 2, 0.5, 0, 0, 1);
  const cv::Matx33d M = S * image_from_board(camera_, T_camera_board) * tex_from_board_.inv();
  cv::Mat big;
  cv::warpPerspective(texture_, big, M, cv::Size(2 * camera_.width, 2 * camera_.height),
                      cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(kTableGrey));
  cv::Mat img;
  cv::resize(big, img, cv::Size(camera_.width, camera_.height), 0, 0, cv::INTER_AREA);
  cv::Mat f;
  img.convertTo(f, CV_32F);
  if (noise_.blur_sigma_px > 0.0) cv::GaussianBlur(f, f, cv::Size(0, 0), noise_.blur_sigma_px);
  std::uniform_real_distribution<double> gain(noise_.gain_min, noise_.gain_max);
  f *= gain(rng);
  if (noise_.noise_sigma > 0.0) {
    cv::Mat n(f.size(), CV_32F);
    std::normal_distribution<float> g(0.0f, static_cast<float>(noise_.noise_sigma));
    for (int r = 0; r < n.rows; ++r) {
      auto* row = n.ptr<float>(r);
      for (int c = 0; c < n.cols; ++c) row[c] = g(rng);
    }
    f += n;
  }
  cv::Mat out;
  f.convertTo(out, CV_8U);  // saturating
  return out;
}

std::optional<BoardObservation> detect_board(const cv::Mat& gray, const BoardSpec& board,
                                             const ColorCamera& camera, std::string& why,
                                             int min_corners) {
  if (gray.empty() || gray.type() != CV_8UC1) {
    why = "not an 8-bit grey image";
    return std::nullopt;
  }
  const auto b = make_board(board);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(gray, b->dictionary, marker_corners, marker_ids);
  if (marker_ids.size() < 2) {
    why = std::to_string(marker_ids.size()) + " markers found";
    return std::nullopt;
  }
  const cv::Mat K(camera.K());
  const cv::Mat dist = cv::Mat::zeros(1, 5, CV_64F);
  BoardObservation obs;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, gray, b, obs.corners, obs.ids,
                                       K, dist);
  // OpenCV 4.6 refines the interpolated corners only to 0.1 px (cornerRefinementMinAccuracy):
  // refined again here to 1e-4 px in an 11 x 11 window (a square spans more than 40 px at the
  // calibration distances).
  if (!obs.corners.empty()) {
    cv::cornerSubPix(gray, obs.corners, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-4));
  }
  if (static_cast<int>(obs.ids.size()) < min_corners) {
    why = std::to_string(obs.ids.size()) + " ChArUco corners found (need " +
          std::to_string(min_corners) + ")";
    return std::nullopt;
  }
  cv::Vec3d rvec, tvec;
  if (!cv::aruco::estimatePoseCharucoBoard(obs.corners, obs.ids, b, K, dist, rvec, tvec)) {
    why = "no board pose from the corners";
    return std::nullopt;
  }
  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Re(i, j) = R(i, j);
  obs.T_camera_board.linear() = Re;
  obs.T_camera_board.translation() = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  return obs;
}

std::vector<CalibrationPose> generate_poses(const PandaKinematics& kin,
                                            const common::Workstation& ws,
                                            const Eigen::Isometry3d& T_flange_camera_nominal,
                                            const Eigen::Isometry3d& T_base_board,
                                            const BoardSpec& board, const ColorCamera& camera,
                                            const PoseOptions& o, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double deg = M_PI / 180.0;
  const Eigen::Vector3d centre =
      T_base_board * Eigen::Vector3d(board.squares_x * board.square_m / 2.0,
                                     board.squares_y * board.square_m / 2.0, 0.0);
  const std::array<Eigen::Vector3d, 4> outline = {
      Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(board.squares_x * board.square_m, 0, 0),
      Eigen::Vector3d(board.squares_x * board.square_m, board.squares_y * board.square_m, 0),
      Eigen::Vector3d(0, board.squares_y * board.square_m, 0)};
  const Eigen::Isometry3d X_inv = T_flange_camera_nominal.inverse();
  std::vector<CalibrationPose> poses;
  const int attempts = 60 * std::max(1, o.views);
  for (int a = 0; a < attempts && static_cast<int>(poses.size()) < o.views; ++a) {
    const int k = static_cast<int>(poses.size());
    // Azimuths go round the board (golden-angle steps), tilt and distance alternate over their
    // ranges, roll alternates sign: the motions between views turn about different axes.
    const double az = std::fmod(k * 137.5 + 40.0 * u01(rng), 360.0) * deg;
    const double tilt = (o.tilt_min_deg + (o.tilt_max_deg - o.tilt_min_deg) * u01(rng)) * deg;
    const double dist = o.distance_min_m + (o.distance_max_m - o.distance_min_m) * u01(rng);
    const double roll = (k % 2 == 0 ? 1.0 : -1.0) * o.roll_max_deg * (0.3 + 0.7 * u01(rng)) * deg;
    const Eigen::Vector3d eye =
        centre + dist * Eigen::Vector3d(std::sin(tilt) * std::cos(az),
                                        std::sin(tilt) * std::sin(az), std::cos(tilt));
    Eigen::Isometry3d T_base_camera = common::look_at(eye, centre);
    T_base_camera.linear() =
        T_base_camera.linear() * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).matrix();
    // The whole board inside the image.
    bool in_view = true;
    for (const auto& p : outline) {
      const Eigen::Vector3d pc = T_base_camera.inverse() * (T_base_board * p);
      if (pc.z() <= 0.05) {
        in_view = false;
        break;
      }
      const Eigen::Vector2d px = project(camera, pc);
      in_view = in_view && px.x() > o.image_margin_px && px.y() > o.image_margin_px &&
                px.x() < camera.width - o.image_margin_px &&
                px.y() < camera.height - o.image_margin_px;
    }
    if (!in_view) continue;
    const Eigen::Isometry3d T_base_flange = T_base_camera * X_inv;
    const Eigen::Vector3d f = T_base_flange.translation();
    if (f.z() < ws.table_z + o.min_clearance_m || f.x() < ws.reach_x_min ||
        f.x() > ws.reach_x_max) {
      continue;
    }
    const IkResult ik = kin.inverse(T_base_flange, seed_towards(f));
    if (!ik.converged || ik.position_error > 1e-4 || ik.orientation_error > 1e-3) continue;
    poses.push_back({ik.q, kin.forward(ik.q)});
  }
  return poses;
}

}  // namespace iwm::arm::calib
