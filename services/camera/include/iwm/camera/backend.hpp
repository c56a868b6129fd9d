#pragma once
// Camera backends. The service captures through CameraBackend only, so a real D435 driver is
// one more implementation of this interface.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "iwm/camera/scene.hpp"
#include "iwm/camera/sim_renderer.hpp"
#include "iwm/camera/types.hpp"

namespace iwm::camera {

/// \brief Per-capture inputs that a backend may use.
struct CaptureContext {
  std::uint64_t frame_seed = 0;      ///< sensor-noise seed (simulation)
  std::optional<SceneParams> scene;  ///< scene to render (simulation); default scene if empty
};

class CameraBackend {
 public:
  virtual ~CameraBackend() = default;
  virtual std::string name() const = 0;
  virtual Intrinsics intrinsics() const = 0;
  /// Captures one frame from the camera pose T_base_camera (T_0^c, camera optical frame).
  /// Throws std::runtime_error when no frame can be produced.
  virtual Frame capture(const Eigen::Isometry3d& T_base_camera, const CaptureContext& ctx) = 0;
};

/// \brief The simulated D435 (SimRenderer). Like a real camera streaming a still scene, the
/// noiseless ray-cast is done once per (scene, camera pose) and kept; every captured frame
/// draws fresh sensor noise on it (seeded by scene.seed and ctx.frame_seed), so a frame is
/// the same as SimRenderer::render() of it.
class SimBackend final : public CameraBackend {
 public:
  SimBackend(Intrinsics intrinsics, NoiseParams noise, SceneParams default_scene);
  std::string name() const override { return "sim"; }
  Intrinsics intrinsics() const override { return renderer_.intrinsics(); }
  Frame capture(const Eigen::Isometry3d& T_base_camera, const CaptureContext& ctx) override;
  /// Noiseless ray-casts done so far (cache misses).
  std::size_t clean_renders() const { return clean_renders_; }

 private:
  SimRenderer renderer_;
  SceneParams default_scene_;
  std::optional<SceneParams> cached_scene_;
  Eigen::Matrix4d cached_pose_ = Eigen::Matrix4d::Zero();
  CleanFrame clean_;
  std::size_t clean_renders_ = 0;
};

/// \brief Plays PCD/PLY files back in order (looping). A path that is a directory plays every
/// .pcd/.ply in it sorted by name. Clouds are returned as stored (camera frame).
class FileBackend final : public CameraBackend {
 public:
  FileBackend(const std::string& path, bool loop, Intrinsics intrinsics);
  std::string name() const override { return "playback"; }
  Intrinsics intrinsics() const override { return intrinsics_; }
  Frame capture(const Eigen::Isometry3d& T_base_camera, const CaptureContext& ctx) override;
  const std::vector<std::string>& files() const { return files_; }

 private:
  std::vector<std::string> files_;
  bool loop_;
  std::size_t next_ = 0;
  Intrinsics intrinsics_;
};

struct CameraConfig;
/// The backend `config.backend` names (sim, playback). Throws std::runtime_error with the reason
/// when it cannot start (playback: no .pcd/.ply at file.path).
std::unique_ptr<CameraBackend> make_camera_backend(const CameraConfig& config);

}  // namespace iwm::camera
