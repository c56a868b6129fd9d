#include "iwm/scheduler/sensing_chain.hpp"

#include <chrono>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>

#include <opencv2/core/utility.hpp>

#include "iwm/arm/params.hpp"
#include "iwm/arm/pose.hpp"
#include "iwm/arm/simulate.hpp"
#include "iwm/camera/camera_config.hpp"
#include "iwm/camera/sim_renderer.hpp"
#include "iwm/common/workstation.hpp"
#include "iwm/probe/probe.hpp"
#include "iwm/soil_surface/pipeline.hpp"
#include "iwm/soil_surface/soil_surface_config.hpp"

namespace iwm::scheduler {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = a * 0x9E3779B97F4A7C15ULL + b + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// FNV-1a: the same geometry for a container on every machine and compiler.
std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char ch : s) h = (h ^ ch) * 0x100000001b3ULL;
  return h;
}

camera::ContainerScene scene_of(const sim::ContainerTruth& t) {
  camera::ContainerScene c;
  c.pot_height_m = t.pot_height_m;
  c.pot_top_diameter_m = t.pot_top_diameter_m;
  c.pot_bottom_diameter_m = t.pot_bottom_diameter_m;
  c.soil_surface_height_m = t.soil_surface_height_m;
  c.vwc = t.vwc;
  c.field_capacity = t.field_capacity;
  c.wilting_point = t.wilting_point;
  c.soil_reflectance = t.soil_reflectance;
  c.light_gain = t.light_gain;
  c.seed = t.seed;
  c.leaf_area_m2 = t.leaf_area_m2;
  c.plant_height_m = t.plant_height_m;
  return c;
}

}  // namespace

struct SensingChain::Impl {
  common::Workstation ws;
  camera::CameraConfig cam;
  soil_surface::PipelineSettings perception;
  arm::ArmConfig arm;
  probe::ProbeConfig probe;
  std::uint64_t seed = 1;
  double rerender_m = 0.005;
  int shared_geometries = 0;
  int cv_threads_before = 1;  ///< OpenCV's thread count before the chain, restored after

  std::unique_ptr<camera::SimRenderer> renderer;
  std::unique_ptr<soil_surface::SoilSurfacePipeline> pipeline;
  std::unique_ptr<probe::SimProbeBackend> probe_backend;
  std::unique_ptr<probe::ProbeReader> reader;
  Eigen::Isometry3d T_base_camera = Eigen::Isometry3d::Identity();
  std::vector<std::uint8_t> image;  ///< one colour image, re-coloured where measured
  SensingStats stats;

  /// A container's geometry as perceived: kept until its surface settles by rerender_m.
  struct View {
    double soil_height_m = 0;
    std::string scene_key;  ///< pot and seed: a different pot is a different view
    SurfaceEvent surface;   ///< status, plane, target of the perception of this geometry
    std::vector<camera::ShadedPixel> soil, label;
    std::vector<std::uint32_t> soil_index, label_index;
  };
  std::map<std::string, View> views;

  const View& view_for(const std::string& id, const camera::SceneParams& scene,
                       const sim::ContainerTruth& t, std::uint64_t frame_seed) {
    // The plant grows: a new view once its leaf area changed by about 10 % (shared geometries:
    // once it doubled, so that a few renders serve a season).
    const double growth = shared_geometries > 0 ? 2.0 : 1.1;
    const long plant_step =
        t.leaf_area_m2 > 0.0 ? std::lround(std::log(t.leaf_area_m2) / std::log(growth)) : 0;
    std::string key_str;  // pot, geometry, plant size: a different one is a different view
    for (const double d : {t.pot_height_m, t.pot_top_diameter_m, t.pot_bottom_diameter_m}) {
      key_str += std::to_string(std::llround(d * 1e6)) + '/';
    }
    key_str += std::to_string(scene.seed) + '/' + std::to_string(plant_step);
    // Shared: one view per geometry and plant size, whatever the container's soil height (the
    // surface is moved to it below); own: one per container, redone when its soil settles.
    const std::string slot = shared_geometries > 0 ? key_str : id;
    auto it = views.find(slot);
    if (it != views.end() && it->second.scene_key == key_str &&
        (shared_geometries > 0 ||
         std::abs(it->second.soil_height_m - t.soil_surface_height_m) <= rerender_m)) {
      return it->second;
    }
    const auto t0 = Clock::now();
    View v;
    v.soil_height_m = t.soil_surface_height_m;
    v.scene_key = key_str;
    const camera::CleanFrame clean = renderer->render_clean(scene, T_base_camera);
    const camera::Frame frame = renderer->add_noise(clean, scene.seed, frame_seed);
    const auto& c = frame.cloud;
    const soil_surface::RgbView rgb{reinterpret_cast<const std::uint8_t*>(c.rgb.data()),
                                    c.rgb.size() * 3, c.width, c.height, 0};
    soil_surface::PotContext pot;
    pot.table_z = ws.table_z;
    pot.pot_height_m = t.pot_height_m;
    pot.pot_top_diameter_m = t.pot_top_diameter_m;
    const soil_surface::Detection d = pipeline->detect(
        soil_surface::CloudView::from_points(c.xyz, c.width, c.height), T_base_camera, pot, &rgb);
    SurfaceEvent& s = v.surface;
    s.status = soil_surface::to_string(d.status);
    s.reason = d.reason;
    s.center = d.center;
    s.target = d.target;
    s.approach_yaw_rad = d.approach_yaw_rad;
    s.normal = d.plane.head<3>().norm() > 0.5 ? Eigen::Vector3d(d.plane.head<3>().normalized())
                                               : Eigen::Vector3d::UnitZ();
    s.inliers = static_cast<unsigned>(d.inliers);
    v.soil_index = d.appearance_pixels;
    v.label_index = d.reference_pixels;
    v.soil = camera::SimRenderer::shaded_pixels(clean, v.soil_index);
    v.label = camera::SimRenderer::shaded_pixels(clean, v.label_index);
    ++stats.renders;
    stats.render_s += seconds_since(t0);
    return views[slot] = std::move(v);
  }

