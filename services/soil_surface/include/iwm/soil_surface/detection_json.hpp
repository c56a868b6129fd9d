#pragma once
// JSON form of a Detection (the `detect --json` output). Non-finite numbers become null.

#include <nlohmann/json.hpp>

#include "iwm/soil_surface/types.hpp"

namespace iwm::soil_surface {

/// Keys: status, reason, method, center, g_min, target ([x,y,z] m, base frame), plane
/// [a,b,c,d], inliers, residual_m, tilt_deg, timings_ms {stage: ms, ..., total}, paper and
/// improved {valid, center, g_min, target, target_safe, target_reason, soil_radius_m,
/// rim_radius_m}, appearance {pixels, lightness, chroma, texture, reference_lightness},
/// points {input, finite, cropped, filtered, segmented}.
nlohmann::json to_json(const Detection& d);

}  // namespace iwm::soil_surface
