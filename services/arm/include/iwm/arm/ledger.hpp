#pragma once
// Which sample requests were seen: every request id is executed at most once; a repeated id
// gets its stored result republished (or is ignored while it is still running).

#include <map>
#include <optional>
#include <set>
#include <string>

#include "iwm/arm/sampler.hpp"

namespace iwm::arm {

class RequestLedger {
 public:
  enum class Action {
    Execute,        ///< new id: validate and run it
    Republish,      ///< finished before: publish stored()
    InProgress,     ///< accepted and not finished: ignore the repeat
    Cancel,         ///< cancel of an accepted, unfinished id
    CancelUnknown,  ///< cancel of an id that is not running
  };
  /// Classifies an incoming request; Execute marks the id as in progress.
  Action admit(const std::string& request_id, bool cancel);
  /// Stores the final result (of any status) and ends the in-progress state.
  void finish(const SampleResult& result);
  const SampleResult* stored(const std::string& request_id) const;
  bool in_progress(const std::string& request_id) const { return pending_.count(request_id) > 0; }
  std::size_t size() const { return done_.size(); }

 private:
  std::map<std::string, SampleResult> done_;
  std::set<std::string> pending_;
};

}  // namespace iwm::arm