  SurfaceEvent perceive(const sim::ContainerTruth& t, std::uint64_t visit) {
    camera::SceneParams scene = cam.scene;
    if (const std::string err = camera::apply_container(scene_of(t), scene); !err.empty()) {
      SurfaceEvent s;
      s.status = "bad_input";
      s.reason = "SimTruth unusable: " + err;
      return s;
    }
    const std::uint64_t frame_seed = mix(seed, visit);
    // Shared geometries: the pot's relief and the plant's shape are one of N, by container; its
    // own reflectance, light, water and plant size are shaded into that geometry each visit.
    camera::SceneParams geometry = scene;
    if (shared_geometries > 0) {
      geometry.seed = static_cast<std::uint32_t>(
          mix(seed ^ 0x6e0ULL, fnv1a(t.container_id) %
                                   static_cast<std::uint64_t>(shared_geometries)));
    }
    const View& v = view_for(t.container_id, geometry, t, frame_seed);
    SurfaceEvent s = v.surface;
    // The soil settled since the geometry was perceived: the surface moved with it.
    const double dz = t.soil_surface_height_m - v.soil_height_m;
    s.center.z() += dz;
    s.target.z() += dz;
    const auto t0 = Clock::now();
    renderer->reshade(v.soil, scene, scene.seed, frame_seed, image);
    renderer->reshade(v.label, scene, scene.seed, frame_seed + 1, image);
    const soil_surface::RgbView rgb{image.data(), image.size(), cam.intrinsics.width,
                                    cam.intrinsics.height, 0};
    const soil_surface::AppearanceExtractor extractor(perception.appearance);
    const soil_surface::Appearance a = extractor.compute(rgb, v.soil_index);
    s.lightness = a.lightness;
    s.chroma = a.chroma;
    s.soil_pixels = static_cast<unsigned>(a.pixels);
    s.reference_lightness = extractor.reference_lightness(rgb, v.label_index);
    stats.colour_s += seconds_since(t0);
    return s;
  }

  SampleEvent sample(const sim::ContainerTruth& t, const SurfaceEvent& surf, const VisitParams& vp,
                     std::uint64_t visit) {
    const auto t0 = Clock::now();
    arm::Scenario sc;
    sc.soil_stiffness_n_per_m = t.soil_stiffness_n_per_m > 0.0
                                    ? t.soil_stiffness_n_per_m
                                    : arm.service.default_soil_stiffness_n_per_m;
    sc.model = arm.service.soil_model;
    sc.stone_depth_m = t.stone_depth_m;
    sc.force_n = vp.force_n;
    sc.hold_s = vp.hold_s;
    sc.max_depth_m = vp.max_depth_m;
    sc.surface_z = ws.table_z + t.soil_surface_height_m;
    sc.surface_error_m = surf.target.z() - sc.surface_z;
    sc.target_x = surf.target.x();
    sc.target_y = surf.target.y();
    sc.seed = static_cast<unsigned>(mix(seed ^ 0xA5A5u, visit));
    sc.stop_at_retract = true;  // the result is final; the way home is not measured
    const arm::SimOutcome out = arm::run_scenario(sc, arm.sampler, arm.sim);
    const auto& r = out.result;
    stats.arm_s += seconds_since(t0);
    return {"", r.status, r.reason, r.final_force_n, r.peak_force_n, r.insertion_depth_m,
            r.kappa_total_m_per_n, r.soil_compliance_m_per_n, r.settling_time_s};
  }

