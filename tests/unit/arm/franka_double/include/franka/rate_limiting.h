// Test double of libfranka's franka/rate_limiting.h: the Cartesian-pose limitRate overload the
// iwm backend calls. The double limits the translational and rotational velocity and
// acceleration of the command per 1 ms tick (libfranka also limits the jerk).
#pragma once
#include <array>

namespace franka {
std::array<double, 16> limitRate(double max_translational_velocity,
                                 double max_translational_acceleration,
                                 double max_translational_jerk, double max_rotational_velocity,
                                 double max_rotational_acceleration, double max_rotational_jerk,
                                 const std::array<double, 16>& O_T_EE_c,
                                 const std::array<double, 16>& last_O_T_EE_c,
                                 const std::array<double, 6>& last_O_dP_EE_c,
                                 const std::array<double, 6>& last_O_ddP_EE_c);
}  // namespace franka
