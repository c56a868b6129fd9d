#pragma once
// PCD / PLY reading and writing of OrganizedCloud (PCL io lives only in cloud_io.cpp).

#include <stdexcept>
#include <string>

#include "iwm/camera/types.hpp"

namespace iwm::camera {

/// \brief Thrown when a cloud file is missing, unreadable, corrupt or lacks x/y/z.
class CloudIoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reads a PCD or PLY file (chosen by extension, case-insensitive): xyz or xyzrgb(a), ascii or
/// binary, organised or not. Unorganised clouds come back with height 1. Non-finite points are
/// kept as NaN. Throws CloudIoError.
OrganizedCloud load_cloud(const std::string& path);

/// Writes a PCD (binary unless `ascii`), organised as the cloud is, with rgb when it has colour.
/// Throws CloudIoError.
void save_pcd(const std::string& path, const OrganizedCloud& cloud, bool ascii = false);

}  // namespace iwm::camera
