#include "sim_scene_feed.hpp"

#include "convert.hpp"

namespace iwm::camera {

SimSceneFeed::SimSceneFeed(dds::Participant& p, SceneParams base) : base_(std::move(base)) {
  reader_ = std::make_unique<dds::Reader<msg::SimTruth>>(
      p, dds::topics::kSimTruth, [this](const msg::SimTruth& t) {
        {
          std::lock_guard<std::mutex> lock(mutex_);
          truth_[t.container_id()] = t;
        }
        cv_.notify_all();
      });
}

SimSceneFeed::~SimSceneFeed() {
  stop();
  reader_.reset();
}

void SimSceneFeed::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
}

std::optional<SceneParams> SimSceneFeed::scene(const std::string& container_id,
                                               std::chrono::steady_clock::time_point until,
                                               std::string& why) {
  std::optional<msg::SimTruth> truth;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait_until(lock, until, [&] { return stop_ || truth_.count(container_id) > 0; });
    if (auto it = truth_.find(container_id); it != truth_.end()) truth = it->second;
  }
  if (!truth) {
    why = "unknown container (no SimTruth for it)";
    return std::nullopt;
  }
  SceneParams scene = base_;
  if (const auto err = scene_from_truth(*truth, scene); !err.empty()) {
    why = "SimTruth unusable: " + err;
    return std::nullopt;
  }
  return scene;
}

}  // namespace iwm::camera
