#pragma once
// The scheduler's record (its SQLite database), opened read-only: each container's water
// history, assessments, irrigations and visits with their steps, and the water used. The
// dashboard never writes it (SQLITE_OPEN_READONLY; queries only), so it can run beside the
// scheduler on the same host. Pure: no DDS, no HTTP.

#include <sqlite3.h>

#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace iwm::dashboard {

class HistoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A container as the record has it (the registry and the greenhouse's capacities).
struct ContainerRecord {
  std::string id, slot, texture, location;
  double depletion_mm = 0, sigma_mm = 0, belief_time_s = 0, last_visit_s = -1;
  double last_irrigation_l = 0;
  int visits = 0;
  double taw_mm = 0, raw_mm = 0;  ///< 0: the record does not say (a database before them)
};

class HistoryDb {
 public:
  /// Opens `path` read-only; throws HistoryError naming the file and the reason when it is
  /// missing or not a scheduler's database.
  explicit HistoryDb(const std::string& path);
  ~HistoryDb();
  HistoryDb(const HistoryDb&) = delete;
  HistoryDb& operator=(const HistoryDb&) = delete;

  const std::string& path() const { return path_; }
  std::vector<ContainerRecord> containers() const;
  /// Water history of one container for the chart: the belief (available water % and its
  /// sigma, from the water log), at most `max_points` (evenly thinned), from `since_s` on.
  nlohmann::json water(const std::string& id, double since_s, std::size_t max_points) const;
  /// Assessments with each modality's estimate, oldest first.
  nlohmann::json assessments(const std::string& id, double since_s) const;
  nlohmann::json irrigations(const std::string& id, double since_s) const;
  /// Visits, newest first (at most `limit`), each with its steps (fetch, soil surface,
  /// sample, probe, decision, irrigation, return) and their durations.
  nlohmann::json visits(const std::string& id, std::size_t limit) const;
  /// Applied water per container, per day and over the season (l).
  nlohmann::json water_used() const;
  /// Operator commands and their fate, newest first.
  nlohmann::json operator_commands(std::size_t limit) const;

 private:
  std::map<std::string, std::pair<double, double>> capacities() const;  // taw, raw by id
  std::string path_;
  sqlite3* db_ = nullptr;
  mutable std::mutex mutex_;
};

}  // namespace iwm::dashboard
