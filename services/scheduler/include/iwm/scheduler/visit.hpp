#pragma once
// One container visit as a state machine, free of DDS: events from the graph go in, commands
// for the graph come out. Every command carries a fresh id derived from the visit id and the
// attempt, so a repeat is recognisable by its executor and never runs twice.
//
//   fetch -> capture -> sample (probe read while the arm holds) -> assess & decide
//         -> irrigate (when decided) -> return -> done
//
// Timeouts and retries per step; when something cannot be done the visit abandons safely:
// a container at the workstation is always returned before the visit ends.

#include <Eigen/Core>

#include <functional>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "iwm/common/greenhouse.hpp"

namespace iwm::scheduler {

enum class MissionKind { Fetch, Return, Irrigate };
enum class MissionOutcome { Accepted, Active, Succeeded, Failed, Rejected };

// ---- commands (visit -> graph)
struct MissionCommand {
  std::string mission_id;
  MissionKind kind;
  std::string container_id;
  std::string slot;
  double volume_l = 0;
};
struct CaptureCommand {
  std::string request_id;
  std::string container_id;
  int frames = 1;
  double pot_height_m = 0;
  double pot_top_diameter_m = 0;
  int views = 1;  ///< K > 1: the camera takes K views through the arm (one SoilSurface for all)
};
struct SampleCommand {
  std::string request_id;
  std::string container_id;
  Eigen::Vector3d target;   ///< base frame, m
  Eigen::Vector3d normal;
  double force_n = 0;
  double max_depth_m = 0;
  double hold_s = 0;
  double approach_yaw_rad = 0;  ///< flange yaw while probing (the soil surface's)
};
struct ProbeCommand {
  std::string request_id;
  std::string container_id;
  double insertion_depth_m = 0;
  double window_s = 0;
};
struct IrrigateCommand {
  std::string command_id;
  std::string container_id;
  double volume_l = 0;
};
using Command =
    std::variant<MissionCommand, CaptureCommand, SampleCommand, ProbeCommand, IrrigateCommand>;

// ---- events (graph -> visit)
struct MissionEvent {
  std::string mission_id;
  MissionOutcome outcome;
  std::string reason;
};
struct SurfaceEvent {
  std::string request_id;
  std::string status;  ///< "ok" or the reason class
  std::string reason;
  Eigen::Vector3d center{0, 0, 0};
  Eigen::Vector3d target{0, 0, 0};
  Eigen::Vector3d normal{0, 0, 1};
  double lightness = 0;        ///< CIELAB L* of the soil, 0 when not seen
  double chroma = 0;
  double reference_lightness = 0;
  unsigned soil_pixels = 0;
  unsigned inliers = 0;
  double approach_yaw_rad = 0;  ///< flange yaw the probe path was found clear with
};
struct HoldEvent {  ///< the arm is holding at the set force
  std::string request_id;
  double depth_m = 0;
};
struct SampleEvent {
  std::string request_id;
  std::string status;  ///< "ok", "rigid_obstacle", ...
  std::string reason;
  double final_force_n = 0;
  double peak_force_n = 0;
  double depth_m = 0;
  double compliance_m_per_n = 0;
  double soil_compliance_m_per_n = 0;
  double settling_time_s = 0;
};
struct ProbeEvent {
  std::string request_id;
  std::string quality;  ///< "ok", "not_inserted", ...
  std::string reason;
  double vwc = 0;
  double vwc_std = 0;
  double raw = 0;
  double resistance_ohm = 0;
  double temperature_c = 0;  ///< soil temperature the probe compensated with, degC
  bool temperature_measured = false;  ///< from the probe's thermistor
};
struct IrrigationEvent {
  std::string command_id;
  std::string status;  ///< "applied", "rejected", "failed"
  std::string reason;
  double volume_l = 0;
};
using Event =
    std::variant<MissionEvent, SurfaceEvent, HoldEvent, SampleEvent, ProbeEvent, IrrigationEvent>;

/// What the visit learnt, handed to the decision function.
struct VisitFindings {
  std::optional<SurfaceEvent> surface;
  std::optional<SampleEvent> sample;
  std::optional<ProbeEvent> probe;
};

/// The scheduler's decision after the measurements: litres to apply (0: none).
struct Decision {
  double volume_l = 0;
  std::string reason;
};

struct VisitParams {
  double mission_timeout_s = 120;
  double capture_timeout_s = 20;
  double sample_timeout_s = 60;
  double probe_timeout_s = 20;
  double irrigation_timeout_s = 60;
  int capture_attempts = 3;
  int sample_attempts = 2;
  int mission_attempts = 2;
  double force_n = 10.0;
  double max_depth_m = 0.06;
  double hold_s = 2.0;
  double probe_window_s = 1.0;
  int frames = 1;
  int views = 3;  ///< views per capture (issue 13): the observation pose and K-1 others
};

enum class VisitStep { Fetch, Capture, Sample, Decide, Irrigate, Return, Done };
const char* step_name(VisitStep s);

/// Where an interrupted visit goes on after a restart of the scheduler, worked out from what
/// its database says was sent and confirmed (resume_point()).
struct ResumePoint {
  /// Fetch, Capture, Irrigate or Return to go on; Done when nothing is left to do.
  VisitStep step = VisitStep::Fetch;
  /// A command that was sent but never confirmed, re-sent with its own id so an executor that
  /// ran it answers from its record instead of running it again ("" : a new command).
  std::string resend_id;
  double volume_l = 0;              ///< Irrigate: the litres decided
  double irrigated_l = 0;           ///< what the record has as applied already
  bool decided = false;             ///< the visit had taken its decision
  std::string outcome;              ///< Done: "completed" or "abandoned"
  std::string why;                  ///< for the log
};

/// What the store knows of one visit, in the order things were sent.
struct VisitRecordSummary {
  struct Mission {
    std::string id;
    std::string type;   ///< "fetch" or "return"
    std::string state;  ///< "sent", "active", "succeeded", "failed", "rejected"
  };
  struct Irrigation {
    std::string id;
    std::string status;  ///< "commanded", "applied", "rejected", "failed"
    double volume_l = 0;
  };
  std::vector<Mission> missions;
  std::vector<Irrigation> irrigations;
  std::optional<double> decided_volume_l;  ///< the decision, when one was taken (0: none)
  bool at_workstation = false;             ///< the container's recorded location
};

/// The resume point of an interrupted visit. Never repeats an action that was confirmed, and
/// re-sends (same id) one that was sent but not confirmed.
ResumePoint resume_point(const VisitRecordSummary& r);

/// Progress notes for the log and the console ("fetch: mission ... succeeded").
struct VisitNote {
  VisitStep step;
  std::string text;
  bool failure = false;
};

class Visit {
 public:
  using Decider = std::function<Decision(const VisitFindings&)>;

