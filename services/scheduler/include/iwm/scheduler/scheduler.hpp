#pragma once
// The greenhouse brain without DDS: the registry and beliefs (persisted in the Store), the
// planner, and the assessment and irrigation decision of a visit. The DDS node and
// `simulate-season` drive this same class.

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "iwm/common/config.hpp"
#include "iwm/common/greenhouse.hpp"
#include "iwm/probe/assessment.hpp"
#include "iwm/probe/history.hpp"
#include "iwm/probe/refit.hpp"
#include "iwm/scheduler/planner.hpp"
#include "iwm/scheduler/store.hpp"
#include "iwm/scheduler/visit.hpp"
#include "iwm/scheduler/container_filter.hpp"
#include "iwm/scheduler/ugv_fleet.hpp"
#include "iwm/scheduler/water_balance.hpp"

namespace iwm::scheduler {

struct SchedulerParams {
  WaterBalanceParams water;
  /// The water balance's process noise learned from the visits (`process_noise.*`); the
  /// configured water.process_noise_mm2_per_day is its prior.
  ProcessNoiseParams process_noise;
  PlannerParams planner;
  VisitParams visit;
  probe::AssessmentParams assessment;
  /// Each container's learned feel/appearance offsets (`assessment.history.*`), persisted in
  /// the store's modality_offsets.
  probe::HistoryParams history;
  /// The greenhouse-wide refit of each texture's lines (`assessment.refit.*`), persisted in the
  /// store's texture_refits.
  probe::RefitParams refit;
  /// Water and sensor biases estimated together per container (`filter.*`), persisted in the
  /// store's container_filters; off: the visit's modalities fused as independent with the
  /// learned offsets (history).
  FilterParams filter;
  /// The greenhouse's climate station and forecast (`climate.*`): where the water balance's
  /// ETo comes from when they publish (fallback: water.eto_mm_per_day).
  ClimateSite climate;
  /// The UGVs the graph's scheduler dispatches to (`fleet.*`): a visit goes to one that
  /// answers; one silent for fleet.ugv_timeout_s is out of the plan until it answers again.
  UgvFleetParams fleet;
  /// The drain gauge (`drainage.*`): whether a refill filled the pot, and the water before it.
  struct Drainage {
    bool enabled = true;
    double threshold_l = 0.01;  ///< drained above this: the pot overflowed
    double sigma_floor_l = 0.005;  ///< the gauge's sigma at least this, l
    /// Relative doubt of the TAW the volumes are converted with (the pot's real field
    /// capacity and depth are not the greenhouse record's exactly).
    double taw_sigma_frac = 0.05;
    /// Added to the next refill per refill in a row that was expected to overflow and did
    /// not (ContainerFilter::missed_overflows), pp of TAW.
    double miss_step_pct = 5.0;
    /// Refill a container none of whose refills has overflowed yet on its visit (below the
    /// irrigation threshold too): the drainage anchors its sensors' biases.
    bool anchor_refill = true;
    /// Learn each modality's real per-visit scatter from the drain-anchored visits (the
    /// spread of a container's errors about their own mean, pooled over the greenhouse) and
    /// never let the filter assume less; from this many degrees of freedom on.
    bool learn_scatter = true;
    int learn_scatter_min_dof = 4;
  } drainage;
  double initial_depletion_raw_frac = 0.5;  ///< belief of a new container: D_r = this x RAW
  double initial_sigma_raw_frac = 0.8;      ///< and its sigma: unknown, so visited first
  double irrigate_above_raw_frac = 0.3;     ///< irrigate when D_r exceeds this x RAW
  /// Refill to field capacity less this many sigma (negative: past it; the excess drains and
  /// the pot is surely full, which anchors the belief and the sensor biases).
  double refill_k_sigma = -1.0;
  double ugv_speed_m_s = 0.5;               ///< for visit durations in the plan
  std::string policy = "planner";           ///< planner | timer | oracle (simulate-season)
  double timer_interval_s = 86400.0;        ///< the timer policy's irrigation interval
  double timer_volume_mm = 0.0;             ///< 0: the timer refills RAW of the plan ET0
};

/// The scheduler's config schema (section `scheduler`); the visit and planner keys and the
/// assessment's (prefix `assessment`, its history `assessment.history`) are in it.
common::Schema scheduler_schema();
SchedulerParams scheduler_params_from(const common::Params& p);

/// Everything a visit produced, as the scheduler records it.
struct VisitRecord {
  probe::Assessment assessment;
  Decision decision;
  double depletion_before_mm = 0;
  double depletion_after_mm = 0;
};

class Scheduler {
 public:
  Scheduler(common::Greenhouse gh, SchedulerParams params, Store& store);
  // The beliefs point at this object's climate record: neither copied nor moved.
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  const common::Greenhouse& greenhouse() const { return gh_; }
  const SchedulerParams& params() const { return params_; }
  Store& store() { return store_; }

