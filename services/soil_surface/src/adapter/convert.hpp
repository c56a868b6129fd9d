#pragma once
// msg <-> domain conversions of the soil-surface service (the only place that knows both).

#include <string>

#include "camera.h"
#include "iwm/soil_surface/types.hpp"
#include "soil.h"

namespace iwm::soil_surface {

/// A view of the x/y/z floats of a PointCloud message (no copy). `error` is non-empty when
/// the message cannot be read (missing or non-float32 x/y/z, big-endian, inconsistent sizes).
struct CloudMsgView {
  CloudView view;
  std::string error;
};
CloudMsgView view_of(const msg::PointCloud& m);

/// A view of an rgb8 Image message; error non-empty when it is not usable.
struct ImageMsgView {
  RgbView view;
  std::string error;
};
ImageMsgView view_of(const msg::Image& m);

/// The SoilSurface message of a detection (header left to the caller).
msg::SoilSurface to_msg(const Detection& d, const std::string& container_id,
                        const std::string& request_id);

}  // namespace iwm::soil_surface
