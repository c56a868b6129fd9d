#pragma once
// The dashboard on DDS: subscribes to the greenhouse's and soil's topics and every service's
// health into a LiveState, and sends operators' actions to the scheduler
// (iwm/operator/command), waiting for its answer (iwm/operator/event). Thin: the pages, the
// API and the record are the core's.

#include <memory>
#include <string>

#include "iwm/dashboard/server.hpp"
#include "iwm/dashboard/state.hpp"

namespace iwm::dashboard {

struct NodeOptions {
  int domain = 0;
  std::string profile_file;
  bool sim_truth = false;  ///< also follow iwm/sim/truth (simulation: the world's truth charted)
};

class DashboardNode : public ActionSink {
 public:
  DashboardNode(const NodeOptions& o, LiveState& live);
  ~DashboardNode() override;
  ActionResult send(const OperatorAction& a, std::chrono::milliseconds wait) override;
  bool restart_requested() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace iwm::dashboard