  /// Advances every belief to `now_s`.
  void advance(double now_s);
  /// The next container to visit at `now_s`, if any is due.
  std::optional<std::string> due_now(double now_s) const { return due_now(now_s, nullptr); }
  /// The same among the containers `eligible` accepts (a fleet: those whose workstation is
  /// free); null accepts every one.
  std::optional<std::string> due_now(
      double now_s, const std::function<bool(const std::string&)>& eligible) const;
  std::vector<PlannedVisit> plan(double now_s, double horizon_s) const;

  /// A container the queue of visits cannot reach before its belief's mean reaches RAW.
  struct AtRiskVisit {
    std::string container_id;
    /// When its belief's mean reaches RAW (simulated s); for a later round of the horizon, again
    /// after the refills at the deadlines before it.
    double reaches_raw_s = 0;
    double earliest_visit_s = 0;  ///< the earliest the queue could start its visit
  };
  /// Capacity: earliest deadline first over the containers in their slots (an operator's pause
  /// or skip leaves one out), each due when its belief's mean reaches RAW and again one refill
  /// interval (RAW / ETc) later over the next `horizon_s`, visits `period_s` apart from now,
  /// one queue per workstation (`workstation_of`; null: one). One record per container (its
  /// first deadline missed), workstation by workstation; empty when capacity suffices.
  std::vector<AtRiskVisit> at_risk(
      double now_s, double period_s, double horizon_s = 3 * 86400.0,
      const std::function<int(const std::string&)>& workstation_of = nullptr) const;

