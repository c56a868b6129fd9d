#pragma once
// The DDS face of the UGV: takes UgvMission and IrrigationCommand (ids deduplicated; a
// repeated id republishes its recorded status / event), runs the missions on its own thread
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

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace iwm::ugv
