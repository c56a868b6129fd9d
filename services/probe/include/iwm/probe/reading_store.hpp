#pragma once
// Executed probe requests and their readings in SQLite (one table, WAL), so that a restarted
// probe republishes the stored reading for a request id it has already executed instead of
// reading again. Pure: no DDS (the adapter converts ProbeReading <-> StoredReading).

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

struct sqlite3;

namespace iwm::probe {

class ReadingStoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One executed request: what was asked (container, depth, window: the request's signature)
/// and the reading that was published for it.
struct StoredReading {
  std::string request_id;
  std::string container_id;
  double insertion_depth_m = 0.0;  ///< as requested, m
  double window_s = 0.0;           ///< as requested, s
  std::string quality;             ///< ProbeReading.quality
  std::string reason;
  double raw = 0.0;             ///< mean counts
  double resistance_ohm = 0.0;  ///< ohm
  double vwc = 0.0;             ///< m3/m3
  double vwc_std = 0.0;         ///< m3/m3
  std::uint32_t samples = 0;
  std::string texture;
  std::int64_t stamp_ns = 0;  ///< header stamp of the published reading
  std::uint64_t seq = 0;      ///< header seq of the published reading
};

/// True when `r` was stored for the same request: same container, depth and window (a resent
/// request carries the very same values; a reused id of another run or visit does not).
bool same_request(const StoredReading& r, const std::string& container_id, double depth_m,
                  double window_s);

/// `state.database` of the probe config -> a file path. "auto": $XDG_STATE_HOME/iwm/probe.db
/// when XDG_STATE_HOME is set, else /tmp/iwm-state-<uid>/probe.db. ":memory:" (no
/// persistence) and any other path are returned unchanged.
std::string resolve_state_path(const std::string& configured);

/// The table `probe_readings(scope, request_id, ...)`, primary key (scope, request_id). The
/// scope separates probes sharing one file (e.g. one per DDS domain). Not thread-safe: one
/// worker thread uses it.
class ReadingStore {
 public:
  /// Opens (creating the file and its directory) and sets WAL. Throws ReadingStoreError with
  /// the path and SQLite's message.
  ReadingStore(const std::string& path, std::string scope);
  ~ReadingStore();
  ReadingStore(const ReadingStore&) = delete;
  ReadingStore& operator=(const ReadingStore&) = delete;

  std::optional<StoredReading> find(const std::string& request_id) const;
  /// Inserts or replaces the entry of r.request_id, stamped with the wall time now.
  void put(const StoredReading& r);
  /// Deletes entries stored more than `age_s` seconds ago (wall time). Returns how many.
  std::size_t prune_older_than(double age_s);
  std::size_t size() const;
  /// Highest header seq stored in this scope (0 when empty): a restarted probe continues it.
  std::uint64_t max_seq() const;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::string scope_;
  sqlite3* db_ = nullptr;
};

}  // namespace iwm::probe