  /// Assessment and decision for a visit's findings; assimilates the assessment into the
  /// belief and records both. The assessment removes the container's learned feel/appearance
  /// offsets (from its earlier visits), then learns from this visit's measurements and
  /// persists them. Throws std::out_of_range for an unknown container.
  VisitRecord assess_and_decide(const std::string& visit_id, const std::string& container_id,
                                const VisitFindings& f, double now_s);
  /// What record_irrigation did with an executor's report.
  enum class IrrigationIntake {
    Applied,         ///< first "applied" report of a command: the belief took the water in
    Recorded,        ///< another status ("rejected", "failed"), on record, no water
    Duplicate,       ///< the command was applied before: on record once, never counted twice
    UnknownCommand,  ///< no such command was sent (or not for this container): ignored
    BadVolume,       ///< volume not finite, negative or above what was commanded: ignored
  };
  /// An executor's report of an irrigation command. The belief's depletion is lowered once per
  /// command id, persistently (the store says which commands were applied, across restarts),
  /// and only by a finite volume within what was commanded; anything else is refused.
  IrrigationIntake record_irrigation(const IrrigationRow& r);
  /// A canopy the soil-surface service measured at a visit (iwm/soil/canopy): the cover and
  /// height give the container's crop coefficient from now on (CoverKcParams), persistently.
  /// "" when taken; else why not: an unknown container, values out of range, fewer than
  /// `min_views` views (one view sees the plant from above only), or the cover disabled.
  std::string record_canopy(const std::string& container_id, const std::string& request_id,
                            double cover_frac, double height_m, unsigned views, double now_s);
  /// What record_drainage did with a drain gauge's reading.
  enum class DrainageIntake {
    Applied,          ///< the filter took it in (overflowed or not)
    Waiting,          ///< its irrigation is not applied yet: kept until it is
    Duplicate,        ///< this command's drainage was taken in before
    UnknownCommand,   ///< no such irrigation was sent (or not for this container)
    BadValue,         ///< not finite, negative, or more than the irrigation could drain
    Disabled,         ///< drainage.enabled is false: on record, not used
  };
  /// A drain gauge's reading of an irrigation: once per command id, persistently; only for an
  /// irrigation this scheduler sent, with a finite volume within what it applied. One that
  /// comes before its irrigation's "applied" report waits for it.
  DrainageIntake record_drainage(const DrainageRow& d);
  /// Readings refused by record_drainage since start.
  int rejected_drainage_reports() const { return rejected_drainage_reports_; }
  /// The per-visit variance floor each modality has learned from the innovations and the
  /// drain-anchored visits (probe, feel, appearance; pp^2; 0 until enough of either). Rebuilt
  /// from the store on start.
  const std::array<double, 3>& learned_visit_var_pct2() const {
    return params_.filter.visit_var_floor_pct2;
  }
  /// The same for one container, with what its own innovations showed (pp^2).
  std::array<double, 3> learned_visit_var_pct2(const std::string& container_id) const {
    return filter_params_for(container_id).visit_var_floor_pct2;
  }
  /// The water balance's process noise as learned so far (persisted in the store's meta).
  const ProcessNoiseLearner& process_noise() const { return process_noise_; }
  /// What one container's forecast uses: the greenhouse's, or its own when its own revisits
  /// show more (mm^2/day).
  double process_noise_of(const std::string& container_id) const;
  /// The greenhouse-wide refitted texture lines (iwm/probe/refit.hpp).
  const probe::TextureRefits& refits() const { return refits_; }
  /// Reports refused by record_irrigation since start.
  int rejected_irrigation_reports() const { return rejected_irrigation_reports_; }
  void begin_visit(const std::string& visit_id, const std::string& container_id, double now_s);
  /// `counted` false: the visit never had the container (its UGV was lost during the fetch),
  /// so it neither counts as the container's visit nor holds off the next (min_revisit_h).
  void end_visit(const std::string& visit_id, const std::string& container_id, double now_s,
                 const std::string& outcome, const std::string& reason, bool counted = true);
  void set_location(const std::string& container_id, const std::string& location);

  /// An operator's command (iwm/operator/command: the dashboard, a script), validated,
  /// recorded and put into effect like the scheduler's own decisions: "visit" puts the
  /// container first in due_now, "irrigate" too and its visit irrigates the operator's volume
  /// instead of the decision (recorded with both), "pause"/"resume" and "skip" keep a
  /// container from being visited, "pause_schedule"/"resume_schedule" every container. The
  /// answer's status is "accepted" (executed later: a visit), "executed" (in effect now),
  /// "rejected" (the reason says why; recorded, nothing done) or "duplicate" (that id was
  /// taken before: its recorded status, not executed again). Survives a restart (the store's
  /// operator_commands).
  struct OperatorAnswer {
    std::string status;
    std::string reason;
  };
  OperatorAnswer take_operator_command(OperatorRow cmd, double now_s);
  /// Operator commands whose status changed since the last call (a visit ran them, or was
  /// abandoned before it could), for the node to publish.
  std::vector<OperatorRow> take_operator_updates();
  bool schedule_paused() const { return schedule_paused_; }
  /// What keeps a container from its planned visits ("" none): "paused", "skipped until day
  /// D", or "visit requested" (an operator's visit waits).
  std::string operator_hold(const std::string& container_id, double now_s) const;

