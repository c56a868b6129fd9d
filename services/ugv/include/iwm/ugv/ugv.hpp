#pragma once
// The UGV: a mission state machine (FETCH slot -> workstation, RETURN workstation -> slot,
// IRRIGATE a carried container) in front of a backend that moves the vehicle. The simulated
// backend drives the greenhouse layout at a configured speed with injectable failures; a real
// UGV implements UgvBackend. Every mission / irrigation command id is executed at most once:
// a repeated id returns its recorded status. Malformed missions are refused with a reason.
// Pure: no DDS. Time: simulated seconds passed to step().

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "iwm/common/config.hpp"
#include "iwm/common/greenhouse.hpp"
#include "iwm/common/ledger.hpp"

namespace iwm::ugv {

enum class MissionType { Fetch, Return, Irrigate };
enum class MissionState { Accepted, Active, Succeeded, Failed, Rejected };
const char* mission_type_name(MissionType t);    ///< "FETCH", "RETURN", "IRRIGATE"
const char* mission_state_name(MissionState s);  ///< "ACCEPTED", ...

struct Mission {
  std::string id;
  MissionType type = MissionType::Fetch;
  std::string container_id;
  std::string slot;       ///< FETCH: where it is (empty: its registry slot); RETURN: where to
                          ///< put it (empty: the slot it was fetched from)
  double volume_l = 0.0;  ///< IRRIGATE only, litres
};

/// What the UgvStatus topic carries.
struct Status {
  std::string ugv_id;
  std::string mission_id;  ///< "" before the first mission
  MissionType mission_type = MissionType::Fetch;
  MissionState mission_state = MissionState::Succeeded;
  std::string reason;     ///< why it was rejected or failed
  std::string location;   ///< "home", "workstation", a slot name, or "in_transit"
  std::string carrying;   ///< container ids, comma-separated, or ""
  double progress = 0.0;  ///< 0-1 of the current mission
  double odometry_m = 0.0;
};

/// What the IrrigationEvent topic carries. status: "applied", "rejected", "failed".
struct IrrigationEvent {
  std::string command_id;
  std::string container_id;
  std::string status;
  std::string reason;
  double volume_l = 0.0;
};

struct FailureParams {
  std::uint64_t seed = 1;
  double blocked_probability = 0.0;     ///< chance that a FETCH/RETURN finds its path blocked
  std::set<std::string> blocked_slots;  ///< paths to these slots are always blocked
  double stall_probability = 0.0;       ///< chance that a mission stalls until it times out
};

enum class PathMetric { Manhattan, Euclidean };
enum class IrrigationMode {
  Carried,      ///< the container must be on the UGV (anywhere)
  Workstation,  ///< the container must be on the UGV at the workstation
  Any           ///< any known container (a fixed drip line; no transport needed)
};

struct UgvParams {
  std::string backend = "sim";  ///< the vehicle (make_ugv_backend)
  std::string ugv_id = "ugv1";
  double speed_m_per_s = 0.5;
  double handling_s = 15.0;  ///< to pick up or put down a container
  PathMetric path = PathMetric::Manhattan;
  int capacity = 1;                  ///< containers carried at once
  double mission_timeout_s = 900.0;  ///< a mission still running after this fails
  int queue_limit = 8;               ///< missions waiting behind the active one
  IrrigationMode irrigation_mode = IrrigationMode::Carried;
  double pump_l_per_min = 2.0;
  double max_volume_l = 5.0;
  FailureParams failures;
};

/// Schema of section `ugv` (defaults equal config/sections/ugv.yaml), and the conversion.
const common::Schema& ugv_schema();
UgvParams ugv_params_from(const common::Params& p);
class UgvBackend;
/// The vehicle `params.backend` names, starting at the layout's UGV home; std::runtime_error
/// with the reason when this build has no such backend.
std::unique_ptr<UgvBackend> make_ugv_backend(const common::Greenhouse& gh,
                                             const UgvParams& params);
/// Adapter timing from the same section.
struct UgvServiceParams {
  double time_scale = 10.0;  ///< simulated seconds per wall second for mission execution
  double wall_period_s = 0.02;
  double status_rate_hz = 4.0;  ///< periodic UgvStatus besides every change
  common::LedgerOptions state{":memory:"};  ///< the command ledger (state.*; config default auto)
};
UgvServiceParams ugv_service_params_from(const common::Params& p);

/// Travel distance between two points under `metric`, m.
double path_length(const Eigen::Vector2d& a, const Eigen::Vector2d& b, PathMetric metric);
/// Point at distance s along the path a -> b (Manhattan: x first, then y).
Eigen::Vector2d point_along(const Eigen::Vector2d& a, const Eigen::Vector2d& b, PathMetric metric,
                            double s);

/// One motion or handling step the backend executes.
struct Segment {
  enum class Kind { Drive, Handle, Pump } kind = Kind::Drive;
  Eigen::Vector2d from{0.0, 0.0};
  Eigen::Vector2d to{0.0, 0.0};
  double duration_s = 0.0;
};

/// What a backend reports after a step.
enum class BackendResult { Running, Done, Blocked, Stalled };

/// The vehicle. The simulated one follows the segments in time; a real one drives.
class UgvBackend {
 public:
  virtual ~UgvBackend() = default;
  /// Starts executing `segments` (replacing any) from the current position. `mission_id`
  /// keys the injected failures.
  virtual void start(const std::string& mission_id, const std::vector<Segment>& segments,
                     const std::string& target_slot) = 0;
  /// Advances by dt simulated seconds.
  virtual BackendResult step(double dt_s) = 0;
  /// Drives straight back to where the current plan started (after a block or stall).
  virtual void abort_to_start() = 0;
  /// 0-1 of the current plan's time.
  virtual double progress() const = 0;
  virtual Eigen::Vector2d position() const = 0;
  virtual double odometry_m() const = 0;
  /// After a restart of the service, before any mission: where the vehicle was when its last
  /// mission ended. The simulated backend takes it as its position; a real one knows its own
  /// (localisation) and may ignore it.
  virtual void restore_position(const Eigen::Vector2d& p, double odometry_m) = 0;
};

/// Simulated backend: exact kinematics along the segments, seeded failures.
class SimulatedBackend final : public UgvBackend {
 public:
  SimulatedBackend(Eigen::Vector2d start, PathMetric metric, double speed_m_per_s,
                   FailureParams failures);
  void start(const std::string& mission_id, const std::vector<Segment>& segments,
             const std::string& target_slot) override;
  BackendResult step(double dt_s) override;
  void abort_to_start() override;
  double progress() const override;
  Eigen::Vector2d position() const override { return position_; }
  double odometry_m() const override { return odometry_m_; }
  void restore_position(const Eigen::Vector2d& p, double odometry_m) override {
    position_ = p;
    odometry_m_ = odometry_m;
  }

