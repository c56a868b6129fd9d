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
  // A bounding box up front spares the octree growing level by level while points arrive.
  Eigen::Vector3f lo = points.front(), hi = points.front();
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const float pad = static_cast<float>(s_.resolution_m);
  octree.defineBoundingBox(lo.x() - pad, lo.y() - pad, lo.z() - pad, hi.x() + pad, hi.y() + pad,
                           hi.z() + pad);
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
  std::uint32_t mx = 0, my = 0, mz = 0;
  for (auto it = octree.leaf_depth_begin(); it != octree.leaf_depth_end(); ++it) {
    const auto& key = it.getCurrentOctreeKey();
    const auto& idx = it.getLeafContainer().getPointIndicesVector();
    Eigen::Vector3f c = Eigen::Vector3f::Zero();
    for (auto i : idx) c += points[static_cast<std::size_t>(i)];
    const int n = static_cast<int>(idx.size());
    voxels.push_back({key.x, key.y, key.z, c / static_cast<float>(std::max(1, n)), n, &idx});
    mx = std::max(mx, key.x);
    my = std::max(my, key.y);
    mz = std::max(mz, key.z);
  }
  out.voxels = voxels.size();
  // Occupancy of the leaf keys in a dense grid (keys are small: the box was defined above),
  // one cell of padding on each side so that the 26 neighbours never leave it.
  const std::size_t nx = mx + 3, ny = my + 3, nz = mz + 3;
  // Dense only while small: zeroing a large grid per frame costs more than hashing.
  const bool dense = nx * ny * nz <= 256u * 1024u;
  std::vector<std::uint8_t> grid;
  std::unordered_map<std::uint64_t, int> occupied;
  auto cell = [&](std::uint32_t x, std::uint32_t y, std::uint32_t z) {
    return (static_cast<std::size_t>(x) * ny + y) * nz + z;
  };
  if (dense) {
    grid.assign(nx * ny * nz, 0);
    for (const auto& v : voxels) grid[cell(v.x + 1, v.y + 1, v.z + 1)] = 1;
  } else {
    for (const auto& v : voxels) occupied.emplace(pack(v.x + 1, v.y + 1, v.z + 1), v.n);
  }
  out.points.reserve(voxels.size());
  out.kept.reserve(points.size());
  for (const auto& v : voxels) {
    bool keep = v.n >= s_.min_points_per_voxel;
    if (keep && s_.min_neighbours > 0) {
      int nb = 0;
      for (int dx = 0; dx <= 2 && nb < s_.min_neighbours; ++dx) {
        for (int dy = 0; dy <= 2 && nb < s_.min_neighbours; ++dy) {
          for (int dz = 0; dz <= 2; ++dz) {
            if (dx == 1 && dy == 1 && dz == 1) continue;
            const std::uint32_t x = v.x + dx, y = v.y + dy, z = v.z + dz;
            nb += dense ? grid[cell(x, y, z)] : (occupied.count(pack(x, y, z)) ? 1 : 0);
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
