#pragma once
// Ray-casting RGB-D renderer of the workstation scene with the D435 depth error model.

#include <array>
#include <cstdint>
#include <vector>

#include "iwm/camera/scene.hpp"
#include "iwm/camera/types.hpp"

namespace iwm::camera {

/// \brief The noiseless ray-cast of one (scene, camera pose): depth along the optical axis,
/// |cos| between ray and surface normal and shaded colour per pixel. Rendering it is the
/// expensive part; each frame's sensor noise is drawn on top of it by SimRenderer::add_noise.
struct CleanFrame {
  std::uint32_t width = 0, height = 0;
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
  std::vector<float> depth;                  ///< optical-frame z, m; 0: no surface
  std::vector<float> cos_view;               ///< |cos(ray, normal)|
  std::vector<std::array<float, 3>> colour;  ///< shaded RGB before colour noise, 0..255
  /// What the colour is made of, so that a frame can be re-lit and re-coloured without a new
  /// ray-cast (SimRenderer::reshade): the material hit (SimRenderer::Material as a byte) and
  /// the geometric part of the radiance (texture grain x (ambient + light along the view)).
  std::vector<std::uint8_t> material;
  std::vector<float> shading;
  SceneTruth truth;
};

/// One pixel of a clean frame with what its colour is made of (CleanFrame::material, shading).
struct ShadedPixel {
  std::uint32_t index = 0;  ///< row-major pixel index
  std::uint8_t material = 0;
  float shading = 0.0f;
};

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

  /// The noiseless ray-cast (render() = add_noise(render_clean(...))).
  CleanFrame render_clean(const SceneParams& scene, const Eigen::Isometry3d& T_base_camera) const;
  /// One frame: fresh D435 depth noise, holes, flying pixels and colour noise drawn on a clean
  /// frame, seeded by (scene_seed, frame_seed). Throws std::invalid_argument on a size mismatch.
  Frame add_noise(const CleanFrame& clean, std::uint64_t scene_seed,
                  std::uint64_t frame_seed) const;

  /// The pixels `indices` of a clean frame with their material and shading (indices out of
  /// the frame are skipped): what reshade() needs to colour them again under another scene.
  static std::vector<ShadedPixel> shaded_pixels(const CleanFrame& clean,
                                                const std::vector<std::uint32_t>& indices);
  /// Writes the colour of `pixels` as the sensor sees them under `scene`'s soil colour and
  /// light, with this renderer's colour noise (seeded by scene_seed, frame_seed), into `rgb`
  /// (3 bytes per pixel, width x height of the intrinsics; other pixels are left as they are).
  /// The same shading and noise as render(): the soil changes colour, the geometry does not.
  /// Throws std::invalid_argument when `rgb` has another size.
  void reshade(const std::vector<ShadedPixel>& pixels, const SceneParams& scene,
               std::uint64_t scene_seed, std::uint64_t frame_seed,
               std::vector<std::uint8_t>& rgb) const;

  /// Ground truth of a scene (independent of the view).
  static SceneTruth truth(const SceneParams& scene);

  const Intrinsics& intrinsics() const { return intrinsics_; }
  const NoiseParams& noise() const { return noise_; }

 private:
  Intrinsics intrinsics_;
  NoiseParams noise_;
};

}  // namespace iwm::camera
