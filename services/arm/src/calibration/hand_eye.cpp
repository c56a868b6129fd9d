// Hand-eye calibration: AX = XB by every OpenCV method, checked and scored, then the joint
// reprojection refinement of T_f^c and T_0^b (iwm/arm/hand_eye.hpp).
#include "iwm/arm/hand_eye.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <sstream>
#include <stdexcept>

namespace iwm::arm::calib {

namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

Eigen::Matrix3d project_to_so3(const Eigen::Matrix3d& M) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(m), v.end());
  return v[m];
}

cv::Mat to_cv(const Eigen::Matrix3d& R) {
  cv::Mat m(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.at<double>(i, j) = R(i, j);
  return m;
}

cv::Mat to_cv(const Eigen::Vector3d& t) {
  cv::Mat m(3, 1, CV_64F);
  for (int i = 0; i < 3; ++i) m.at<double>(i) = t(i);
  return m;
}

/// Residuals of AX = XB over all view pairs (median angle, deg; median translation, m).
void ax_xb_residuals(const std::vector<Eigen::Isometry3d>& F, const std::vector<Eigen::Isometry3d>& C,
                     const Eigen::Isometry3d& X, double& rot_deg, double& trans_m) {
  std::vector<double> rot, trans;
  for (std::size_t i = 0; i < F.size(); ++i) {
    for (std::size_t j = i + 1; j < F.size(); ++j) {
      const Eigen::Isometry3d A = F[j].inverse() * F[i];
      const Eigen::Isometry3d B = C[j] * C[i].inverse();
      const Eigen::Isometry3d AX = A * X, XB = X * B;
      rot.push_back(rotation_angle_deg(AX.rotation(), XB.rotation()));
      trans.push_back((AX.translation() - XB.translation()).norm());
    }
  }
  rot_deg = median(rot);
  trans_m = median(trans);
}

struct Corner {
  int view;
  Eigen::Vector3d P;  // board frame
  Eigen::Vector2d uv;
};

/// A pose perturbed by (w, v): rotation exp(w) R, translation t + v.
Eigen::Isometry3d perturbed(const Eigen::Isometry3d& T, const Eigen::Vector3d& w,
                            const Eigen::Vector3d& v) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = exp_so3(w) * T.rotation();
  out.translation() = T.translation() + v;
  return out;
}

/// The bundle adjustment's unknowns around a linearisation point: X = T_f^c and Y = T_0^b (12),
/// then a correction of each reported flange pose (6 per view).
struct Problem {
  const std::vector<Eigen::Isometry3d>* F;
  const std::vector<Corner>* corners;
  const ColorCamera* cam;
  Eigen::Isometry3d X, Y;
  std::vector<Eigen::Isometry3d> F_corr;  // the corrected flange poses (linearisation point)
  double sigma_px = 0.1;     // image noise of a corner coordinate
  double sigma_rad = 1e-4;   // the robot's orientation error per axis
  double sigma_m = 5e-5;     // and its position error per axis
  bool robot_free = true;    // false: the flange poses as reported (no corrections)

  long params() const { return 12 + (robot_free ? 6 * static_cast<long>(F->size()) : 0); }

  /// Weighted residuals: corners (px / sigma_px), then the flange corrections from the report
  /// (per axis / sigma).
  Eigen::VectorXd residuals(const Eigen::VectorXd& d) const {
    const Eigen::Isometry3d Xd = perturbed(X, d.segment<3>(0), d.segment<3>(3));
    const Eigen::Isometry3d Yd = perturbed(Y, d.segment<3>(6), d.segment<3>(9));
    const std::size_t n = F->size();
    std::vector<Eigen::Isometry3d> T_camera_board(n);
    std::vector<Eigen::Isometry3d> Fd(n);
    for (std::size_t i = 0; i < n; ++i) {
      Fd[i] = robot_free ? perturbed(F_corr[i], d.segment<3>(12 + 6 * static_cast<long>(i)),
                                     d.segment<3>(15 + 6 * static_cast<long>(i)))
                         : F_corr[i];
      T_camera_board[i] = (Fd[i] * Xd).inverse() * Yd;
    }
    const long nc = static_cast<long>(corners->size());
    Eigen::VectorXd r(2 * nc + (robot_free ? 6 * static_cast<long>(n) : 0));
    for (long k = 0; k < nc; ++k) {
      const Corner& c = (*corners)[static_cast<std::size_t>(k)];
      const Eigen::Vector3d p = T_camera_board[static_cast<std::size_t>(c.view)] * c.P;
      const double z = std::max(p.z(), 1e-6);
      r(2 * k) = (cam->fx * p.x() / z + cam->cx - c.uv.x()) / sigma_px;
      r(2 * k + 1) = (cam->fy * p.y() / z + cam->cy - c.uv.y()) / sigma_px;
    }
    if (robot_free) {
      for (std::size_t i = 0; i < n; ++i) {
        const Eigen::AngleAxisd dr(Fd[i].rotation() * (*F)[i].rotation().transpose());
        const Eigen::Vector3d w = dr.angle() * dr.axis();
        const Eigen::Vector3d v = Fd[i].translation() - (*F)[i].translation();
        r.segment<3>(2 * nc + 6 * static_cast<long>(i)) = w / sigma_rad;
        r.segment<3>(2 * nc + 6 * static_cast<long>(i) + 3) = v / sigma_m;
      }
    }
    return r;
  }

