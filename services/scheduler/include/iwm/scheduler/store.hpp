#pragma once
// Everything the scheduler acknowledges, in SQLite: the container registry and belief, visits,
// every measurement, assessment, decision, mission and irrigation. WAL mode with synchronous
// FULL, so a row that was committed survives a crash of any process; the schema is versioned
// (table meta) and migrated forward on open. Pure: no DDS.

#include <sqlite3.h>

#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "iwm/common/greenhouse.hpp"
#include "iwm/scheduler/water_balance.hpp"

namespace iwm::scheduler {

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ContainerRow {
  std::string id;
  std::string slot;
  std::string texture;
  std::string location = "slot";
  WaterState water;
  double last_visit_s = -1.0;   ///< simulated time, -1: never
  double last_irrigation_l = 0.0;
  int visits = 0;
};

struct VisitRow {
  std::string id;
  std::string container_id;
  double started_s = 0;
  double ended_s = -1;
  std::string status;  ///< "running", "completed", "failed", "abandoned"
  std::string reason;
};

struct AssessmentRow {
  std::string visit_id;
  std::string container_id;
  double time_s = 0;
  double available_water_pct = 0;
  std::string band;
  double confidence = 0;
  std::string detail_json;
};

struct IrrigationRow {
  std::string command_id;
  std::string visit_id;
  std::string container_id;
  double volume_l = 0;
  std::string status;  ///< "commanded", "applied", "rejected", "failed"
  std::string reason;
  double time_s = 0;
};

/// The drain gauge's reading of one applied irrigation.
struct DrainageRow {
  std::string command_id;
  std::string container_id;
  double drained_l = 0;
  double sigma_l = 0;
  bool overflowed = false;  ///< above the scheduler's threshold: the pot was filled
  double time_s = 0;
  /// An overflow anchors the visit before it: the anchor's sigma and each modality's error
  /// against it (probe, feel, appearance: the filter's order; pp of TAW; NaN: not measured or not anchored).
  /// Kept so that the scatter learned from them survives a restart.
  double anchor_sigma_pct = std::numeric_limits<double>::quiet_NaN();
  std::array<double, 3> error_pct{std::numeric_limits<double>::quiet_NaN(),
                                  std::numeric_limits<double>::quiet_NaN(),
                                  std::numeric_limits<double>::quiet_NaN()};
};

/// One container's and modality's learned per-visit scatter (Scheduler): the exponentially
/// and inverse-variance weighted sum of nu^2 - H P H^T over its visits, the weight, the visits.
struct InnovationScatterRow {
  std::string container_id;
  int modality = 0;  ///< probe 0, feel 1, appearance 2
  int n = 0;
  double weight = 0;
  double sum = 0;
  double time_s = 0;
};

/// An operator's command (the dashboard, a script) and what became of it (schema version 6).
struct OperatorRow {
  std::string command_id;
  std::string action;  ///< visit, irrigate, pause, resume, skip, pause_schedule, resume_schedule
  std::string container_id;  ///< "" for the schedule's actions
  double volume_l = 0;       ///< irrigate: the operator's volume
  double hours = 0;          ///< skip: how long
  std::string source;        ///< who sent it
  std::string status;        ///< "accepted", "executed", "rejected"
  std::string reason;
  double time_s = 0;         ///< when it was taken (the scheduler's clock)
  std::string visit_id;      ///< visit / irrigate: the visit that executed it
};

struct MissionRow {
  std::string id;
  std::string visit_id;
  std::string type;   ///< "fetch", "return"
  std::string state;  ///< "sent", "active", "succeeded", "failed", "rejected"
  std::string reason;
};

struct DecisionRow {
  std::string visit_id;
  double time_s = 0;
  bool irrigate = false;
  double volume_l = 0;
  std::string reason;
};

/// A container's learned offset of one modality (iwm/probe/history.hpp's OffsetState), so a
/// restart keeps what its visits taught (schema version 2).
struct OffsetRow {
  std::string container_id;
  std::string modality;  ///< "feel", "appearance"
  double offset_pct = 0;
  double variance_pct2 = -1;  ///< < 0: never updated
  int updates = 0;
  double time_s = 0;
  double scatter_ratio_sum = 0;
};

/// A texture's refitted feel or appearance line (iwm/probe/refit.hpp, information form).
struct RefitRow {
  std::string texture;
  std::string modality;  ///< "feel", "appearance"
  double j00 = 0, j01 = 0, j11 = 0, h0 = 0, h1 = 0;
  int updates = 0;
  double residual2_sum = 0, anchor2_sum = 0, time_s = 0;
};

/// A container's learned scale of its evapotranspiration (the water balance's bias).
struct EtScaleRow {
  std::string container_id;
  double scale = 1.0;
  double variance = 0.0;
  int updates = 0;
  double time_s = 0;
};

/// The newest canopy measured for a container (its crop coefficient's source).
struct CanopyRow {
  std::string container_id;
  std::string request_id;
  double cover_frac = 0;
  double height_m = 0;
  double kc = 0;
  double time_s = 0;
};

class Store {
 public:
  /// 1: the registry, visits, measurements, assessments, decisions, missions, irrigations,
  /// water log. 2: + modality_offsets (the assessment's per-container history offsets).
  static constexpr int kSchemaVersion = 8;

