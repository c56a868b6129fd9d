#pragma once
// Ray-casting RGB-D renderer of the workstation scene with the D435 depth error model.

#include <cstdint>

#include "iwm/camera/scene.hpp"
#include "iwm/camera/types.hpp"

namespace iwm::camera {

/// \brief Renders SceneParams from a camera pose into an organised cloud (camera optical
/// frame) with registered colour. Deterministic for a given (scene.seed, frame_seed).
class SimRenderer {
 public:
  SimRenderer(Intrinsics intrinsics, NoiseParams noise);

  /// \param scene the scene, base frame
  /// \param T_base_camera camera optical frame pose in the base frame (T_0^c)
  /// \param frame_seed varies the sensor noise between frames of one scene
  Frame render(const SceneParams& scene, const Eigen::Isometry3d& T_base_camera,
               std::uint64_t frame_seed = 0) const;

  /// Ground truth of a scene (independent of the view).
  static SceneTruth truth(const SceneParams& scene);

  const Intrinsics& intrinsics() const { return intrinsics_; }
  const NoiseParams& noise() const { return noise_; }

 private:
  Intrinsics intrinsics_;
  NoiseParams noise_;
};

}  // namespace iwm::camera
