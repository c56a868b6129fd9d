#include "iwm/camera/backend.hpp"
#include "iwm/camera/camera_config.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "iwm/camera/cloud_io.hpp"

namespace iwm::camera {

SimBackend::SimBackend(Intrinsics intrinsics, NoiseParams noise, SceneParams default_scene)
    : renderer_(intrinsics, noise), default_scene_(default_scene) {}

Frame SimBackend::capture(const Eigen::Isometry3d& T_base_camera, const CaptureContext& ctx) {
  const SceneParams& scene = ctx.scene ? *ctx.scene : default_scene_;
  if (!cached_scene_ || !(*cached_scene_ == scene) || cached_pose_ != T_base_camera.matrix()) {
    clean_ = renderer_.render_clean(scene, T_base_camera);
    cached_scene_ = scene;
    cached_pose_ = T_base_camera.matrix();
    ++clean_renders_;
  }
  return renderer_.add_noise(clean_, scene.seed, ctx.frame_seed);
}

FileBackend::FileBackend(const std::string& path, bool loop, Intrinsics intrinsics)
    : loop_(loop), intrinsics_(intrinsics) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    for (const auto& e : fs::directory_iterator(path, ec)) {
      auto ext = e.path().extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
      if (e.is_regular_file() && (ext == ".pcd" || ext == ".ply")) {
        files_.push_back(e.path().string());
      }
    }
    std::sort(files_.begin(), files_.end());
  } else if (fs::is_regular_file(path, ec)) {
    files_.push_back(path);
  }
  if (files_.empty()) throw std::runtime_error("playback backend: no .pcd/.ply at '" + path + "'");
}

Frame FileBackend::capture(const Eigen::Isometry3d& T_base_camera, const CaptureContext&) {
  if (next_ >= files_.size()) {
    if (!loop_) throw std::runtime_error("playback backend: end of the recorded sequence");
    next_ = 0;
  }
  Frame f;
  f.cloud = load_cloud(files_[next_++]);
  f.T_base_camera = T_base_camera;
  f.intrinsics = intrinsics_;
  f.intrinsics.width = f.cloud.width;
  f.intrinsics.height = f.cloud.height;
  return f;
}

}  // namespace iwm::camera

namespace iwm::camera {

std::unique_ptr<CameraBackend> make_camera_backend(const CameraConfig& config) {
  if (config.backend == "playback" || config.backend == "file") {
    return std::make_unique<FileBackend>(config.file_path, config.file_loop, config.intrinsics);
  }
  if (config.backend == "sim") {
    return std::make_unique<SimBackend>(config.intrinsics, config.noise, config.scene);
  }
  if (config.backend == "ros2") {
    throw std::runtime_error(
        "camera.backend 'ros2' needs the DDS participant: the camera service makes it "
        "(make_ros2_camera_backend)");
  }
  throw std::runtime_error("camera.backend '" + config.backend + "' is not built (sim, playback)");
}

}  // namespace iwm::camera
