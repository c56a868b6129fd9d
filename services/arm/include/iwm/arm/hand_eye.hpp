#pragma once
// Hand-eye calibration of the eye-in-hand camera: T_f^c (the camera optical frame in the
// flange frame) from N arm poses that look at a ChArUco board lying on the table.
//
//   1. poses: N camera poses around the board (distance, tilt, azimuth and roll spread so that
//      the motions between them turn about different axes), each IK- and reach-checked, the
//      flange pose from the nominal T_f^c;
//   2. per view, the board's corners (OpenCV aruco: markers, interpolated ChArUco corners,
//      sub-pixel) and its pose in the camera (PnP);
//   3. AX = XB with cv::calibrateHandEye by every method (Tsai, Park, Horaud, Andreff,
//      Daniilidis). Debian's OpenCV 4.6 has known faults (Tsai degrades with small rotations,
//      Horaud's and Daniilidis's quaternions can come out with the wrong sign): every result is
//      checked for a rigid rotation and scored by its AX = XB residuals over all view pairs, and
//      the best one starts
//   4. the refinement: a bundle adjustment of T_f^c, the board's pose in the base T_0^b and a
//      correction of every reported flange pose within the robot's accuracy (a prior), by
//      Levenberg-Marquardt on the reprojection error of every corner in every view (once more
//      after dropping corners beyond 5 RMS). Without the flange corrections the reported poses'
//      errors leak into T_f^c's rotation (measured: 0.05-0.19 deg from 0.05 mm of position
//      error, against 0.003 deg with exact poses). Its covariance gives the 1-sigma.
// A pose set whose motions turn about one axis only (the translation along it unobservable) or
// whose rotations are too small is refused before anything is solved.
//
// The simulated camera (CharucoSim) renders the board as a D435 colour camera would: its
// intrinsics, 2x supersampling, blur, sensor noise and a gain per view. Pure: Eigen + OpenCV.

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "iwm/arm/kinematics.hpp"
#include "iwm/common/workstation.hpp"

namespace iwm::arm::calib {

struct BoardSpec {
  int squares_x = 7;       ///< chessboard squares along the board's x
  int squares_y = 5;
  double square_m = 0.03;  ///< printed square side, m
  double marker_m = 0.022; ///< ArUco marker side, m
  int dictionary = 6;      ///< cv::aruco::DICT_5X5_250 (5x5 bits, 250 ids)
};

/// A pinhole colour camera, no distortion (the D435's colour stream at 1280x720 has
/// fx = fy = 910, the principal point near the centre).
struct ColorCamera {
  int width = 1280;
  int height = 720;
  double fx = 910.0, fy = 910.0, cx = 640.0, cy = 360.0;
  cv::Matx33d K() const { return {fx, 0, cx, 0, fy, cy, 0, 0, 1}; }
};

struct ImageNoise {
  double blur_sigma_px = 0.7;  ///< Gaussian blur of the optics, px
  double noise_sigma = 2.0;    ///< sensor noise, grey levels (8 bit)
  double gain_min = 0.75;      ///< exposure per view, uniform in [gain_min, gain_max]
  double gain_max = 1.05;
};

/// Renders the board lying at T_base_board (its z up, out of the table) to grey images.
class CharucoSim {
 public:
  CharucoSim(const BoardSpec& board, const ColorCamera& camera, const ImageNoise& noise,
             const Eigen::Isometry3d& T_base_board);
  /// The image the camera at T_base_camera sees (CV_8UC1).
  cv::Mat render(const Eigen::Isometry3d& T_base_camera, std::mt19937& rng) const;
  const Eigen::Isometry3d& T_base_board() const { return T_base_board_; }

