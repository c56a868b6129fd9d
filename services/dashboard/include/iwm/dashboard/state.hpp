#pragma once
// What the dashboard knows of the greenhouse now, from the graph's topics (the adapter fills
// it from DDS; tests fill it directly): containers, their last assessment, the plan, every
// service's health, the UGVs, irrigation and operator events; and the stream of changes that
// open pages follow live (server-sent events). Pure: no DDS, no HTTP. Thread-safe.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace iwm::dashboard {

/// One container as the scheduler last published it (ContainerStatus).
struct ContainerLive {
  std::string id, slot, texture, location;
  double depletion_mm = 0, sigma_mm = 0, taw_mm = 0, raw_mm = 0, available_water_pct = 0;
  double last_visit_s = -1, next_due_s = -1, last_irrigation_l = 0;
  int visits = 0;
  std::string operator_hold;
  double stamp_s = 0;  ///< the scheduler's clock when it was published
};

/// One modality's estimate in an assessment.
struct ModalityLive {
  std::string modality;
  bool valid = false;
  double available_water_pct = 0, sigma_pct = 0;
};

/// A container's latest assessment (SoilAssessment).
struct AssessmentLive {
  std::string container_id, visit_id, band;
  double time_s = 0, available_water_pct = 0, sigma_pct = 0, confidence = 0;
  std::vector<ModalityLive> modalities;
};

/// The world's truth of a container (simulation only: iwm/sim/truth).
struct TruthLive {
  std::string container_id;
  double time_s = 0, available_water_pct = 0;
};

struct PlannedLive {
  std::string container_id, reason;
  double due_s = 0;
};

/// One service's health sample, with the wall time it arrived.
struct HealthLive {
  std::string service, host, state, detail;
  unsigned long pid = 0;
  double uptime_s = 0, loop_time_ms = 0;
  std::uint64_t rejects = 0, resident_memory_bytes = 0;
  std::vector<std::string> unmatched_peers;
  std::chrono::system_clock::time_point received;
};

struct UgvLive {
  std::string ugv_id, mission_id, mission_state, location, carrying, reason;
  double progress = 0, odometry_m = 0;
};

/// An irrigation's outcome (IrrigationEvent) or an operator command's answer (OperatorEvent).
struct EventLive {
  std::string kind;  ///< "irrigation", "operator"
  std::string id, container_id, status, reason, action;
  double volume_l = 0;
  double time_s = 0;
};

/// A change, as open pages receive it: its sequence number, type and JSON payload.
struct Change {
  std::uint64_t seq = 0;
  std::string type;  ///< "status", "assessment", "plan", "health", "ugv", "event", "truth"
  std::string data;  ///< JSON
};

class LiveState {
 public:
  /// A service whose last heartbeat is older than this is shown as silent.
  explicit LiveState(std::chrono::seconds silent_after = std::chrono::seconds(5));

  void on_status(const ContainerLive& c);
  void on_assessment(const AssessmentLive& a);
  void on_truth(const TruthLive& t);
  void on_plan(const std::vector<PlannedLive>& visits, bool paused, double stamp_s);
  void on_health(HealthLive h);
  void on_ugv(const UgvLive& u);
  void on_event(const EventLive& e);

  std::map<std::string, ContainerLive> containers() const;
  std::map<std::string, AssessmentLive> assessments() const;
  /// The assessments of one container received since start, oldest first (at most 500).
  std::vector<AssessmentLive> assessments_of(const std::string& id) const;
  /// The truth samples of one container received since start (at most one per 30 simulated
  /// minutes, 10,000 kept).
  std::vector<TruthLive> truth_of(const std::string& id) const;
  std::optional<TruthLive> truth(const std::string& id) const;
  std::vector<PlannedLive> plan() const;
  bool schedule_paused() const;
  std::map<std::string, HealthLive> health() const;
  std::map<std::string, UgvLive> ugvs() const;
  /// The last events, newest last (at most 500); of one container when id is not empty.
  std::vector<EventLive> events(const std::string& container_id = "") const;
  /// The scheduler's clock as last seen (the newest stamp of its samples), s.
  double now_s() const;
  /// Whether a heartbeat of `h` is older than silent_after.
  bool silent(const HealthLive& h, std::chrono::system_clock::time_point now) const;

  /// Changes after `after_seq`, waiting up to `wait` for one; empty on timeout or stop().
  /// A reader that fell behind the kept window (1,000) gets a "resync" change first.
  std::vector<Change> changes_after(std::uint64_t after_seq, std::chrono::milliseconds wait) const;
  std::uint64_t last_seq() const;
  /// Wakes every waiting reader for good (the server is stopping).
  void stop();
  bool stopped() const;

 private:
  void publish(const std::string& type, const nlohmann::json& data);  // under mutex_
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::chrono::seconds silent_after_;
  std::map<std::string, ContainerLive> containers_;
  std::map<std::string, AssessmentLive> assessments_;
  std::map<std::string, std::deque<AssessmentLive>> assessment_history_;
  std::map<std::string, std::deque<TruthLive>> truth_;
  std::vector<PlannedLive> plan_;
  bool paused_ = false;
  std::map<std::string, HealthLive> health_;
  std::map<std::string, UgvLive> ugvs_;
  std::deque<EventLive> events_;
  std::deque<Change> changes_;
  std::uint64_t seq_ = 0;
  double now_s_ = 0;
  bool stopped_ = false;
};

/// The JSON the pages and the API show of each (the same keys everywhere).
nlohmann::json to_json(const ContainerLive& c);
nlohmann::json to_json(const AssessmentLive& a);
nlohmann::json to_json(const EventLive& e);
nlohmann::json to_json(const HealthLive& h, bool silent,
                       std::chrono::system_clock::time_point now);
nlohmann::json to_json(const UgvLive& u);

/// The band of an available water (the assessment's bands: "0-25" ... "75-100").
std::string band_of(double available_water_pct);

}  // namespace iwm::dashboard
