#pragma once
// The `soil_surface` config section: schema and typed view. The reach box and the pot centre
// come from the shared `workstation` section.

#include "iwm/common/config.hpp"
#include "iwm/common/workstation.hpp"
#include "iwm/soil_surface/multiview.hpp"
#include "iwm/soil_surface/pipeline.hpp"

namespace iwm::soil_surface {

const common::Schema& soil_surface_schema();
PipelineSettings settings_from(const common::Params& p, const common::Workstation& ws);
/// The `occupancy` keys: the visit's map, the probe path and the canopy.
MultiViewSettings multiview_settings_from(const common::Params& p, const common::Workstation& ws);

}  // namespace iwm::soil_surface