 private:
  double draw();
  PathMetric metric_;
  double speed_;
  FailureParams failures_;
  std::mt19937_64 rng_;
  Eigen::Vector2d position_;
  Eigen::Vector2d plan_start_{0.0, 0.0};
  std::vector<Segment> segments_;
  std::size_t segment_ = 0;
  double segment_t_ = 0.0;
  double total_s_ = 0.0;
  double elapsed_s_ = 0.0;
  double odometry_m_ = 0.0;
  bool blocked_ = false;
  bool stalled_ = false;
  double block_at_s_ = 0.0;  ///< plan time at which the block is detected
};

/// The mission state machine.
class UgvCore {
 public:
  /// The UGV starts at layout.ugv_home, empty, every container in its registry slot.
  UgvCore(const common::Greenhouse& gh, UgvParams params, std::unique_ptr<UgvBackend> backend);

  /// Submits a mission. A malformed one (empty id, unknown container or slot, NaN/negative or
  /// too large volume, full queue) is Rejected at once; a repeated id returns its recorded
  /// status and `duplicate` = true (nothing is executed); otherwise Accepted and queued.
  /// The core keeps the last 256 ended missions; repeats beyond that (and across restarts)
  /// are the adapter's command ledger's to answer.
  /// State-dependent checks (FETCH while full, RETURN of a container not carried, irrigation
  /// of a container not carried) run when the mission starts and reject it then.
  struct Submitted {
    Status status;
    bool duplicate = false;
  };
  Submitted submit(const Mission& m);

