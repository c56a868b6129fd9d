#pragma once
// The UGVs the graph's scheduler dispatches to: which fleet members answer (their UgvStatus
// arrives at status_rate_hz; one silent for `ugv_timeout_s` is taken out of the plan until it
// answers again), where each one is and what it carries, and which one a visit's fetch goes to
// (an answering UGV not already on a visit, the shortest drive to the container's slot).
// Pure: no DDS; times are the caller's (wall) seconds.

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "iwm/common/greenhouse.hpp"

namespace iwm::scheduler {

struct UgvFleetParams {
  std::vector<std::string> ugvs{"ugv1"};  ///< `ugv.ugv_id` of each fleet member, in preference order
  double ugv_timeout_s = 20.0;            ///< silent this long: out of the plan
};

/// What one UgvStatus says.
struct UgvSighting {
  std::string ugv_id;
  std::string location;  ///< "home", "workstation", a slot name, "in_transit"
  std::string carrying;  ///< container ids, comma-separated
  std::string mission_id;
  bool mission_running = false;  ///< accepted or active
};

class UgvFleet {
 public:
  /// std::invalid_argument when `p.ugvs` is empty or names a UGV twice.
  UgvFleet(const common::Greenhouse& gh, UgvFleetParams p);

  /// One status sample at `now_s`. False (and nothing kept) for a UGV outside the fleet.
  bool observe(const UgvSighting& s, double now_s);

  struct Change {
    std::string ugv_id;
    bool answering = false;  ///< true: (again) answering; false: went silent
    double silent_s = 0.0;   ///< how long it had been silent (went silent: > the timeout)
  };
  /// Members that went silent or answered (again) since the last call, in fleet order.
  std::vector<Change> update(double now_s);

  /// As of the last update().
  bool answering(const std::string& ugv_id) const;
  std::vector<std::string> answering_ugvs() const;
  /// Whether a status of this member arrived since it last came back (what it says of its
  /// load is current).
  bool fresh(const std::string& ugv_id) const;

  /// The member to fetch a container from `slot` with: answering, not in `busy`, not on a
  /// mission of its own, the shortest (Manhattan) drive from where it is; ties in fleet order.
  std::optional<std::string> choose(const std::string& slot,
                                    const std::set<std::string>& busy = {}) const;
  /// The member whose latest status carries `container_id` (answering or not).
  std::optional<std::string> carrier(const std::string& container_id) const;
  /// Who has a container, as far as the fleet can tell: `ugv` the member whose current status
  /// carries it; none (`known`, empty `ugv`) when every member answers with a current status
  /// and none carries it (it is in its slot); unknown (`known` false) while a member that may
  /// carry it does not answer or has not spoken since it came back.
  struct Whereabouts {
    bool known = false;
    std::string ugv;
  };
  Whereabouts whereabouts(const std::string& container_id) const;
  /// What the members with a current status carry: container, member, whether it is at the
  /// workstation (else in transit or at a slot).
  struct Load {
    std::string container_id, ugv_id;
    bool at_workstation = false;
  };
  std::vector<Load> loads() const;
  /// The containers a member's latest status says it carries (empty: none, or never heard).
  std::vector<std::string> carried(const std::string& ugv_id) const;
  /// The latest status of a member, if any came.
  std::optional<UgvSighting> last(const std::string& ugv_id) const;
  bool member(const std::string& ugv_id) const { return members_.count(ugv_id) != 0; }
  const UgvFleetParams& params() const { return params_; }

 private:
  struct Member {
    std::optional<UgvSighting> last;
    double last_seen_s = -1.0;
    bool answering = false;
    bool fresh = false;
  };
  double drive_m(const Member& m, const std::string& slot) const;
  common::Greenhouse gh_;
  UgvFleetParams params_;
  std::map<std::string, Member> members_;
};

}  // namespace iwm::scheduler
