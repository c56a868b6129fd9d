#include <pcl/octree/octree_pointcloud_density.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <bit>
#include <cstdint>
#include <vector>

#include "iwm/soil_surface/stages.hpp"

namespace iwm::soil_surface {

namespace {
std::uint64_t pack(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  return (static_cast<std::uint64_t>(x) << 42) | (static_cast<std::uint64_t>(y) << 21) | z;
}

/// Voxel key -> voxel number, open addressing with linear probing, at most 1/4 full. The
/// occupied voxels are few (thousands) but spread over a box of millions of cells (a stray
/// point far out stretches it), so neither a dense grid nor a node-based map is fast here.
class VoxelIndex {
 public:
  explicit VoxelIndex(std::size_t entries) {
    std::size_t cap = 64;
    while (cap < 4 * entries) cap *= 2;
    shift_ = 64 - std::countr_zero(cap);
    mask_ = cap - 1;
    keys_.assign(cap, kEmpty);
    values_.resize(cap);
  }
  void insert(std::uint64_t key, std::int32_t value) {
    std::size_t i = home(key);
    while (keys_[i] != kEmpty && keys_[i] != key) i = (i + 1) & mask_;
    keys_[i] = key;
    values_[i] = value;
  }
  /// The value, or -1 when the key is absent.
  std::int32_t find(std::uint64_t key) const {
    for (std::size_t i = home(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return values_[i];
      if (keys_[i] == kEmpty) return -1;
    }
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  // no key packs to this
  std::size_t home(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_);
  }
  int shift_ = 58;
  std::size_t mask_ = 63;
  std::vector<std::uint64_t> keys_;
  std::vector<std::int32_t> values_;
};
}  // namespace

// The PCL octree holds a point counter per leaf (OctreePointCloudDensity), not a vector of
// point indices: per-leaf index vectors cost an allocation per voxel to build and to free.
// The octree decides which voxels are occupied and how full; each point's voxel is found
// again with the octree's own key formula (same bounding box, same resolution, same
// arithmetic), so sums, centroids and the order of the output are those of the index-vector
// version.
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
  pcl::octree::OctreePointCloudDensity<pcl::PointXYZ> octree(s_.resolution_m);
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
  // The box as the octree centred it on a power-of-two grid: the origin of its keys.
  double bx, by, bz, ex, ey, ez;
  octree.getBoundingBox(bx, by, bz, ex, ey, ez);
  const double res = octree.getResolution();

  struct Voxel {
    std::uint32_t x, y, z;
    int n;      ///< the octree's point counter
    int m = 0;  ///< points found in it again here (equal to n; the layout below uses m)
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    std::size_t first = 0;  ///< where its points start in `kept`
    bool keep = false;
  };
  std::vector<Voxel> voxels;
  voxels.reserve(octree.getLeafCount());
  for (auto it = octree.leaf_depth_begin(); it != octree.leaf_depth_end(); ++it) {
    const auto& key = it.getCurrentOctreeKey();
    const int n = static_cast<int>(it.getLeafContainer().getPointCounter());
    voxels.push_back({key.x, key.y, key.z, n});
  }
  out.voxels = voxels.size();
  VoxelIndex index(voxels.size());
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    index.insert(pack(voxels[i].x, voxels[i].y, voxels[i].z), static_cast<std::int32_t>(i));
  }
  // Each point's voxel, by OctreePointCloud::genOctreeKeyforPoint's formula; sums in point
  // order, as the index vectors held them.
  std::vector<std::int32_t> voxel_of(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    const auto kx = static_cast<std::uint32_t>((p.x() - bx) / res);
    const auto ky = static_cast<std::uint32_t>((p.y() - by) / res);
    const auto kz = static_cast<std::uint32_t>((p.z() - bz) / res);
    const std::int32_t id = index.find(pack(kx, ky, kz));
    voxel_of[i] = id;
    if (id >= 0) {
      voxels[static_cast<std::size_t>(id)].sum += p;
      ++voxels[static_cast<std::size_t>(id)].m;
    }
  }

  out.points.reserve(voxels.size());
  std::size_t n_kept = 0;
  for (auto& v : voxels) {
    bool keep = v.n >= s_.min_points_per_voxel;
    if (keep && s_.min_neighbours > 0) {
      int nb = 0;
      for (int dx = 0; dx <= 2 && nb < s_.min_neighbours; ++dx) {
        for (int dy = 0; dy <= 2 && nb < s_.min_neighbours; ++dy) {
          for (int dz = 0; dz <= 2; ++dz) {
            if (dx == 1 && dy == 1 && dz == 1) continue;
            // No voxel lies below key 0 (and unsigned keys must not wrap there).
            if ((v.x == 0 && dx == 0) || (v.y == 0 && dy == 0) || (v.z == 0 && dz == 0)) continue;
            nb += index.find(pack(v.x + dx - 1, v.y + dy - 1, v.z + dz - 1)) >= 0 ? 1 : 0;
          }
        }
      }
      keep = nb >= s_.min_neighbours;
    }
    v.keep = keep;
    if (keep) {
      out.points.push_back(v.sum / static_cast<float>(std::max(1, v.m)));
      v.first = n_kept;
      n_kept += static_cast<std::size_t>(v.m);
    } else {
      ++out.removed_voxels;
    }
  }
  // The kept points grouped by voxel in the octree's leaf order, each voxel's in input order.
  out.kept.resize(n_kept);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (voxel_of[i] < 0) continue;
    Voxel& v = voxels[static_cast<std::size_t>(voxel_of[i])];
    if (v.keep) out.kept[v.first++] = points[i];
  }
  return out;
}

}  // namespace iwm::soil_surface