  /// Opens (creating when needed) the database at `path` (":memory:" for tests).
  explicit Store(const std::string& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  int schema_version() const;
  /// Random tag of this database ("i" + 8 hex digits), made when the database is created:
  /// part of every command id, so ids never repeat across databases.
  std::string instance_tag() const;
  /// A value of the meta table (empty optional when absent) and its writer, for small
  /// greenhouse-wide state (the learned process noise); the reserved keys schema_version and
  /// instance are refused.
  std::optional<std::string> meta(const std::string& key) const;
  void set_meta(const std::string& key, const std::string& value);
  /// Whether the database takes a write now (a full disk, a file system remounted read-only,
  /// a lock held elsewhere say no): one small write in its own transaction, rolled back on
  /// failure. Never throws.
  bool writable();

  /// Adds containers not yet known with their initial belief; existing rows are kept (a
  /// restart resumes from the database). Returns how many were added.
  int register_containers(const common::Greenhouse& g, const WaterState& initial);
  std::vector<ContainerRow> containers() const;
  std::optional<ContainerRow> container(const std::string& id) const;
  void save_container(const ContainerRow& row);

  void begin_visit(const VisitRow& v);
  void end_visit(const std::string& visit_id, double ended_s, const std::string& status,
                 const std::string& reason);
  std::vector<VisitRow> visits(const std::string& container_id = "") const;
  /// Visits still "running" (interrupted by a crash).
  std::vector<VisitRow> unfinished_visits() const;
  /// The UGV a visit was dispatched to (a fleet member's ugv_id); none for visits recorded
  /// before schema v8.
  void set_visit_ugv(const std::string& visit_id, const std::string& ugv_id);
  std::optional<std::string> visit_ugv(const std::string& visit_id) const;

  /// kind: "soil_surface", "sample", "probe"; payload is JSON.
  void add_measurement(const std::string& visit_id, const std::string& kind,
                       const std::string& request_id, const std::string& status,
                       double time_s, const std::string& payload_json);
  int count_measurements(const std::string& visit_id, const std::string& kind) const;
  struct Measurement {
    std::string visit_id, kind, request_id, status;
    double time_s = 0.0;
    std::string payload_json;
  };
  /// The measurements of one visit in the order they arrived.
  std::vector<Measurement> measurements(const std::string& visit_id) const;
  void add_assessment(const AssessmentRow& a);
  std::vector<AssessmentRow> assessments(const std::string& container_id) const;
  void add_decision(const std::string& visit_id, const std::string& container_id, double time_s,
                    bool irrigate, double volume_l, double depletion_mm, const std::string& reason);

  /// Missions and commands are written before they are sent, with their state updated as the
  /// executor reports it.
  void upsert_mission(const std::string& id, const std::string& visit_id, const std::string& type,
                      const std::string& container_id, const std::string& state,
                      const std::string& reason);
  /// Missions of one visit in the order they were first sent.
  std::vector<MissionRow> missions(const std::string& visit_id) const;
  /// The (last) irrigation decision of a visit, if one was taken.
  std::optional<DecisionRow> decision(const std::string& visit_id) const;
  void upsert_irrigation(const IrrigationRow& r);
  /// The irrigation command of this id, if it was ever sent.
  std::optional<IrrigationRow> irrigation(const std::string& command_id) const;
  /// Records a drainage reading once per command id: false when one was recorded before.
  bool add_drainage(const DrainageRow& d);
  std::optional<DrainageRow> drainage(const std::string& command_id) const;
  /// Records what an overflow anchored (DrainageRow::anchor_sigma_pct, error_pct).
  void set_drainage_anchor(const DrainageRow& d);
  void save_innovation_scatter(const InnovationScatterRow& r);
  std::vector<InnovationScatterRow> innovation_scatter() const;
  /// Every anchored drainage, oldest first.
  std::vector<DrainageRow> drainage_anchors() const;
  std::vector<IrrigationRow> visit_irrigations(const std::string& visit_id) const;
  std::vector<IrrigationRow> irrigations(const std::string& container_id = "") const;
  /// Sum of applied litres.
  double applied_litres() const;

  /// Records an operator command once per id: false when that id was recorded before.
  bool add_operator_command(const OperatorRow& r);
  /// Updates a recorded command's status, reason and visit.
  void update_operator_command(const std::string& command_id, const std::string& status,
                               const std::string& reason, const std::string& visit_id);
  std::optional<OperatorRow> operator_command(const std::string& command_id) const;
  /// Every operator command in the order taken (container_id "" : all).
  std::vector<OperatorRow> operator_commands(const std::string& container_id = "") const;

  /// Inserts or replaces the row of (container_id, modality).
  void save_offset(const OffsetRow& r);
  /// The learned offsets of one container (none before its first assessed visit).
  std::vector<OffsetRow> offsets(const std::string& container_id) const;

  void save_refit(const RefitRow& r);
  std::vector<RefitRow> refits() const;
  /// Inserts or replaces the container's canopy row.
  void save_canopy(const CanopyRow& r);
  std::optional<CanopyRow> canopy(const std::string& container_id) const;
  void save_et_scale(const EtScaleRow& r);
  std::optional<EtScaleRow> et_scale(const std::string& container_id) const;
  /// A container's filter state (ContainerFilter::to_json), none before its first visit.
  void save_filter(const std::string& container_id, const std::string& state, double time_s);
  std::optional<std::string> filter(const std::string& container_id) const;

  /// The belief over time, for the report's plots.
  struct WaterSample {
    double time_s;
    double depletion_mm;
    double sigma_mm;
  };
  void add_water_sample(const std::string& container_id, const WaterSample& w);
  std::vector<WaterSample> water_samples(const std::string& container_id) const;

 private:
  void exec(const std::string& sql) const;
  void migrate();
  sqlite3* db_ = nullptr;

 public:
  struct Statements;  ///< the prepared statements (store.cpp)

 private:
  std::unique_ptr<Statements> stmts_;
};

}  // namespace iwm::scheduler
