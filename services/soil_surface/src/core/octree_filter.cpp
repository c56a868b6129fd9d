#include <pcl/octree/octree_pointcloud_pointvector.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <unordered_map>

#include "iwm/soil_surface/stages.hpp"

namespace iwm::soil_surface {

namespace {
std::uint64_t pack(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  return (static_cast<std::uint64_t>(x) << 42) | (static_cast<std::uint64_t>(y) << 21) | z;
}
}  // namespace

FilteredCloud OctreeFilter::apply(const Points& points) const {
  FilteredCloud out;
  if (!s_.enabled) {
    out.points = points;
    out.kept = points;
    out.voxels = points.size();
    return out;
  }
  if (points.empty()) return out;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) (*cloud)[i].getVector3fMap() = points[i];
  pcl::octree::OctreePointCloudPointVector<pcl::PointXYZ> octree(s_.resolution_m);
  octree.setInputCloud(cloud);
  octree.addPointsFromInputCloud();

  struct Voxel {
    std::uint32_t x, y, z;
    Eigen::Vector3f centroid;
    int n;
    const std::vector<pcl::index_t>* idx;
  };
  std::vector<Voxel> voxels;
  voxels.reserve(points.size() / 4 + 1);
  std::unordered_map<std::uint64_t, int> occupied;
  occupied.reserve(points.size() / 2 + 1);
  for (auto it = octree.leaf_depth_begin(); it != octree.leaf_depth_end(); ++it) {
    const auto& key = it.getCurrentOctreeKey();
    const auto& idx = it.getLeafContainer().getPointIndicesVector();
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (auto i : idx) c += points[static_cast<std::size_t>(i)];
    const int n = static_cast<int>(idx.size());
    voxels.push_back({key.x, key.y, key.z, c / static_cast<float>(std::max(1, n)), n, &idx});
    occupied.emplace(pack(key.x, key.y, key.z), n);
  }
  out.voxels = voxels.size();
  out.points.reserve(voxels.size());
  out.kept.reserve(points.size());
  for (const auto& v : voxels) {
    bool keep = v.n >= s_.min_points_per_voxel;
    if (keep && s_.min_neighbours > 0) {
      int nb = 0;
      for (int dx = -1; dx <= 1 && nb < s_.min_neighbours; ++dx) {
        for (int dy = -1; dy <= 1 && nb < s_.min_neighbours; ++dy) {
          for (int dz = -1; dz <= 1; ++dz) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            if (occupied.count(pack(v.x + dx, v.y + dy, v.z + dz))) ++nb;
          }
        }
      }
      keep = nb >= s_.min_neighbours;
    }
    if (keep) {
      out.points.push_back(v.centroid);
      for (auto i : *v.idx) out.kept.push_back(points[static_cast<std::size_t>(i)]);
    } else {
      ++out.removed_voxels;
    }
  }
  return out;
}

}  // namespace iwm::soil_surface
