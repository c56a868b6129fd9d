#pragma once
// Simulated arm and soil, the default backend. The arm is a Cartesian position servo per axis
// (second order, finite bandwidth) with its own structural compliance in series with the soil
// along z; the force is "measured" as the Franka estimates it: the true contact force plus
// Gaussian noise and a pose- and velocity-dependent bias. Soil contact models: linear spring,
// penetration resistance growing with depth, plastic (no spring back), and any of them layered
// over a rigid stone at a given depth.

#include <Eigen/Core>
#include <random>
#include <string>

#include "iwm/arm/backend.hpp"

namespace iwm::arm {

enum class SoilModel { Linear, DepthHardening, Plastic };

SoilModel soil_model_from_string(const std::string& name);  ///< "linear", "depth", "plastic"
std::string to_string(SoilModel m);

/// Wetter soil is softer: stiffness (N/m) from volumetric water content between wilting point
/// and field capacity, log-linear from dry_n_per_m (at wp) to wet_n_per_m (at fc).
double soil_stiffness_from_moisture(double vwc, double wilting_point, double field_capacity,
                                    double dry_n_per_m = 20000.0, double wet_n_per_m = 800.0);

struct SoilSpec {
  SoilModel model = SoilModel::Linear;
  double stiffness_n_per_m = 2000.0;  ///< k_s (initial slope of the loading curve)
  double surface_z = 0.0;             ///< true soil surface, base z, m
  double stone_depth_m = 0.0;         ///< below the surface; <= 0: no stone
  double depth_scale_m = 0.02;        ///< DepthHardening: F = k_s d (1 + d/depth_scale)
  double unload_ratio = 10.0;         ///< Plastic: unloading stiffness / k_s
  double stone_stiffness_n_per_m = 1e7;
};

struct SimArmParams {
  double servo_bandwidth_hz = 20.0;  ///< natural frequency of the position servo
  double servo_damping = 1.0;
  double robot_stiffness_n_per_m = 1e5;  ///< structural compliance in series (z)
  double force_noise_n = 0.1;            ///< std of the estimate's noise per axis
  double bias_max_n = 1.0;               ///< |constant bias| drawn uniformly per seed, per axis
  double bias_gradient_n_per_m = 1.0;    ///< |d bias / d z| drawn per seed
  double bias_velocity_n_s_per_m = 2.0;  ///< bias per m/s of tool speed
  int substeps = 4;
  unsigned seed = 1;
};

class SimArm final : public ArmBackend {
 public:
  SimArm(const SimArmParams& params, const SoilSpec& soil);
  ArmMeasurement exchange(const Eigen::Vector3d& x_c, double dt) override;
  ArmMeasurement measure() const override { return last_; }
  void reset_to(const Eigen::Vector3d& position) override;

  void set_soil(const SoilSpec& soil);
  const SoilSpec& soil() const { return soil_; }
  /// Freezes the force estimate (tests of the watchdog): force_seq stops advancing.
  void set_force_stale(bool stale) { force_stale_ = stale; }
  void set_valid(bool valid) { valid_ = valid; }

  /// Ground truth.
  double true_force_z() const { return force_z_; }  ///< contact force on the tip, +z, N
  const Eigen::Vector3d& motor_position() const { return x_m_; }  ///< servo side, m
  double tip_z() const { return tip_z_; }                         ///< after the robot's compliance
  double time_s() const { return t_; }
  const SimArmParams& params() const { return params_; }
  /// Secant compliance of soil + robot at the current state: (depth of the servo side below
  /// the surface) / force, m/N; 0 without contact.
  double true_compliance() const;

 private:
  double soil_force(double depth);  // N, up; may update plastic state when commit_ is set
  void solve_contact();

  SimArmParams params_;
  SoilSpec soil_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_{0.0, 1.0};
  Eigen::Vector3d bias0_, bias_grad_;
  Eigen::Vector3d x_m_ = Eigen::Vector3d::Zero(), v_m_ = Eigen::Vector3d::Zero();
  double tip_z_ = 0.0, force_z_ = 0.0, t_ = 0.0, z_ref_ = 0.0;
  double plastic_depth_ = 0.0;  // permanent crater depth of the plastic soil, m
  bool commit_ = false;
  Eigen::Vector3d x_c_prev_ = Eigen::Vector3d::Zero();
  bool has_cmd_ = false;
  bool force_stale_ = false, valid_ = true;
  ArmMeasurement last_;
};

}  // namespace iwm::arm
