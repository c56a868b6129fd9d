// libFuzzer: the camera's PCD/PLY reader (services/camera/src/core/cloud_io.cpp, PCL io inside).
// The first byte picks the format; the rest is the file. Every input must either load into a
// consistent cloud or be refused with CloudIoError.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "iwm/camera/cloud_io.hpp"

namespace {
std::string path_for(bool ply) {
  static const std::string base = [] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir != nullptr && *dir != '\0' ? dir : "/tmp") + "/iwm_cloud_io_fuzz." +
           std::to_string(::getpid());
  }();
  return base + (ply ? ".ply" : ".pcd");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const bool ply = (data[0] & 1) != 0;
  const std::string path = path_for(ply);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    const iwm::camera::OrganizedCloud c = iwm::camera::load_cloud(path);
    if (!c.valid_layout()) __builtin_trap();
  } catch (const iwm::camera::CloudIoError&) {
  }
  std::remove(path.c_str());
  return 0;
}
