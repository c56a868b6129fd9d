#pragma once
// The command ledger: which commands a service has executed and what it answered, in SQLite,
// so that a command id runs at most once, also across restarts, and a repeat is given the
// stored answer. One ledger per executor (arm, camera, probe, soil surface, UGV) and one for the
// scheduler's intake of results and events. Pure: no DDS (answers are opaque bytes; the
// adapters store the CDR serialisation of the sample they published).
//
// Life of an entry:  admit(id) -> in_progress -> finish(id, answer) -> done
//                    a process that dies between the two leaves it in_progress; the next
//                    process to open the ledger marks it interrupted: a repeat of that id is
//                    told so (Interrupted) and the executor answers it (never runs it again
//                    unless it is a pure observation and says so).
// Bounds: entries finished more than `retention_days` ago are deleted, and the oldest finished
// entries beyond `max_entries` per scope (pruned when the ledger opens and every 64 finishes).
// A command repeated after its entry was pruned would run again: the bounds must exceed the
// life of a command on the wire (the scheduler retires each command once it is answered).

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

struct sqlite3;

namespace iwm::common {

class Schema;
class Params;

class LedgerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LedgerOptions {
  /// auto: $XDG_STATE_HOME/iwm/<file>, else /tmp/iwm-state-<uid>/<file>; ":memory:" keeps
  /// the ledger only while the process runs; anything else is a file path.
  std::string database = "auto";
  double retention_days = 14.0;
  std::int64_t max_entries = 20000;
};

/// Declares `state.database`, `state.retention_days` and `state.max_entries` in a service's
/// schema (`file` names the auto database file, e.g. "arm.db").
void add_ledger_keys(Schema& schema, const std::string& file);
/// Reads them back (after load()).
LedgerOptions ledger_options(const Params& params);
/// `database` -> a path (see LedgerOptions::database).
std::string resolve_state_path(const std::string& database, const std::string& file);

enum class LedgerState { InProgress, Done, Interrupted };
const char* to_string(LedgerState s);

struct LedgerEntry {
  std::string id;
  std::string signature;  ///< what the command asked (a repeat carries the same)
  LedgerState state = LedgerState::InProgress;
  std::string answer;     ///< bytes stored by finish()
  double admitted_wall_s = 0.0;
  double finished_wall_s = 0.0;
};

/// Counters since the ledger was opened (health and logs).
struct LedgerStats {
  std::uint64_t executed = 0;     ///< admitted as new
  std::uint64_t repeats = 0;      ///< repeats of a finished id (stored answer given)
  std::uint64_t in_progress = 0;  ///< repeats while it ran
  std::uint64_t interrupted = 0;  ///< repeats of an id a previous process left unfinished
  std::uint64_t conflicts = 0;    ///< an id seen before with another signature
  std::uint64_t pruned = 0;
  std::uint64_t write_errors = 0;
};

class CommandLedger {
 public:
  enum class Action {
    Execute,      ///< new id: now in progress; run it, then finish()
    Repeat,       ///< finished before: answer with entry.answer, run nothing
    InProgress,   ///< running now (this process): ignore the repeat
    Interrupted,  ///< a previous process started it and died: answer it, do not run it again
    Conflict,     ///< the id was used for another command (signature differs): refuse
  };
  struct Admission {
    Action action = Action::Execute;
    LedgerEntry entry;  ///< the stored entry (all but Execute)
  };

  /// Opens (creating file and directory, WAL) the ledger of `scope` (the service and its
  /// domain, e.g. "arm/domain-42"); marks the scope's in-progress entries interrupted and
  /// prunes. Throws LedgerError with the path and SQLite's message.
  CommandLedger(const std::string& path, std::string scope, LedgerOptions bounds = {});
  ~CommandLedger();
  CommandLedger(const CommandLedger&) = delete;
  CommandLedger& operator=(const CommandLedger&) = delete;

  /// Classifies a command. Execute records it in progress first (a crash after this call
  /// leaves it interrupted, never re-run). Thread-safe.
  Admission admit(const std::string& id, const std::string& signature);
  /// Stores the answer of an admitted (or interrupted) id and marks it done.
  void finish(const std::string& id, const std::string& answer);
  /// Drops an in-progress id again (it was refused before anything ran and may be resent).
  void forget(const std::string& id);
  std::optional<LedgerEntry> find(const std::string& id) const;
  /// Applies the bounds now; returns how many entries were deleted.
  std::size_t prune();
  std::size_t size() const;
  LedgerStats stats() const;
  /// A per-scope counter kept with the ledger (e.g. a writer's header seq, so a restarted
  /// service continues its sequence). get: 0 when never set.
  std::uint64_t counter(const std::string& name) const;
  void set_counter(const std::string& name, std::uint64_t value);
  /// A per-scope text value kept with the ledger (e.g. the UGV's physical state after its
  /// last mission): nullopt when never set.
  std::optional<std::string> value(const std::string& name) const;
  void set_value(const std::string& name, const std::string& value);

  const std::string& path() const { return path_; }
  const std::string& scope() const { return scope_; }
  /// In-progress entries found when the ledger opened (now interrupted).
  std::size_t interrupted_at_open() const { return interrupted_at_open_; }

 private:
  std::optional<LedgerEntry> find_locked(const std::string& id) const;
  std::size_t prune_locked();
  void exec(const char* sql);

  std::string path_;
  std::string scope_;
  LedgerOptions bounds_;
  sqlite3* db_ = nullptr;
  mutable std::mutex mutex_;
  LedgerStats stats_;
  std::size_t interrupted_at_open_ = 0;
  int finishes_since_prune_ = 0;
};

/// Opens the ledger at the configured place; when that fails (read-only directory, corrupt
/// file) logs why and falls back to an in-memory one, so the service still runs (but forgets
/// on restart, which the log says).
std::unique_ptr<CommandLedger> open_ledger(const LedgerOptions& options, const std::string& file,
                                           const std::string& scope);

}  // namespace iwm::common
