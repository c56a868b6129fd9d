#include "iwm/arm/sim_backend.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace iwm::arm {

SoilModel soil_model_from_string(const std::string& name) {
  if (name == "linear") return SoilModel::Linear;
  if (name == "depth") return SoilModel::DepthHardening;
  if (name == "plastic") return SoilModel::Plastic;
  throw std::invalid_argument("unknown soil model '" + name + "' (linear, depth, plastic)");
}

std::string to_string(SoilModel m) {
  switch (m) {
    case SoilModel::Linear:
      return "linear";
    case SoilModel::DepthHardening:
      return "depth";
    case SoilModel::Plastic:
      return "plastic";
  }
  return "linear";
}

double soil_stiffness_from_moisture(double vwc, double wilting_point, double field_capacity,
                                    double dry_n_per_m, double wet_n_per_m) {
  const double span = std::max(1e-6, field_capacity - wilting_point);
  const double s = std::clamp((vwc - wilting_point) / span, 0.0, 1.2);
  return std::exp(std::log(dry_n_per_m) + s * (std::log(wet_n_per_m) - std::log(dry_n_per_m)));
}

SimArm::SimArm(const SimArmParams& params, const SoilSpec& soil)
    : params_(params), soil_(soil), rng_(params.seed) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 3; ++i) {
    bias0_(i) = params.bias_max_n * u(rng_);
    bias_grad_(i) = params.bias_gradient_n_per_m * u(rng_);
  }
  reset_to(Eigen::Vector3d(0.0, 0.45, soil.surface_z + 0.2));
}

void SimArm::set_soil(const SoilSpec& soil) {
  soil_ = soil;
  plastic_depth_ = 0.0;
}

void SimArm::reset_to(const Eigen::Vector3d& position) {
  x_m_ = position;
  v_m_.setZero();
  z_ref_ = position.z();
  plastic_depth_ = 0.0;
  has_cmd_ = false;
  solve_contact();
  last_.stamp_s = t_;
  last_.position = x_m_;
  last_.velocity.setZero();
  last_.force = Eigen::Vector3d(0, 0, force_z_) + bias0_;
  last_.valid = valid_;
}

double SimArm::soil_force(double d) {
  if (d <= 0.0) return 0.0;
  const double k = soil_.stiffness_n_per_m;
  double f = 0.0;
  switch (soil_.model) {
    case SoilModel::Linear:
      f = k * d;
      break;
    case SoilModel::DepthHardening:
      f = k * d * (1.0 + d / soil_.depth_scale_m);
      break;
    case SoilModel::Plastic: {
      const double k_el = soil_.unload_ratio * k;
      if (d > plastic_depth_) {
        const double elastic = k_el * (d - plastic_depth_);
        const double yield = k * d;
        if (elastic > yield) {
          f = yield;
          if (commit_) plastic_depth_ = d - yield / k_el;
        } else {
          f = elastic;
        }
      }
      break;
    }
  }
  if (soil_.stone_depth_m > 0.0 && d > soil_.stone_depth_m) {
    f += soil_.stone_stiffness_n_per_m * (d - soil_.stone_depth_m);
  }
  return f;
}

void SimArm::solve_contact() {
  const double zs = soil_.surface_z;
  const double zm = x_m_.z();
  commit_ = false;
  if (zm >= zs) {
    tip_z_ = zm;
    force_z_ = 0.0;
    return;
  }
  // k_r (z_t - z_m) = F_soil(zs - z_t), z_t in [z_m, zs]; g is increasing in z_t.
  const double kr = params_.robot_stiffness_n_per_m;
  double lo = zm, hi = zs;
  // To 1 pm (the force to 1e-7 N at the default robot stiffness); at most 60 halvings.
  for (int i = 0; i < 60 && hi - lo > 1e-12; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double g = kr * (mid - zm) - soil_force(zs - mid);
    if (g < 0.0)
      lo = mid;
    else
      hi = mid;
  }
  tip_z_ = 0.5 * (lo + hi);
  commit_ = true;
  force_z_ = soil_force(zs - tip_z_);
  commit_ = false;
}

ArmMeasurement SimArm::exchange(const Eigen::Vector3d& x_c, double dt) {
  const double w = 2.0 * std::numbers::pi * params_.servo_bandwidth_hz;
  const int n = std::max(1, params_.substeps);
  const double h = dt / n;
  // Position servo with velocity feed-forward of the commanded motion (the robot's internal
  // controller receives a motion, not a set point): x'' = w^2 (x_c - x) + 2 zeta w (v_c - x').
  const Eigen::Vector3d v_c =
      has_cmd_ ? Eigen::Vector3d((x_c - x_c_prev_) / dt) : Eigen::Vector3d::Zero();
  x_c_prev_ = x_c;
  has_cmd_ = true;
  for (int s = 0; s < n; ++s) {
    const Eigen::Vector3d acc =
        w * w * (x_c - x_m_) + 2.0 * params_.servo_damping * w * (v_c - v_m_);
    v_m_ += h * acc;
    x_m_ += h * v_m_;
  }
  t_ += dt;
  solve_contact();
  ArmMeasurement m;
  m.stamp_s = t_;
  m.position = x_m_;
  m.velocity = v_m_;
  m.valid = valid_;
  if (force_stale_) {
    m.force = last_.force;
    m.force_seq = last_.force_seq;
  } else {
    Eigen::Vector3d f(0.0, 0.0, force_z_);
    for (int i = 0; i < 3; ++i) {
      f(i) += bias0_(i) + bias_grad_(i) * (x_m_.z() - z_ref_) +
              params_.bias_velocity_n_s_per_m * v_m_(i) + params_.force_noise_n * noise_(rng_);
    }
    m.force = f;
    m.force_seq = last_.force_seq + 1;
  }
  last_ = m;
  return m;
}

double SimArm::true_compliance() const {
  if (force_z_ <= 1e-9) return 0.0;
  return (soil_.surface_z - x_m_.z()) / force_z_;
}

}  // namespace iwm::arm
