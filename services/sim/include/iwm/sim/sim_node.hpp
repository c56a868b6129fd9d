#pragma once
// The DDS face of the simulated world: publishes SimClock and SimTruth (keyed per container),
// listens to UgvStatus (a container the UGV holds at the workstation is at_workstation) and
// IrrigationEvent ("applied" volumes are added to the world, each command_id once). The world
// advances on its own thread every wall_period_s by speedup x the elapsed wall time.

#include <memory>

#include "iwm/sim/config.hpp"
#include "iwm/sim/world.hpp"

namespace iwm::sim {

struct SimNodeOptions {
  int domain = 0;
  std::string profile_file;
  SimServiceParams service;
};

class SimNode {
 public:
  /// Creates every DDS entity (throws dds::DdsError with context) and logs `ready`.
  SimNode(World world, SimNodeOptions options);
  ~SimNode();
  SimNode(const SimNode&) = delete;
  SimNode& operator=(const SimNode&) = delete;

  /// Starts the world thread.
  void start();
  /// Stops and joins it (idempotent).
  void stop();
  /// True when the health watchdog asked for a restart (main exits non-zero).
  bool restart_requested() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace iwm::sim
