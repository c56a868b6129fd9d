#pragma once
// The DDS face of the UGV: takes UgvMission and IrrigationCommand through the command ledger
// (iwm/common/ledger.hpp: every id runs once, also across restarts; a repeated id republishes
// its recorded status / event; one a previous process left unfinished is answered failed, not
// run again), runs the missions on its own thread
// with simulated time advancing time_scale x wall time, publishes UgvStatus (on every change
// and at status_rate_hz) and IrrigationEvent.

#include <memory>
#include <string>

#include "iwm/ugv/ugv.hpp"

namespace iwm::ugv {

struct UgvNodeOptions {
  int domain = 0;
  std::string profile_file;
  UgvServiceParams service;
};

class UgvNode {
 public:
  /// Creates every DDS entity (throws dds::DdsError with context) and logs `ready`.
  UgvNode(std::unique_ptr<UgvCore> core, UgvNodeOptions options);
  ~UgvNode();
  UgvNode(const UgvNode&) = delete;
  UgvNode& operator=(const UgvNode&) = delete;

  void start();
  void stop();
  /// True when the health watchdog asked for a restart (main exits non-zero).
  bool restart_requested() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace iwm::ugv
