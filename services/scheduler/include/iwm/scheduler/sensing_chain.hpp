#pragma once
// The workstation's sensing in one process, for `simulate-season`: the same code the graph runs
// for a visit, without DDS. A container's truth goes through the simulated camera (renderer)
// and the soil-surface pipeline (L*, C*, the white label, the target), the simulated arm and the
// adaptive sampler (the compliance the arm publishes), the simulated probe and its reader (VWC
// through the calibration), into the VisitFindings the scheduler's assessment takes, as the
// scheduler node builds them from the topics.
//
// What is cached is what does not change between visits, never a result: the ray-cast of a
// container's scene (its geometry) and the perception of that geometry (plane, target, which
// pixels are soil and which the label) are kept per container and redone when its soil surface
// has settled by more than `rerender_m`; in between the target moves with the surface. Each
// visit re-lights and re-colours those pixels from the world's reflectance and light of that
// visit with fresh sensor noise (SimRenderer::reshade) and measures them with the pipeline's own
// AppearanceExtractor; the arm and the probe run in full every visit (the arm until it starts
// to retract: its result is final then). For seasons of hundreds of pots the containers can
// share a few geometries instead (`shared_geometries`, below).

#include <cstdint>
#include <memory>
#include <string>

#include <optional>

#include "iwm/common/greenhouse.hpp"
#include "iwm/scheduler/visit.hpp"
#include "iwm/sim/world.hpp"

namespace iwm::scheduler {

struct SensingStats {
  int visits = 0;
  int renders = 0;       ///< ray-casts + perceptions of a container's geometry
  int geometries = 0;    ///< shared geometries (0: each container its own)
  int pad_changes = 0;   ///< probe pads replaced when the reader suspected drift
  double render_s = 0;   ///< wall time in ray-casts and perception
  double colour_s = 0;   ///< wall time re-colouring and measuring the appearance
  double arm_s = 0;      ///< wall time in the sampler against the simulated arm
  double probe_s = 0;    ///< wall time in the probe reader
};

class SensingChain {
 public:
  /// Reads the workstation, camera, soil_surface, arm and probe sections of `config_file` with
  /// their services' own schemas (a bad key is a common::ConfigError naming it) and the probe's
  /// calibration file. `seed` varies the sensor noise between seasons.
  ///
  /// `shared_geometries` 0: each container is perceived in its own geometry (its soil relief
  /// and plant shape), redone when its soil settles by `rerender_m` or its plant grows by 10 %.
  /// N > 0, for seasons of hundreds of pots on one core: the containers share N geometries
  /// (each container always the same one), each perceived once per pot shape and plant size
  /// (50 % steps of leaf area) and moved to the container's own soil height; every visit still
  /// shades that geometry with the container's own soil, water, light and plant size and
  /// measures it with the pipeline's extractor, and the arm and the probe run in full. What is
  /// approximated is only where the soil and the label are in the image and the plane's fit.
  SensingChain(const std::string& config_file, std::uint64_t seed, int shared_geometries = 0,
               double rerender_m = 0.005);
  ~SensingChain();
  SensingChain(const SensingChain&) = delete;
  SensingChain& operator=(const SensingChain&) = delete;

  /// The findings of one visit of a container at the workstation, from its truth now (the
  /// world must have been told it arrived, so that the visit's own draws are in the truth).
  /// `visit` numbers the visits (fresh noise per visit); `vp` gives the force, depth, hold and
  /// probe window the scheduler asks for.
  VisitFindings sense(const sim::ContainerTruth& truth, const common::ContainerSpec& spec,
                      const VisitParams& vp, std::uint64_t visit);

  /// The canopy a multi-view visit would measure: the share of the pot's top disk under the
  /// rendered plant and its height above the soil, from the renderer's plant geometry (not from
  /// an occupancy map: the season has no time for three views and a map per visit), with the
  /// error the map showed against the same geometry on the multi-view bench (BENCHMARKS.md,
  /// issue 13): cover +0.045 (its voxels widen the leaves) with 1-sigma 0.01, height 1-sigma
  /// 3 mm, fresh per visit. None without a plant.
  struct CanopyReading {
    double cover_frac = 0;
    double height_m = 0;
  };
  std::optional<CanopyReading> canopy(const sim::ContainerTruth& truth, std::uint64_t visit);

  const SensingStats& stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace iwm::scheduler
