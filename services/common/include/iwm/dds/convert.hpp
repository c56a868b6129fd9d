#pragma once
// Small conversions shared by every adapter: time stamps, headers, vectors and transforms
// between the generated types and Eigen / our clock.

#include <Eigen/Geometry>

#include <string>

#include "common.h"
#include "iwm/common/clock.hpp"

namespace iwm::dds {

msg::Time to_msg_time(common::TimeNs t);
common::TimeNs from_msg_time(const msg::Time& t);

/// A header stamped `t` in `frame` with the next value of `seq` (incremented).
msg::Header make_header(common::TimeNs t, const std::string& frame, std::uint64_t& seq);

msg::Vector3 to_msg(const Eigen::Vector3d& v);
Eigen::Vector3d from_msg(const msg::Vector3& v);

msg::Transform to_msg(const Eigen::Isometry3d& T);
/// Reads a row-major 4x4; does not check rigidity (see is_rigid).
Eigen::Isometry3d from_msg(const msg::Transform& T);
/// True when the upper 3x3 is a rotation (orthonormal, det +1) to `tol` and the last row is
/// 0 0 0 1.
bool is_rigid(const msg::Transform& T, double tol = 1e-6);

}  // namespace iwm::dds