  void apply(const Eigen::VectorXd& d) {
    X = perturbed(X, d.segment<3>(0), d.segment<3>(3));
    Y = perturbed(Y, d.segment<3>(6), d.segment<3>(9));
    if (robot_free) {
      for (std::size_t i = 0; i < F->size(); ++i) {
        F_corr[i] = perturbed(F_corr[i], d.segment<3>(12 + 6 * static_cast<long>(i)),
                              d.segment<3>(15 + 6 * static_cast<long>(i)));
      }
    }
  }

  /// RMS of the corners' reprojection, px.
  double corner_rms() const {
    const Eigen::VectorXd r = residuals(Eigen::VectorXd::Zero(params()));
    const long m = 2 * static_cast<long>(corners->size());
    return sigma_px * std::sqrt(r.head(m).squaredNorm() / std::max<long>(1, m / 2));
  }
};

struct Refined {
  Eigen::Isometry3d X, Y;
  double rms = 0.0;
  Eigen::MatrixXd cov;  // of all unknowns, X's 6 first
};

/// Levenberg-Marquardt, numeric Jacobian (central differences).
void levenberg_marquardt(Problem& pb, Eigen::MatrixXd* cov) {
  const long np = pb.params();
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(np);
  Eigen::VectorXd r = pb.residuals(zero);
  double cost = r.squaredNorm();
  double lambda = 1e-3;
  Eigen::MatrixXd J(r.size(), np);
  const auto jacobian = [&] {
    for (long p = 0; p < np; ++p) {
      Eigen::VectorXd d = zero;
      const double h = (p % 6) < 3 ? 1e-7 : 1e-8;  // rad, m
      d(p) = h;
      const Eigen::VectorXd rp = pb.residuals(d);
      d(p) = -h;
      const Eigen::VectorXd rm = pb.residuals(d);
      J.col(p) = (rp - rm) / (2.0 * h);
    }
  };
  jacobian();
  for (int it = 0; it < 100; ++it) {
    const Eigen::MatrixXd H = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * r;
    Eigen::MatrixXd A = H;
    A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
    const Eigen::VectorXd step = A.ldlt().solve(-g);
    const Eigen::VectorXd r_new = pb.residuals(step);
    const double cost_new = r_new.squaredNorm();
    if (std::isfinite(cost_new) && cost_new < cost) {
      pb.apply(step);
      const double drop = (cost - cost_new) / std::max(cost, 1e-300);
      r = pb.residuals(zero);
      cost = r.squaredNorm();
      lambda = std::max(lambda / 3.0, 1e-9);
      jacobian();
      if (drop < 1e-12 || step.norm() < 1e-12) break;
    } else {
      lambda *= 5.0;
      if (lambda > 1e8) break;
    }
  }
  if (cov) {
    // Weighted residuals: the covariance is (J^T J)^-1, scaled by the fit's own chi2 per
    // degree of freedom when the assumed noise was too optimistic.
    const double dof = static_cast<double>(std::max<long>(1, r.size() - np));
    const double s2 = std::max(1.0, cost / dof);
    *cov = s2 * (J.transpose() * J).inverse();
  }
}