  Visit(std::string visit_id, common::ContainerSpec container, VisitParams params, Decider decide);

  /// Commands to start the visit (the fetch mission).
  std::vector<Command> start(double now_s);
  /// Commands to go on with an interrupted visit of the same id from `p` (after a restart, or
  /// what `after` says interrupted it). New commands get ids tagged "r<generation>." so they
  /// never collide with the ones sent before the interruption. `p.step` must not be Done.
  std::vector<Command> resume(const ResumePoint& p, int generation, double now_s,
                              const std::string& after = "a restart");
  /// Tags every new command id with `tag` (the database's instance tag, Store::instance_tag):
  /// "<visit>/[r<generation>.]<tag>.<what>-<n>". Empty: no tag.
  void set_instance_tag(std::string tag) { instance_tag_ = tag.empty() ? tag : tag + "."; }
  /// Feeds one event; returns the commands it causes. Events of other visits or stale
  /// attempts are ignored.
  std::vector<Command> on_event(const Event& e, double now_s);
  /// Checks the deadline of the current step (wall seconds); returns retries or the next
  /// commands of a safe abandonment.
  std::vector<Command> on_tick(double now_s);

  /// The visit's UGV stopped answering during the fetch. A UGV reports a container as carried
  /// only once its fetch ended, so the container is still in its slot: the visit fails with
  /// `why` (nothing more is sent) and the container can be fetched by another UGV. Only
  /// during Fetch (std::logic_error otherwise: past it the container is on that UGV).
  void lose_vehicle(const std::string& why);

  /// lose_vehicle() ended it.
  bool vehicle_lost() const { return vehicle_lost_; }

  VisitStep step() const { return step_; }
  bool finished() const { return step_ == VisitStep::Done; }
  /// "completed", "abandoned" (container returned without a full sample) or "failed"
  /// (container could not be brought back, or never came).
  const std::string& outcome() const { return outcome_; }
  const std::string& outcome_reason() const { return outcome_reason_; }
  const VisitFindings& findings() const { return findings_; }
  const std::optional<Decision>& decision() const { return decision_; }
  double irrigated_l() const { return irrigated_l_; }
  const std::string& id() const { return id_; }
  /// Id of the outstanding request of the current step ("" when none).
  const std::string& pending_id() const { return pending_id_; }
  const common::ContainerSpec& container() const { return container_; }
  /// Notes since the last call.
  std::vector<VisitNote> take_notes();

 private:
  std::vector<Command> enter(VisitStep s, double now_s);
  std::vector<Command> retry_or_abandon(const std::string& why, double now_s);
  std::vector<Command> abandon(const std::string& why, double now_s);
  std::vector<Command> after_sample(double now_s);
  std::string next_id(const char* what);
  void note(const std::string& text, bool failure = false);

  std::string id_;
  common::ContainerSpec container_;
  VisitParams params_;
  Decider decide_;

  VisitStep step_ = VisitStep::Fetch;
  int attempt_ = 0;          ///< attempts of the current step
  int serial_ = 0;           ///< for ids
  std::string id_tag_;       ///< "" or "r<generation>." after a resume
  std::string instance_tag_;  ///< "" or "<instance>." (set_instance_tag)
  double deadline_s_ = 0;
  std::string pending_id_;   ///< id of the outstanding request of the current step
  std::string probe_id_;     ///< outstanding probe request (during Sample)
  bool probe_done_ = false;
  bool at_workstation_ = false;
  bool abandoning_ = false;
  bool vehicle_lost_ = false;

  VisitFindings findings_;
  std::optional<Decision> decision_;
  double irrigated_l_ = 0;
  std::string outcome_;
  std::string outcome_reason_;
  std::vector<VisitNote> notes_;
};

}  // namespace iwm::scheduler