 private:
  ColorCamera camera_;
  ImageNoise noise_;
  Eigen::Isometry3d T_base_board_;
  cv::Mat texture_;           // the printed board with a white margin, CV_8UC1
  cv::Matx33d tex_from_board_;  // board metres (x, y) -> texture pixels
};

/// The pose of the board lying face up on the table: its centre at `centre`, turned by `yaw`
/// about the base z axis (the board frame's z points up when the print's handedness says so,
/// else down: it is read from the print itself).
Eigen::Isometry3d board_face_up(const BoardSpec& board, const Eigen::Vector3d& centre,
                                double yaw_rad);

/// The board in one image.
struct BoardObservation {
  std::vector<cv::Point2f> corners;  ///< ChArUco corners, px
  std::vector<int> ids;              ///< their ids (board->chessboardCorners index)
  Eigen::Isometry3d T_camera_board = Eigen::Isometry3d::Identity();  ///< PnP
};

/// Finds the board; nullopt (with `why`) when fewer than `min_corners` corners are seen or the
/// pose cannot be estimated.
std::optional<BoardObservation> detect_board(const cv::Mat& gray, const BoardSpec& board,
                                             const ColorCamera& camera, std::string& why,
                                             int min_corners = 8);

/// The board's corner `id` in the board frame, m.
Eigen::Vector3d board_corner(const BoardSpec& board, int id);

struct PoseOptions {
  int views = 15;
  double distance_min_m = 0.28, distance_max_m = 0.42;  ///< camera to board centre
  double tilt_min_deg = 12.0, tilt_max_deg = 38.0;      ///< optical axis from the vertical
  double roll_max_deg = 50.0;                           ///< about the optical axis
  double min_clearance_m = 0.15;  ///< flange above the table
  double image_margin_px = 40.0;  ///< the whole board inside the image by this much
};

struct CalibrationPose {
  JointVector q = JointVector::Zero();
  Eigen::Isometry3d T_base_flange = Eigen::Isometry3d::Identity();
};

/// N poses around the board centre, each with its IK solution (converged, within the joint
/// limits, position error < 0.1 mm) and the flange above the table and inside the reach box's
/// x range; the board fully in the image of the nominal camera. Fewer than requested when the
/// workspace does not allow them (the caller refuses the set).
std::vector<CalibrationPose> generate_poses(const PandaKinematics& kin,
                                            const common::Workstation& ws,
                                            const Eigen::Isometry3d& T_flange_camera_nominal,
                                            const Eigen::Isometry3d& T_base_board,
                                            const BoardSpec& board, const ColorCamera& camera,
                                            const PoseOptions& options, std::uint32_t seed);

/// How well a set of flange poses determines T_f^c's translation: sqrt of the smallest over the
/// largest eigenvalue of sum (R_A - I)^T (R_A - I) over all view pairs (0: every motion turns
/// about one axis; 1: isotropic).
double pose_conditioning(const std::vector<Eigen::Isometry3d>& T_base_flange);
constexpr double kMinPoseConditioning = 0.1;

/// Why a set of flange poses cannot determine T_f^c (empty: it can): fewer than 3 poses, no
/// motion turning more than 10 degrees, or conditioning below kMinPoseConditioning.
std::string degenerate_reason(const std::vector<Eigen::Isometry3d>& T_base_flange);

struct MethodResult {
  std::string name;  ///< TSAI, PARK, HORAUD, ANDREFF, DANIILIDIS
  bool valid = false;
  std::string note;  ///< why not valid
  Eigen::Isometry3d T_flange_camera = Eigen::Isometry3d::Identity();
  double rotation_residual_deg = 0.0;  ///< median over view pairs of angle(AX, XB)
  double translation_residual_m = 0.0;  ///< median of |t(AX) - t(XB)|
};

struct HandEyeResult {
  std::string status = "failed";  ///< ok, degenerate, failed
  std::string reason;
  std::string method;  ///< the AX = XB method that started the refinement
  int views_used = 0;
  double pose_conditioning = 0.0;  ///< of the views used (see pose_conditioning())
  Eigen::Isometry3d T_flange_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_base_board = Eigen::Isometry3d::Identity();
  double reprojection_rms_px = 0.0;
  int corners_used = 0;
  int corners_dropped = 0;  ///< beyond 5 RMS
  double rotation_sigma_deg = 0.0;   ///< 1-sigma of the estimate (covariance of the refinement)
  double translation_sigma_m = 0.0;
  std::vector<MethodResult> methods;
};

/// All five AX = XB methods, each checked and scored (see the header comment).
std::vector<MethodResult> solve_ax_xb(const std::vector<Eigen::Isometry3d>& T_base_flange,
                                      const std::vector<Eigen::Isometry3d>& T_camera_board);

/// How well the arm knows its flange pose (per axis, 1 sigma): the bundle adjustment corrects
/// each reported pose within it. 0: the reports are taken as exact.
struct RobotAccuracy {
  double position_sigma_mm = 0.05;
  double orientation_sigma_deg = 0.005;
};

/// The whole estimate from views whose board was found. `T_base_flange[i]` and `obs[i]` belong
/// to the same view.
HandEyeResult calibrate_hand_eye(const std::vector<Eigen::Isometry3d>& T_base_flange,
                                 const std::vector<BoardObservation>& obs, const BoardSpec& board,
                                 const ColorCamera& camera, const RobotAccuracy& robot = {});

/// Angle of R_a^T R_b, degrees.
double rotation_angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

/// Replaces the value of `workstation.hand_eye_T_flange_camera` in the YAML file `path` (the
/// rest of the file, its comments included, is kept) and checks the file reads back with it.
/// Throws std::runtime_error naming the file and the problem.
void write_hand_eye_to_config(const std::string& path, const Eigen::Isometry3d& T_flange_camera);

}  // namespace iwm::arm::calib