/// X and Y by bundle adjustment over every corner of every view, the reported flange poses
/// corrected within the robot's accuracy (sigma_mm, sigma_deg per axis; 0: taken as exact).
/// The image noise is estimated: a first pass with 0.1 px, the second with the first's RMS.
Refined refine(const std::vector<Eigen::Isometry3d>& F, const std::vector<Corner>& corners,
               const ColorCamera& cam, const Eigen::Isometry3d& X0, const Eigen::Isometry3d& Y0,
               double sigma_mm, double sigma_deg) {
  Problem pb{&F, &corners, &cam, X0, Y0, F};
  pb.robot_free = sigma_mm > 0.0 && sigma_deg > 0.0;
  pb.sigma_m = std::max(sigma_mm, 1e-6) * 1e-3;
  pb.sigma_rad = std::max(sigma_deg, 1e-6) * kDeg;
  pb.sigma_px = 0.1;
  levenberg_marquardt(pb, nullptr);
  pb.sigma_px = std::max(0.01, pb.corner_rms());
  Refined out;
  levenberg_marquardt(pb, &out.cov);
  out.X = pb.X;
  out.Y = pb.Y;
  out.rms = pb.corner_rms();
  return out;
}

Eigen::VectorXd reprojection_plain(const std::vector<Eigen::Isometry3d>& F,
                                   const std::vector<Corner>& corners, const ColorCamera& cam,
                                   const Eigen::Isometry3d& X, const Eigen::Isometry3d& Y) {
  Problem pb{&F, &corners, &cam, X, Y, F};
  pb.robot_free = false;
  pb.sigma_px = 1.0;
  return pb.residuals(Eigen::VectorXd::Zero(12));
}

}  // namespace

double rotation_angle_deg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() / kDeg;
}

double pose_conditioning(const std::vector<Eigen::Isometry3d>& F) {
  // The translation of AX = XB reads (R_A - I) t_X = R_X t_B - t_A: t_X is determined in every
  // direction when the stacked (R_A - I) of all view pairs has full rank; its smallest singular
  // value over its largest says how well (0: one rotation axis only, the offset along it free).
  if (F.size() < 2) return 0.0;
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();  // sum of (R_A - I)^T (R_A - I)
  for (std::size_t i = 0; i < F.size(); ++i) {
    for (std::size_t j = i + 1; j < F.size(); ++j) {
      const Eigen::Matrix3d D =
          F[j].rotation().transpose() * F[i].rotation() - Eigen::Matrix3d::Identity();
      G += D.transpose() * D;
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(G);
  const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);  // ascending
  return ev(2) > 0.0 ? std::sqrt(ev(0) / ev(2)) : 0.0;
}

std::string degenerate_reason(const std::vector<Eigen::Isometry3d>& F) {
  if (F.size() < 3) {
    return std::to_string(F.size()) + " usable views: at least 3 are needed (15 recommended)";
  }
  double max_angle = 0.0;
  for (std::size_t i = 0; i < F.size(); ++i) {
    for (std::size_t j = i + 1; j < F.size(); ++j) {
      max_angle = std::max(max_angle, rotation_angle_deg(F[i].rotation(), F[j].rotation()));
    }
  }
  if (max_angle < 10.0) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the views turn the flange by at most %.1f deg: at least 10 deg is needed",
                  max_angle);
    return buf;
  }
  const double c = pose_conditioning(F);
  if (c < kMinPoseConditioning) {
    char buf[240];
    std::snprintf(buf, sizeof buf,
                  "the motions between views turn about nearly one axis (conditioning %.3f < "
                  "%.2f): the camera's offset along it is not observable; add views tilted "
                  "about other axes",
                  c, kMinPoseConditioning);
    return buf;
  }
  return {};
}