  const WaterBalance& belief(const std::string& id) const;
  /// A climate station sample / the latest forecast; "" or why it was refused.
  std::string offer_climate(const ClimateObs& o) { return climate_.offer(o); }
  std::string set_climate_forecast(double issued_s, const std::vector<ClimateObs>& hours) {
    return climate_.set_forecast(issued_s, hours);
  }
  const ClimateRecord& climate() const { return climate_; }
  /// The container's learned offsets (as of its last assessed visit).
  const probe::ContainerOffsets& offsets(const std::string& id) const;
  const ContainerRow& row(const std::string& id) const;
  /// Duration of a visit of `id` in the plan (travel at ugv_speed plus service), s.
  double visit_duration_s(const std::string& id) const;
  /// The pace of one visit at a time (one workstation, its UGV held for the trip both ways):
  /// the longest visit_duration_s, at least planner.service_s. at_risk's `period_s` for the
  /// node and `iwm_scheduler plan`.
  double visit_period_s() const;

 private:
  void persist(const std::string& id);
  void persist_refit(common::Texture t);
  common::Greenhouse gh_;
  SchedulerParams params_;
  Store& store_;
  Planner planner_;
  ClimateRecord climate_;  ///< before beliefs_: they point at it
  std::map<std::string, WaterBalance> beliefs_;
  std::map<std::string, probe::ContainerOffsets> offsets_;
  std::map<std::string, ContainerFilter> filters_;
  /// Starts a container's filter from its belief, or moves it as the belief moved since.
  void sync_filter(const std::string& id);
  std::map<std::string, ContainerRow> rows_;
  probe::TextureRefits refits_;
  std::atomic<int> rejected_irrigation_reports_{0};  // read by the health thread
  std::atomic<int> rejected_drainage_reports_{0};
  std::map<std::string, DrainageRow> waiting_drainage_;  // by command id, until "applied"
  // Per container and modality, the errors of the drain-anchored visits (Welford: n, mean,
  // M2), and the mean variance of the anchors themselves: the learned per-visit scatter.
  struct ErrorStats {
    int n = 0;
    double mean = 0.0, m2 = 0.0;
  };
  std::map<std::string, std::array<ErrorStats, 3>> drain_errors_;
  double anchor_var_sum_ = 0.0;
  int anchors_ = 0;
  /// Takes one anchored visit's errors (DrainageRow::error_pct) into the learned scatter.
  void learn_scatter(const DrainageRow& anchored);
  std::map<std::string, std::array<InnovationScatterRow, 3>> innovation_;
  ProcessNoiseLearner process_noise_;                       ///< pooled over the greenhouse
  std::map<std::string, ProcessNoiseLearner> own_process_noise_;  ///< each container's own
  /// Takes one revisit's innovations into the learned process noise: `days` since the
  /// filter last took the water balance's variance, `q_used` the process noise it grew by.
  void learn_process_noise(const common::ContainerSpec& spec, const FilterUpdate& u,
                           double days, double q_used);
  /// Takes one visit's innovations into the container's learned per-visit variances.
  void learn_innovation_scatter(const std::string& container_id, const FilterUpdate& u,
                                double now_s);
  /// The filter's parameters for one container: its per-visit variance floors the larger of
  /// the greenhouse's and what its own innovations showed.
  FilterParams filter_params_for(const std::string& container_id) const;
  void apply_drainage(const DrainageRow& d, const IrrigationRow& sent);
  // Operator commands in effect (rebuilt from the store on start).
  bool schedule_paused_ = false;
  std::set<std::string> paused_;
  std::map<std::string, double> skip_until_s_;
  std::vector<OperatorRow> operator_visits_;  ///< visit / irrigate, in the order taken
  std::vector<OperatorRow> operator_updates_;
  void load_operator_commands();
  /// The operator's visit waiting for this container, if any (irrigate before visit).
  const OperatorRow* operator_visit_for(const std::string& container_id) const;
  /// Applies a waiting "irrigate" to a visit's decision (in assess_and_decide).
  void apply_operator_irrigation(const std::string& visit_id, const std::string& container_id,
                                 Decision& d);
  void operator_visit_started(const std::string& visit_id, const std::string& container_id);
  void operator_visit_ended(const std::string& visit_id, const std::string& outcome,
                            const std::string& reason);
  bool operator_blocked(const std::string& container_id, double now_s) const;
};

const char* to_string(Scheduler::IrrigationIntake i);
const char* to_string(Scheduler::DrainageIntake i);

}  // namespace iwm::scheduler
