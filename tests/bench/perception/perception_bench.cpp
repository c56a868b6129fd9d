// Speed of the soil-surface pipeline per D435 frame on one core (issue 3, item 4), against a
// single pass over the frame (the transform alone) and against plain PCL (VoxelGrid 5 mm +
// SACSegmentation) on the same cropped cloud. Run: perception_bench --benchmark_min_time=1
#include <benchmark/benchmark.h>
#include <pcl/ModelCoefficients.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <map>

#include "iwm/camera/sim_renderer.hpp"
#include "iwm/common/workstation.hpp"
#include "iwm/soil_surface/pipeline.hpp"

using namespace iwm;

namespace {

const camera::Frame& frame(std::uint32_t width) {
  static std::map<std::uint32_t, camera::Frame> frames;
  auto it = frames.find(width);
  if (it == frames.end()) {
    const camera::SimRenderer r(camera::Intrinsics::d435(width, 480), camera::NoiseParams{});
    const auto T = common::look_at({0.0, 0.22, 0.62}, {0.0, 0.55, 0.12});
    it = frames.emplace(width, r.render(camera::SceneParams{}, T, 1)).first;
  }
  return it->second;
}

soil_surface::CloudView view(const camera::Frame& f) {
  return soil_surface::CloudView::from_points(f.cloud.xyz, f.cloud.width, f.cloud.height);
}

const soil_surface::PotContext kPot{0.0, 0.18, 0.20};

void BM_TransformOnly(benchmark::State& st) {
  const auto& f = frame(static_cast<std::uint32_t>(st.range(0)));
  const Eigen::Matrix3f R = f.T_base_camera.linear().cast<float>();
  const Eigen::Vector3f t = f.T_base_camera.translation().cast<float>();
  std::vector<Eigen::Vector3f> out(f.cloud.size());
  for (auto _ : st) {
    for (std::size_t i = 0; i < f.cloud.size(); ++i) out[i] = R * f.cloud.xyz[i] + t;
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}

/// range(1) = 1: appearance statistics on every soil pixel (appearance.max_pixels 0, as before
/// the subsampling), the same-run baseline of that change.
void BM_Pipeline(benchmark::State& st) {
  const auto& f = frame(static_cast<std::uint32_t>(st.range(0)));
  soil_surface::PipelineSettings ps;
  if (st.range(1) == 1) ps.appearance.max_pixels = 0;
  const soil_surface::SoilSurfacePipeline pipe{ps};
  const soil_surface::RgbView rgb{reinterpret_cast<const std::uint8_t*>(f.cloud.rgb.data()),
                                  f.cloud.rgb.size() * 3, f.cloud.width, f.cloud.height, 0};
  std::map<std::string, double> sums;
  std::size_t n = 0;
  for (auto _ : st) {
    const auto d = pipe.detect(view(f), f.T_base_camera, kPot, &rgb);
    if (d.status != soil_surface::Status::Ok) st.SkipWithError("pipeline did not succeed");
    for (const auto& t : d.timings) sums[t.stage] += t.ms;
    ++n;
  }
  for (const auto& [stage, ms] : sums) st.counters[stage + "_ms"] = ms / static_cast<double>(n);
}

void BM_CropOnly(benchmark::State& st) {
  const auto& f = frame(static_cast<std::uint32_t>(st.range(0)));
  soil_surface::CropSettings cs;
  const soil_surface::CropFilter crop(cs);
  for (auto _ : st) {
    auto c = crop.apply(view(f), f.T_base_camera);
    benchmark::DoNotOptimize(c.points.data());
  }
}

void BM_PlainPclOnCropped(benchmark::State& st) {
  const auto& f = frame(static_cast<std::uint32_t>(st.range(0)));
  const auto c =
      soil_surface::CropFilter(soil_surface::CropSettings{}).apply(view(f), f.T_base_camera);
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  for (const auto& p : c.points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  for (auto _ : st) {
    pcl::VoxelGrid<pcl::PointXYZ> vg;
    vg.setInputCloud(cloud);
    vg.setLeafSize(0.005f, 0.005f, 0.005f);
    auto ds = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    vg.filter(*ds);
    pcl::SACSegmentation<pcl::PointXYZ> seg;
    seg.setModelType(pcl::SACMODEL_PLANE);
    seg.setMethodType(pcl::SAC_RANSAC);
    seg.setDistanceThreshold(0.005);
    seg.setOptimizeCoefficients(true);
    seg.setInputCloud(ds);
    pcl::PointIndices inl;
    pcl::ModelCoefficients coeffs;
    seg.segment(inl, coeffs);
    benchmark::DoNotOptimize(inl.indices.data());
  }
}

/// The camera side (issue 3: 30 Hz at 640x480): the noiseless ray-cast, done once per
/// (scene, pose), and one frame's sensor noise drawn on it, done per frame.
void BM_RenderClean(benchmark::State& st) {
  const camera::SimRenderer r(
      camera::Intrinsics::d435(static_cast<std::uint32_t>(st.range(0)), 480),
      camera::NoiseParams{});
  const auto T = common::look_at({0.0, 0.22, 0.62}, {0.0, 0.55, 0.12});
  for (auto _ : st) {
    auto c = r.render_clean(camera::SceneParams{}, T);
    benchmark::DoNotOptimize(c.depth.data());
  }
}

void BM_CameraFrame(benchmark::State& st) {
  const camera::SimRenderer r(
      camera::Intrinsics::d435(static_cast<std::uint32_t>(st.range(0)), 480),
      camera::NoiseParams{});
  const auto T = common::look_at({0.0, 0.22, 0.62}, {0.0, 0.55, 0.12});
  const auto clean = r.render_clean(camera::SceneParams{}, T);
  std::uint64_t seed = 0;
  for (auto _ : st) {
    auto f = r.add_noise(clean, 1, ++seed);
    benchmark::DoNotOptimize(f.cloud.xyz.data());
  }
}

}  // namespace

BENCHMARK(BM_RenderClean)->Arg(640)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_CameraFrame)->Arg(640)->Arg(848)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TransformOnly)->Arg(640)->Arg(848)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CropOnly)->Arg(640)->Arg(848)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Pipeline)
    ->Args({640, 0})
    ->Args({848, 0})
    ->Args({640, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlainPclOnCropped)->Arg(640)->Arg(848)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