std::vector<MethodResult> solve_ax_xb(const std::vector<Eigen::Isometry3d>& F,
                                      const std::vector<Eigen::Isometry3d>& C) {
  std::vector<cv::Mat> Rg, tg, Rc, tc;
  for (std::size_t i = 0; i < F.size(); ++i) {
    Rg.push_back(to_cv(Eigen::Matrix3d(F[i].rotation())));
    tg.push_back(to_cv(Eigen::Vector3d(F[i].translation())));
    Rc.push_back(to_cv(Eigen::Matrix3d(C[i].rotation())));
    tc.push_back(to_cv(Eigen::Vector3d(C[i].translation())));
  }
  const std::pair<const char*, cv::HandEyeCalibrationMethod> methods[] = {
      {"TSAI", cv::CALIB_HAND_EYE_TSAI},       {"PARK", cv::CALIB_HAND_EYE_PARK},
      {"HORAUD", cv::CALIB_HAND_EYE_HORAUD},   {"ANDREFF", cv::CALIB_HAND_EYE_ANDREFF},
      {"DANIILIDIS", cv::CALIB_HAND_EYE_DANIILIDIS}};
  std::vector<MethodResult> out;
  for (const auto& [name, method] : methods) {
    MethodResult m;
    m.name = name;
    cv::Mat R, t;
    try {
      cv::calibrateHandEye(Rg, tg, Rc, tc, R, t, method);
    } catch (const cv::Exception& e) {
      m.note = std::string("OpenCV: ") + e.what();
      out.push_back(m);
      continue;
    }
    Eigen::Matrix3d Re;
    Eigen::Vector3d te;
    bool finite = R.rows == 3 && R.cols == 3 && t.total() == 3;
    for (int i = 0; finite && i < 3; ++i) {
      for (int j = 0; j < 3; ++j) Re(i, j) = R.at<double>(i, j);
      te(i) = t.at<double>(i);
    }
    finite = finite && Re.allFinite() && te.allFinite();
    if (!finite) {
      m.note = "not finite";
    } else if ((Re.transpose() * Re - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
               std::abs(Re.determinant() - 1.0) > 1e-6) {
      m.note = "not a rotation (orthonormality error " +
               std::to_string((Re.transpose() * Re - Eigen::Matrix3d::Identity()).norm()) + ")";
    } else if (te.norm() > 1.0) {
      m.note = "the camera more than 1 m from the flange";
    } else {
      m.valid = true;
    }
    if (finite) {
      m.T_flange_camera.linear() = project_to_so3(Re);
      m.T_flange_camera.translation() = te;
      ax_xb_residuals(F, C, m.T_flange_camera, m.rotation_residual_deg, m.translation_residual_m);
    }
    out.push_back(m);
  }
  // A rigid answer can still be wrong: Debian's OpenCV 4.6 Tsai and Daniilidis return rotations
  // tens of degrees off when the motions between views are large (tested). A method whose
  // AX = XB residual is far above the best one's is marked so.
  double best = std::numeric_limits<double>::infinity();
  for (const auto& m : out) {
    if (m.valid) best = std::min(best, m.rotation_residual_deg);
  }
  for (auto& m : out) {
    if (m.valid && m.rotation_residual_deg > std::max(1.0, 20.0 * best)) {
      m.valid = false;
      char buf[120];
      std::snprintf(buf, sizeof buf, "inconsistent: AX = XB residual %.3f deg (best %.3f deg)",
                    m.rotation_residual_deg, best);
      m.note = buf;
    }
  }
  return out;
}

HandEyeResult calibrate_hand_eye(const std::vector<Eigen::Isometry3d>& F,
                                 const std::vector<BoardObservation>& obs, const BoardSpec& board,
                                 const ColorCamera& camera, const RobotAccuracy& robot) {
  HandEyeResult res;
  res.views_used = static_cast<int>(F.size());
  if (F.size() != obs.size()) {
    res.reason = "flange poses and board observations differ in number";
    return res;
  }
  res.pose_conditioning = pose_conditioning(F);
  if (const std::string why = degenerate_reason(F); !why.empty()) {
    res.status = "degenerate";
    res.reason = why;
    return res;
  }
  std::vector<Eigen::Isometry3d> C;
  for (const auto& o : obs) C.push_back(o.T_camera_board);
  res.methods = solve_ax_xb(F, C);
  // The best-scored valid method: 0.05 deg of rotation residual weighs as 0.5 mm.
  const MethodResult* best = nullptr;
  double best_score = 0.0;
  for (const auto& m : res.methods) {
    if (!m.valid) continue;
    const double score = m.rotation_residual_deg / 0.05 + m.translation_residual_m / 0.0005;
    if (!best || score < best_score) {
      best = &m;
      best_score = score;
    }
  }
  if (!best) {
    res.reason = "no AX = XB method gave a rigid transform";
    return res;
  }
  res.method = best->name;
  const Eigen::Isometry3d X0 = best->T_flange_camera;
  // The board in the base from every view, averaged (chordal mean of the rotations).
  Eigen::Matrix3d Rsum = Eigen::Matrix3d::Zero();
  Eigen::Vector3d tsum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < F.size(); ++i) {
    const Eigen::Isometry3d Yi = F[i] * X0 * C[i];
    Rsum += Yi.rotation();
    tsum += Yi.translation();
  }
  Eigen::Isometry3d Y0 = Eigen::Isometry3d::Identity();
  Y0.linear() = project_to_so3(Rsum);
  Y0.translation() = tsum / static_cast<double>(F.size());

  std::vector<Corner> corners;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    for (std::size_t k = 0; k < obs[i].ids.size(); ++k) {
      corners.push_back({static_cast<int>(i), board_corner(board, obs[i].ids[k]),
                         Eigen::Vector2d(obs[i].corners[k].x, obs[i].corners[k].y)});
    }
  }
  Refined r = refine(F, corners, camera, X0, Y0, robot.position_sigma_mm,
                     robot.orientation_sigma_deg);
  // Once more without the corners beyond 5 RMS (a corner snapped to the wrong edge).
  const Eigen::VectorXd e = reprojection_plain(F, corners, camera, r.X, r.Y);
  std::vector<Corner> kept;
  const double limit = std::max(5.0 * r.rms, 0.5);
  for (std::size_t k = 0; k < corners.size(); ++k) {
    if (e.segment<2>(2 * static_cast<long>(k)).norm() <= limit) kept.push_back(corners[k]);
  }
  res.corners_dropped = static_cast<int>(corners.size() - kept.size());
  if (res.corners_dropped > 0 && kept.size() >= 12) {
    r = refine(F, kept, camera, r.X, r.Y, robot.position_sigma_mm, robot.orientation_sigma_deg);
  }
  res.corners_used = static_cast<int>(res.corners_dropped > 0 ? kept.size() : corners.size());
  if (!r.X.matrix().allFinite() || !std::isfinite(r.rms)) {
    res.reason = "the refinement diverged";
    return res;
  }
  res.T_flange_camera = r.X;
  res.T_base_board = r.Y;
  res.reprojection_rms_px = r.rms;
  res.rotation_sigma_deg = std::sqrt(std::max(0.0, r.cov.block<3, 3>(0, 0).trace())) / kDeg;
  res.translation_sigma_m = std::sqrt(std::max(0.0, r.cov.block<3, 3>(3, 3).trace()));
  res.status = "ok";
  return res;
}

