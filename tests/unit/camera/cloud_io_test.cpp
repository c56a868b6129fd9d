#include "iwm/camera/cloud_io.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

namespace iwm::camera {
namespace {

std::string tmp(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("iwm_camera_test_" + name)).string();
}

OrganizedCloud small_cloud(bool rgb) {
  OrganizedCloud c;
  c.width = 4;
  c.height = 3;
  for (int i = 0; i < 12; ++i) {
    c.xyz.emplace_back(0.01f * i, -0.02f * i, 0.5f + 0.001f * i);
    if (rgb) c.rgb.push_back({static_cast<std::uint8_t>(i), 20, 200});
  }
  c.xyz[5] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  return c;
}

TEST(CloudIo, PcdRoundTripBinaryAndAscii) {
  for (bool ascii : {false, true}) {
    for (bool rgb : {false, true}) {
      const auto c = small_cloud(rgb);
      const auto path = tmp(std::string("rt_") + (ascii ? "a" : "b") + (rgb ? "c" : "n") + ".pcd");
      save_pcd(path, c, ascii);
      const auto r = load_cloud(path);
      EXPECT_EQ(r.width, 4u);
      EXPECT_EQ(r.height, 3u);
      EXPECT_EQ(r.has_rgb(), rgb);
      EXPECT_FALSE(std::isfinite(r.xyz[5].x()));
      EXPECT_NEAR(r.xyz[7].z(), c.xyz[7].z(), 1e-6);
      if (rgb) {
        EXPECT_EQ(r.rgb[7][0], 7);
      }
    }
  }
}

TEST(CloudIo, PlyAsciiUnorganised) {
  const auto path = tmp("x.ply");
  std::ofstream f(path);
  f << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
       "property float z\nend_header\n0 0 1\n0.1 0 1\n0 0.1 1\n";
  f.close();
  const auto c = load_cloud(path);
  EXPECT_EQ(c.size(), 3u);
  EXPECT_EQ(c.height, 1u);
  EXPECT_NEAR(c.xyz[1].x(), 0.1f, 1e-6);
}

TEST(CloudIo, BadFilesThrowCloudIoError) {
  EXPECT_THROW(load_cloud(tmp("does_not_exist.pcd")), CloudIoError);
  const auto empty = tmp("empty.pcd");
  std::ofstream(empty).close();
  EXPECT_THROW(load_cloud(empty), CloudIoError);
  const auto junk = tmp("junk.pcd");
  std::ofstream(junk) << "this is not a point cloud\n\x01\x02\x03";
  EXPECT_THROW(load_cloud(junk), CloudIoError);
  const auto txt = tmp("cloud.txt");
  std::ofstream(txt) << "1 2 3\n";
  EXPECT_THROW(load_cloud(txt), CloudIoError);
  // A binary PCD cut short.
  const auto c = small_cloud(true);
  const auto full = tmp("trunc.pcd");
  save_pcd(full, c, false);
  std::filesystem::resize_file(full, std::filesystem::file_size(full) - 40);
  EXPECT_THROW(load_cloud(full), CloudIoError);
  // ASCII rows that disagree with COUNT, and a control byte inside a header line (found by
  // tests/fuzz: PCL's reader crashed on the first).
  const auto rows = tmp("rows.pcd");
  std::ofstream(rows) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                         "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n0.1 0.2 0.5\n0.1 0.2\n";
  EXPECT_THROW(load_cloud(rows), CloudIoError);
  const auto ctl = tmp("ctl.pcd");
  std::ofstream(ctl) << "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                        "WIDTH 1\nHEIGHT 1\x02VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n"
                        "0.1 0.2 0.5\n";
  EXPECT_THROW(load_cloud(ctl), CloudIoError);
  // A well-formed header with no points (found by tests/fuzz: PCL's conversion of an empty
  // cloud is undefined behaviour).
  const auto none = tmp("none.ply");
  std::ofstream(none) << "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                         "property float y\nproperty float z\nend_header\n";
  try {
    load_cloud(none);
    ADD_FAILURE() << "an empty cloud was accepted";
  } catch (const CloudIoError& e) {
    EXPECT_NE(std::string(e.what()).find("no points"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace iwm::camera
