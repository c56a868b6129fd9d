#pragma once
// One container's available water and the persistent errors of its three sensors, estimated
// together (a 4-state Kalman filter):
//   x = [a, b_probe, b_feel, b_appearance]   a: available water, % of TAW; b_m: what modality
//                                            m reads in this container minus the truth, pp
//   modality m on a visit:  z_m = a + b_m + e_m,   e_m ~ N(0, r_m) (the per-visit scatter)
//   each b_m starts at N(0, c_m^2), c_m the between-container sigma the calibration fitted
//   (`assessment.history.*_container_sigma_pct`, `anchor_sigma_pct` for the probe), and
//   drifts slowly; a moves with the water balance (ET out, irrigation in, process noise).
// Why: the probe of one container reads wet or dry for the whole season (its pore water is
// saltier, its soil warmer), and so do its feel and appearance for their own reasons. Fusing a
// visit's modalities as independent and carrying the result in the belief counts the same
// persistent error again on every visit: the published sigma shrinks while the error stays.
// Here a visit's innovation is split between the water and the biases by their covariances,
// so the sigma of a is what is really known. What pins the biases down is the water
// balance: a refill past field capacity leaves the pot at field capacity whatever the
// sensors said (irrigate(): the excess drains), and the ET since then is known to its own
// scale; the sensors read against that. Better still, the drain gauge says whether the
// refill did fill the pot, and by how much it overflowed (observe_drainage()): the water
// before the refill is then measured, and with it every sensor's bias on that visit.
// Pure: no DDS.

#include <Eigen/Core>
#include <array>
#include <string>

namespace iwm::scheduler {

struct FilterParams {
  bool enabled = true;
  double bias_drift_pct2_per_day = 0.05;  ///< random walk of each bias, pp^2/day
  double gate_sigma = 4.0;                ///< an innovation beyond this many sigma: left out
  /// A refill is clipped at field capacity with the water's sigma widened by this factor: a
  /// belief that was too sure (its sensors all wrong the same way) would otherwise call a pot
  /// full that is not, and stay sure of it.
  double refill_sigma_scale = 1.25;
  /// Doubt that the calibration holds in this greenhouse at all (another probe batch, another
  /// soil, another light), per modality (probe, feel, appearance), pp: added to each bias's
  /// prior beside its between-container sigma, so that a sensor the whole greenhouse reads
  /// wrong is learned against the water balance instead of believed.
  std::array<double, 3> greenhouse_bias_sigma_pct{25.0, 25.0, 25.0};
  double min_visit_sigma_pct = 1.5;       ///< floor of a modality's per-visit sigma, pp
  /// Per modality, a floor of the per-visit variance, pp^2: what the drain-anchored visits
  /// showed the sensors really scatter by from visit to visit (Scheduler; 0: none learned).
  std::array<double, 3> visit_var_floor_pct2{0.0, 0.0, 0.0};
  /// The Scheduler learns each container's per-visit variance of each modality from the
  /// innovations of its visits (r = E[nu^2] - H P H^T, weighted by 1/(H P H^T + r)^2 and
  /// exponentially over scatter_window visits, used from scatter_min_visits on) and never
  /// weighs a modality as less scattered than that in that container.
  bool learn_scatter = true;
  int scatter_window = 200;
  int scatter_min_visits = 10;
};

/// What observe_drainage() learned.
struct DrainageResult {
  bool applied = false;
  bool overflowed = false;
  double water_before_pct = 0.0;  ///< overflowed: the water before the irrigation, measured
  /// Overflowed: each modality's reading on the visit before the irrigation less that water
  /// (its whole error on that visit: persistent bias and per-visit scatter).
  std::array<bool, 3> have{};
  std::array<double, 3> error_pct{};
};

/// What one modality says on a visit (its inverse model's estimate, before any correction).
struct FilterObservation {
  bool valid = false;
  double value_pct = 0.0;   ///< unclipped, % of TAW
  double sigma_pct = 0.0;   ///< the model's sigma: per visit and between containers together
  double container_sigma_pct = 0.0;  ///< the between-container part of sigma_pct
};

enum FilterModality : int { kFilterProbe = 0, kFilterFeel = 1, kFilterAppearance = 2 };

const char* filter_modality_name(int m);

struct FilterUpdate {
  std::array<bool, 3> used{};       ///< modalities taken in
  std::array<double, 3> z{};        ///< innovation / its sigma, against the state before
  /// Per finite modality (gated or not): the innovation nu (pp), the state's share of its
  /// variance (H P H^T, pp^2) and the per-visit variance r it was weighed with: E[nu^2] =
  /// H P H^T + r when r is right (the scheduler learns r from them).
  std::array<bool, 3> scored{};
  std::array<double, 3> nu{}, state_var{}, r{};
  /// The state's share of E[nu_m nu_n] for the pairs (probe, feel), (probe, appearance),
  /// (feel, appearance): H_m P H_n^T before the visit. Any excess of the measured cross
  /// products over it is error the state had and the filter did not claim (the scheduler
  /// learns the water balance's process noise from it).
  std::array<double, 3> pair_state_cov{};
  std::array<std::string, 3> note;  ///< why a valid modality was left out
  double chi2 = 0.0;                ///< sum of z^2 over the used modalities
  int dof = 0;                      ///< used modalities
  /// The measurements alone, each less its learned bias (for the forecast's ET scale).
  bool measured_valid = false;
  double measured_pct = 0.0, measured_sigma_pct = 0.0;
};

class ContainerFilter {
 public:
  /// Water at N(aw, sigma^2), each bias at N(0, bias_sigma^2), uncorrelated.
  void reset(double aw_pct, double sigma_pct, const std::array<double, 3>& bias_sigma_pct);
  bool initialised() const { return initialised_; }