void write_hand_eye_to_config(const std::string& path, const Eigen::Isometry3d& X) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const std::string key = "hand_eye_T_flange_camera:";
  const std::size_t k = text.find(key);
  const std::size_t ws_section = text.find("workstation:");
  if (k == std::string::npos || ws_section == std::string::npos || ws_section > k) {
    throw std::runtime_error(path + " has no workstation.hand_eye_T_flange_camera to replace");
  }
  const std::size_t open = text.find('[', k);
  const std::size_t close = open == std::string::npos ? open : text.find(']', open);
  const std::size_t eol = text.find('\n', k);
  if (open == std::string::npos || close == std::string::npos ||
      (eol != std::string::npos && open > eol)) {
    throw std::runtime_error(path +
                             ": workstation.hand_eye_T_flange_camera is not a [ ... ] list");
  }
  const std::size_t line_start = text.rfind('\n', open) == std::string::npos
                                     ? 0
                                     : text.rfind('\n', open) + 1;
  const std::string indent(open - line_start + 1, ' ');
  const Eigen::Matrix4d M = X.matrix();
  std::string value = "[";
  char buf[48];
  for (int i = 0; i < 4; ++i) {
    if (i > 0) value += ",\n" + indent;
    for (int j = 0; j < 4; ++j) {
      std::snprintf(buf, sizeof buf, "%s%.9f", j > 0 ? ", " : "", i == 3 ? (j == 3 ? 1.0 : 0.0)
                                                                       : M(i, j));
      value += buf;
    }
  }
  value += "]";
  text.replace(open, close - open + 1, value);
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, path);
  const common::Workstation back = common::load_workstation(path);
  if (!back.T_flange_camera.matrix().isApprox(X.matrix(), 1e-7)) {
    throw std::runtime_error(path + ": the written transform does not read back");
  }
}

}  // namespace iwm::arm::calib