  /// Submits an irrigation command (IrrigationCommand topic): queued like an IRRIGATE mission.
  /// Returns an event now for a malformed command ("rejected") or a duplicate (the recorded
  /// event, `duplicate` = true); nullopt when accepted (the event comes from step()).
  struct IrrigationSubmitted {
    std::optional<IrrigationEvent> event;
    bool duplicate = false;
  };
  IrrigationSubmitted submit_irrigation(const std::string& command_id,
                                        const std::string& container_id, double volume_l);

  /// Advances the state machine and the backend by dt simulated seconds.
  void step(double dt_s);

  /// Status changes since the last call (every state transition, in order).
  std::vector<Status> take_status_changes();
  /// Irrigation events (applied / rejected / failed) since the last call, from missions and
  /// commands; the sim adds "applied" volumes to the world.
  std::vector<IrrigationEvent> take_irrigation_events();

  /// Current status (of the active mission, else the last one).
  Status status() const;
  bool busy() const { return active_.has_value() || !queue_.empty(); }
  const std::vector<std::string>& carrying() const { return carrying_; }
  /// Where a container is: a slot name, "ugv".
  std::string container_location(const std::string& id) const;
  /// The recorded status of mission `id`, nullopt when unknown.
  std::optional<Status> mission_status(const std::string& id) const;
  double odometry_m() const { return backend_->odometry_m(); }
  const UgvParams& params() const { return params_; }

  /// What the vehicle physically is (where, what it carries, where every container is): kept
  /// by the adapter after each mission's end so that a restarted service goes on from there
  /// instead of believing itself empty at home.
  struct Where {
    std::string place = "home";  ///< "home", "workstation" or a slot
    std::vector<std::string> carrying;
    std::map<std::string, std::string> location;      ///< container -> slot or "ugv"
    std::map<std::string, std::string> fetched_from;  ///< container -> slot
    double odometry_m = 0.0;
  };
  Where where() const;
  /// Restores `w` (before any mission). Returns why not when it does not fit this greenhouse
  /// (unknown place or container, more carried than the capacity); nothing changes then.
  std::optional<std::string> restore(const Where& w);

  /// Time the UGV needs for `m` from its current position if nothing fails, s.
  double estimate_duration_s(const Mission& m) const;

 private:
  struct Record {
    std::string id;  ///< as submitted (commands are keyed "cmd:<id>" internally)
    MissionType type = MissionType::Fetch;
    MissionState state = MissionState::Accepted;
    std::string reason;
    double progress = 0.0;
    bool from_command = false;  ///< an IrrigationCommand rather than a UgvMission
    std::string container_id;
    double volume_l = 0.0;
  };
  std::optional<std::string> validate_static(const Mission& m) const;
  std::optional<std::string> validate_start(const Mission& m) const;
  std::optional<std::string> check_volume(double volume_l) const;
  std::vector<Segment> plan(const Mission& m, std::string* target_slot) const;
  void start_next();
  void finish(MissionState state, const std::string& reason);
  void record(const std::string& key, MissionState state, const std::string& reason,
              double progress);
  Status status_of(const std::string& key) const;
  Eigen::Vector2d slot_position(const std::string& slot) const;
  std::string location_name() const;

  common::Greenhouse gh_;
  UgvParams params_;
  std::unique_ptr<UgvBackend> backend_;
  std::map<std::string, Record> records_;
  struct Job {
    Mission mission;
    bool from_command = false;
    std::string key() const { return (from_command ? "cmd:" : "") + mission.id; }
  };
  std::deque<Job> queue_;
  std::optional<Job> active_;
  bool aborting_ = false;
  std::string abort_reason_;
  std::string active_target_slot_;
  double active_elapsed_s_ = 0.0;
  std::string last_key_;
  std::vector<std::string> carrying_;
  std::map<std::string, std::string> location_;      ///< container -> slot or "ugv"
  std::map<std::string, std::string> fetched_from_;  ///< container -> slot it was fetched from
  std::string place_;                                ///< "home", "workstation", a slot name
  std::vector<Status> changes_;
  std::vector<IrrigationEvent> events_;
  std::map<std::string, IrrigationEvent> command_events_;
  static constexpr std::size_t kKeptRecords = 256;
  std::deque<std::string> finished_order_;  ///< ended missions, oldest first (bounded)
};

}  // namespace iwm::ugv
