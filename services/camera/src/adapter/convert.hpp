#pragma once
// msg <-> domain conversions of the camera service (the only place that knows both).

#include <string>

#include "camera.h"
#include "greenhouse.h"
#include "iwm/camera/scene.hpp"
#include "iwm/camera/types.hpp"

namespace iwm::camera {

/// Organised cloud: fields x, y, z (float32) and rgb (float32 holding 0x00RRGGBB, as PCL),
/// point_step 16, NaN for holes. Header, ids and joint positions are left to the caller.
msg::PointCloud to_cloud_msg(const Frame& f);
/// rgb8 image of the frame's colour (black where nothing was hit).
msg::Image to_image_msg(const Frame& f);
/// Empty when `cloud` and `image` fit the bounded sizes their topics declare
/// (iwm/dds/topics.hpp: kMaxPointCloudDataBytes, kMaxImageDataBytes, kStreamMetadataBytes for
/// the rest), else what is too large. Such a sample cannot be written, so the camera says why.
std::string bounds_error(const msg::PointCloud& cloud, const msg::Image& image);
msg::CameraInfo to_info_msg(const Intrinsics& k, const Eigen::Isometry3d& T_flange_camera,
                            const std::string& camera_id);
/// The scene of a container from its SimTruth on top of `base` (pot, soil height, wetness from
/// vwc between wilting point and field capacity, seed). Empty string when usable, else why not.
std::string scene_from_truth(const msg::SimTruth& t, SceneParams& scene);

}  // namespace iwm::camera
