#include "iwm/dds/convert.hpp"

#include <cmath>

namespace iwm::dds {

msg::Time to_msg_time(common::TimeNs t) {
  msg::Time m;
  const common::TimeNs sec = t >= 0 ? t / 1000000000 : -((-t + 999999999) / 1000000000);
  m.sec(sec);
  m.nanosec(static_cast<uint32_t>(t - sec * 1000000000));
  return m;
}

common::TimeNs from_msg_time(const msg::Time& t) {
  return t.sec() * 1000000000 + static_cast<common::TimeNs>(t.nanosec());
}

msg::Header make_header(common::TimeNs t, const std::string& frame, std::uint64_t& seq) {
  msg::Header h;
  h.stamp(to_msg_time(t));
  h.frame_id(frame);
  h.seq(++seq);
  return h;
}

msg::Vector3 to_msg(const Eigen::Vector3d& v) {
  msg::Vector3 m;
  m.x(v.x());
  m.y(v.y());
  m.z(v.z());
  return m;
}

Eigen::Vector3d from_msg(const msg::Vector3& v) { return {v.x(), v.y(), v.z()}; }

msg::Transform to_msg(const Eigen::Isometry3d& T) {
  msg::Transform m;
  for (int i = 0; i < 16; ++i) m.m()[static_cast<std::size_t>(i)] = T.matrix()(i / 4, i % 4);
  return m;
}

Eigen::Isometry3d from_msg(const msg::Transform& T) {
  Eigen::Isometry3d out;
  for (int i = 0; i < 16; ++i) out.matrix()(i / 4, i % 4) = T.m()[static_cast<std::size_t>(i)];
  return out;
}

bool is_rigid(const msg::Transform& T, double tol) {
  Eigen::Matrix4d M;
  for (int i = 0; i < 16; ++i) {
    const double v = T.m()[static_cast<std::size_t>(i)];
    if (!std::isfinite(v)) return false;
    M(i / 4, i % 4) = v;
  }
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  return (R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < tol &&
         std::abs(R.determinant() - 1.0) < tol &&
         M.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), tol);
}

}  // namespace iwm::dds