  /// The water balance moved the water by d_aw_pct with this much process variance over `days`.
  void predict(double d_aw_pct, double process_var_pct2, double days, const FilterParams& p);
  /// Water added (pp of TAW); what goes beyond field capacity (100 %) drains. The water's row
  /// of the covariance is widened by `sigma_scale` first (see FilterParams).
  void irrigate(double add_pct, double sigma_scale = 1.0);
  /// The drain gauge's answer to the last irrigate() (pp of TAW): with drained_pct above
  /// threshold_pct the pot overflowed, so the water before the irrigation was
  /// a = 100 + drained - added (measured with sigma_pct: the gauge and the TAW the volumes are
  /// converted with): a Kalman update of the state before the irrigation, the biases through
  /// their covariance with it, and the water now at field capacity. At or below threshold_pct
  /// the pot did not overflow: a + added <= 100 + threshold, the state before the irrigation
  /// conditioned on it (its wet tail cut off), and the water now a + added, not clipped.
  /// Whatever the predictions moved the water by since irrigate() is kept. Returns false (and
  /// changes nothing) without an irrigation waiting for its drainage or for non-finite input.
  DrainageResult observe_drainage(double drained_pct, double sigma_pct, double threshold_pct);
  /// An irrigation waits for its drainage.
  bool awaiting_drainage() const { return pending_.active; }
  /// Refills in a row that the belief expected to overflow (probability > 1/2) and that did
  /// not: every sensor reads wetter than the pot is, the anchor never comes. The scheduler
  /// adds water to the next refill for each until one overflows (reset then; at most 5).
  int missed_overflows() const { return missed_overflows_; }
  /// Overflows the drain gauge measured since reset(): 0 while no sensor bias in this
  /// container has been measured against a known water.
  int anchors() const { return anchors_; }
  /// One visit's measurements; a modality inconsistent with the state by more than gate_sigma
  /// is left out (with the reason).
  FilterUpdate update(const std::array<FilterObservation, 3>& obs, const FilterParams& p);

  double aw_pct() const { return x_(0); }
  double sigma_pct() const;
  double bias_pct(int m) const { return x_(1 + m); }
  double bias_sigma_pct(int m) const;
  const Eigen::Vector4d& mean() const { return x_; }
  const Eigen::Matrix4d& covariance() const { return P_; }

  /// Persistence: {"x":[4], "P":[16 row-major], "synced_depletion_mm", "synced_variance_mm2",
  /// "pending": the state before the last irrigation while it waits for its drainage,
  /// "missed_overflows", "anchors"}.
  std::string to_json() const;
  /// Throws std::invalid_argument for a malformed or non-finite state.
  static ContainerFilter from_json(const std::string& json);

  /// The water balance's depletion and variance the filter last agreed with (the scheduler
  /// turns the balance's own moves since then into predict()).
  double synced_depletion_mm = 0.0;
  double synced_variance_mm2 = 0.0;
  double synced_time_s = 0.0;

 private:
  bool initialised_ = false;
  Eigen::Vector4d x_ = Eigen::Vector4d::Zero();
  Eigen::Matrix4d P_ = Eigen::Matrix4d::Identity();
  struct Pending {
    bool active = false;
    Eigen::Vector4d x = Eigen::Vector4d::Zero();  ///< before the irrigation (unwidened)
    Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
    double add_pct = 0.0;
    double water_after_pct = 0.0;  ///< x_(0) right after irrigate()
    std::array<bool, 3> have{};     ///< the last visit's readings (unclipped, pp)
    std::array<double, 3> obs{};
  } pending_;
  int missed_overflows_ = 0;
  int anchors_ = 0;
  std::array<bool, 3> last_have_{};
  std::array<double, 3> last_obs_{};
};

}  // namespace iwm::scheduler
