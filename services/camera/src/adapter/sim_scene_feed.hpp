#pragma once
// What the simulated camera needs of each capture and a real one does not: the container's
// scene (pot, soil height, wetness, plant) from the world's truth (iwm/sim/truth). Only the
// camera service with the sim backend makes one; the node holds no simulation code.

#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "greenhouse.h"
#include "iwm/camera/scene.hpp"
#include "iwm/dds/endpoint.hpp"

namespace iwm::camera {

class SimSceneFeed {
 public:
  /// Subscribes to iwm/sim/truth; scenes are built on `base` (the configured default scene).
  SimSceneFeed(dds::Participant& p, SceneParams base);
  ~SimSceneFeed();
  /// The container's scene, waiting for its truth until `until`; nullopt with `why` when the
  /// world has none for it or it is unusable.
  std::optional<SceneParams> scene(const std::string& container_id,
                                   std::chrono::steady_clock::time_point until, std::string& why);
  /// Wakes a scene() that waits (shutdown).
  void stop();

 private:
  SceneParams base_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::string, msg::SimTruth> truth_;
  bool stop_ = false;
  std::unique_ptr<dds::Reader<msg::SimTruth>> reader_;  // last: its callback uses the above
};

}  // namespace iwm::camera