  ProbeEvent read_probe(const sim::ContainerTruth& t, common::Texture texture, double depth_m,
                        const VisitParams& vp) {
    const auto t0 = Clock::now();
    // The grower replaces the pads when the reader suspects drift (docs/probe.md).
    if (reader->pad_uses() >= reader->params().drift_suspect_after_uses) {
      reader->reset_pads();
      ++stats.pad_changes;
    }
    probe_backend->set_truth(t.container_id,
                             {texture, t.vwc, t.soil_temperature_c, t.probe_resistance_ohm});
    const probe::ProbeReading pr = reader->read(t.container_id, texture, depth_m, vp.probe_window_s);
    stats.probe_s += seconds_since(t0);
    return {"",
            probe::quality_name(pr.quality),
            pr.reason,
            pr.vwc,
            pr.vwc_std,
            pr.raw,
            std::isfinite(pr.resistance_ohm) ? pr.resistance_ohm : 1e12,
            pr.temperature_c,
            pr.temperature_measured};
  }
};

SensingChain::SensingChain(const std::string& config_file, std::uint64_t seed, int shared_geometries,
                           double rerender_m)
    : impl_(std::make_unique<Impl>()) {
  if (shared_geometries < 0) {
    throw std::invalid_argument("SensingChain: shared_geometries must be 0 (own) or positive");
  }
  Impl& m = *impl_;
  m.seed = seed;
  m.rerender_m = rerender_m;
  m.shared_geometries = shared_geometries;
  m.stats.geometries = shared_geometries;
  m.ws = common::load_workstation(config_file);
  m.cam = camera::camera_config_from(camera::camera_schema().load_file(config_file), m.ws);
  m.perception = soil_surface::settings_from(
      soil_surface::soil_surface_schema().load_file(config_file), m.ws);
  m.arm = arm::arm_config_from(arm::arm_schema().load_file(config_file));
  m.probe = probe::probe_config_from(probe::probe_schema().load_file(config_file));
  m.probe.sim.seed = static_cast<std::uint32_t>(mix(seed, m.probe.sim.seed));
  m.renderer = std::make_unique<camera::SimRenderer>(m.cam.intrinsics, m.cam.noise);
  m.pipeline = std::make_unique<soil_surface::SoilSurfacePipeline>(m.perception);
  m.probe_backend = std::make_unique<probe::SimProbeBackend>(m.probe.reader.front_end, m.probe.sim);
  m.reader = std::make_unique<probe::ProbeReader>(*m.probe_backend, probe::fit_calibrations(m.probe),
                                                  m.probe.reader);
  m.T_base_camera = arm::observation_flange_pose(m.ws) * m.ws.T_flange_camera;
  m.image.assign(3 * static_cast<std::size_t>(m.cam.intrinsics.width) * m.cam.intrinsics.height, 0);
  soil_surface::warm_up_colour_conversion();
  // A season is one core's work: OpenCV's pool would wake a second thread for each visit's
  // colour conversion of a few thousand pixels (and, pinned to one core, spin against it:
  // 34.6 s instead of 27 s for 1,000 pots). Set last, so that a constructor that threw has
  // changed nothing.
  m.cv_threads_before = cv::getNumThreads();
  cv::setNumThreads(1);
}

SensingChain::~SensingChain() { cv::setNumThreads(impl_->cv_threads_before); }

const SensingStats& SensingChain::stats() const { return impl_->stats; }

std::optional<SensingChain::CanopyReading> SensingChain::canopy(const sim::ContainerTruth& t,
                                                                std::uint64_t visit) {
  camera::SceneParams scene = impl_->cam.scene;
  if (!camera::apply_container(scene_of(t), scene).empty() || !scene.plant.enabled) {
    return std::nullopt;
  }
  const camera::SceneTruth truth = camera::SimRenderer::truth(scene);
  if (!truth.plant.present) return std::nullopt;
  const auto samples = truth.plant.sample(0.004);
  std::mt19937_64 rng(mix(impl_->seed ^ 0xca90b1ULL, visit));
  std::normal_distribution<double> n01(0.0, 1.0);
  CanopyReading r;
  const double cover = camera::PlantTruth::cover_fraction(samples, scene.pot_center,
                                                          0.5 * t.pot_top_diameter_m, 0.004);
  // The map's 5 mm voxels widen every leaf: its cover errs by +0.045 nearly always (|error|
  // p50 0.043, p95 0.054 over 200 scenes), its height by about 3 mm.
  r.cover_frac = std::clamp(cover + 0.045 + 0.01 * n01(rng), 0.0, 1.0);
  r.height_m = std::clamp(truth.plant.top_z() - truth.soil_center.z() + 0.003 * n01(rng), 0.0, 1.0);
  return r;
}

VisitFindings SensingChain::sense(const sim::ContainerTruth& truth,
                                  const common::ContainerSpec& spec, const VisitParams& vp,
                                  std::uint64_t visit) {
  Impl& m = *impl_;
  ++m.stats.visits;
  VisitFindings f;
  f.surface = m.perceive(truth, visit);
  if (f.surface->status != "ok") return f;
  f.sample = m.sample(truth, *f.surface, vp, visit);
  if (f.sample->status != "ok") return f;
  f.probe = m.read_probe(truth, spec.texture, f.sample->depth_m, vp);
  return f;
}

}  // namespace iwm::scheduler
