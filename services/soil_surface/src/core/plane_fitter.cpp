#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <cmath>

#include "iwm/soil_surface/stages.hpp"

namespace iwm::soil_surface {

double plane_distance(const Eigen::Vector4d& pl, const Eigen::Vector3d& p) {
  return pl.head<3>().dot(p) + pl[3];
}

double plane_z(const Eigen::Vector4d& pl, double x, double y) {
  if (std::abs(pl[2]) < 1e-9) return std::nan("");
  return -(pl[0] * x + pl[1] * y + pl[3]) / pl[2];
}

PlaneFit PlaneFitter::fit(const Points& points) const {
  PlaneFit f;
  if (points.size() < 3) return f;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) (*cloud)[i].getVector3fMap() = points[i];
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setOptimizeCoefficients(s_.optimize_coefficients);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(s_.distance_threshold_m);
  seg.setMaxIterations(s_.max_iterations);
  seg.setProbability(s_.probability);
  seg.setInputCloud(cloud);
  pcl::PointIndices inl;
  pcl::ModelCoefficients coeffs;
  seg.segment(inl, coeffs);
  if (inl.indices.empty() || coeffs.values.size() != 4) return f;
  Eigen::Vector4d c(coeffs.values[0], coeffs.values[1], coeffs.values[2], coeffs.values[3]);
  const double n = c.head<3>().norm();
  if (!(n > 0.0) || !c.allFinite()) return f;
  c /= n;
  if (c[2] < 0.0) c = -c;
  f.found = true;
  f.coeffs = c;
  f.inliers.assign(inl.indices.begin(), inl.indices.end());
  double ss = 0.0;
  for (int i : f.inliers) {
    const double d = plane_distance(c, points[static_cast<std::size_t>(i)].cast<double>());
    ss += d * d;
  }
  f.residual_rms_m = std::sqrt(ss / static_cast<double>(f.inliers.size()));
  f.tilt_deg = std::acos(std::clamp(c[2], -1.0, 1.0)) * 180.0 / M_PI;
  return f;
}

}  // namespace iwm::soil_surface
