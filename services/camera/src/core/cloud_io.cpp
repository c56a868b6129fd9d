#include "iwm/camera/cloud_io.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

namespace iwm::camera {

namespace {
std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

/// PCL's readers trust their input (a junk header can crash PCDReader), so the header is
/// checked here first: known keys, consistent FIELDS/SIZE/TYPE/COUNT, WIDTH*HEIGHT == POINTS,
/// x/y/z present and, for binary data, enough bytes after the header.
void validate_pcd_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CloudIoError("cannot open " + path);
  std::vector<std::string> fields;
  std::vector<long> sizes, counts;
  std::vector<std::string> types;
  long width = -1, height = -1, points = -1;
  std::string data;
  std::string line;
  std::size_t header_bytes = 0;
  int lines = 0;
  while (std::getline(in, line)) {
    header_bytes += line.size() + 1;
    if (++lines > 64) break;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    // PCL and this check must read the same header: a control byte inside a line (e.g.
    // 'HEIGHT 2\x02VIEWPOINT 0') tokenises differently in each.
    if (std::any_of(line.begin(), line.end(), [](char c) {
          const auto u = static_cast<unsigned char>(c);
          return (u < 0x20 && c != '\t') || u >= 0x7f;
        })) {
      throw CloudIoError("PCD header line has control or non-ASCII bytes: " + path);
    }
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") {
      for (std::string f; ls >> f;) fields.push_back(f);
    } else if (key == "SIZE") {
      for (long v; ls >> v;) sizes.push_back(v);
    } else if (key == "TYPE") {
      for (std::string t; ls >> t;) types.push_back(t);
    } else if (key == "COUNT") {
      for (long v; ls >> v;) counts.push_back(v);
    } else if (key == "WIDTH") {
      ls >> width;
    } else if (key == "HEIGHT") {
      ls >> height;
    } else if (key == "POINTS") {
      ls >> points;
    } else if (key == "DATA") {
      ls >> data;
      break;
    } else {
      throw CloudIoError("not a PCD file (unexpected header line '" + line.substr(0, 40) +
                         "'): " + path);
    }
  }
  if (data.empty()) throw CloudIoError("PCD header has no DATA line: " + path);
  if (data != "ascii" && data != "binary" && data != "binary_compressed") {
    throw CloudIoError("PCD DATA '" + data + "' unknown: " + path);
  }
  if (fields.empty() || sizes.size() != fields.size() || types.size() != fields.size()) {
    throw CloudIoError("PCD FIELDS/SIZE/TYPE disagree: " + path);
  }
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (counts.size() != fields.size()) throw CloudIoError("PCD COUNT disagrees: " + path);
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (sizes[i] != 1 && sizes[i] != 2 && sizes[i] != 4 && sizes[i] != 8) {
      throw CloudIoError("PCD SIZE invalid: " + path);
    }
    if (types[i] != "F" && types[i] != "I" && types[i] != "U") {
      throw CloudIoError("PCD TYPE invalid: " + path);
    }
    if (counts[i] < 1 || counts[i] > 1024) throw CloudIoError("PCD COUNT invalid: " + path);
  }
  for (const char* f : {"x", "y", "z"}) {
    if (std::find(fields.begin(), fields.end(), f) == fields.end()) {
      throw CloudIoError(std::string("PCD has no field ") + f + ": " + path);
    }
  }
  if (width < 0 || (height < 0 && points < 0))
    throw CloudIoError("PCD WIDTH/HEIGHT missing: " + path);
  if (height < 0) height = 1;
  if (points < 0) points = width * height;
  if (width * height != points || points <= 0 || points > 100'000'000) {
    throw CloudIoError("PCD WIDTH*HEIGHT != POINTS or no points: " + path);
  }
  if (data == "ascii") {
    // PCL's ASCII reader crashed on rows whose token count disagrees with COUNT (found by
    // tests/fuzz): every row must have exactly sum(COUNT) numbers, and there must be POINTS rows.
    long per_row = 0;
    for (long c : counts) per_row += c;
    long rows = 0;
    while (rows < points && std::getline(in, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty()) continue;
      std::istringstream ls(line);
      long tokens = 0;
      for (std::string tok; ls >> tok; ++tokens) {
        char* end = nullptr;
        std::strtod(tok.c_str(), &end);
        if (end == tok.c_str() || *end != '\0') {
          throw CloudIoError("PCD ascii row " + std::to_string(rows + 1) + " has a non-number '" +
                             tok.substr(0, 20) + "': " + path);
        }
      }
      if (tokens != per_row) {
        throw CloudIoError("PCD ascii row " + std::to_string(rows + 1) + " has " +
                           std::to_string(tokens) + " values, COUNT says " +
                           std::to_string(per_row) + ": " + path);
      }
      ++rows;
    }
    if (rows < points) {
      throw CloudIoError("PCD ascii data has " + std::to_string(rows) + " rows, POINTS says " +
                         std::to_string(points) + ": " + path);
    }
  }
  if (data == "binary") {
    long step = 0;
    for (std::size_t i = 0; i < fields.size(); ++i) step += sizes[i] * counts[i];
    const auto fsize = std::filesystem::file_size(path);
    if (fsize < header_bytes + static_cast<std::size_t>(points * step)) {
      throw CloudIoError("PCD binary data truncated: " + path);
    }
  }
}

/// Minimal PLY sanity check before PCL parses it.
void validate_ply_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) {
    throw CloudIoError("not a PLY file: " + path);
  }
  bool end = false, x = false, y = false, z = false, vertex = false;
  for (int i = 0; i < 200 && std::getline(in, line); ++i) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.rfind("element vertex", 0) == 0) vertex = true;
    if (line == "property float x" || line == "property double x") x = true;
    if (line == "property float y" || line == "property double y") y = true;
    if (line == "property float z" || line == "property double z") z = true;
    if (line == "end_header") {
      end = true;
      break;
    }
  }
  if (!end || !vertex || !x || !y || !z) {
    throw CloudIoError("PLY header without vertex x/y/z or end_header: " + path);
  }
}

bool has_field(const pcl::PCLPointCloud2& blob, const std::string& name) {
  return std::any_of(blob.fields.begin(), blob.fields.end(),
                     [&](const pcl::PCLPointField& f) { return f.name == name; });
}
}  // namespace

OrganizedCloud load_cloud(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw CloudIoError("cloud file not found: " + path);
  }
  if (std::filesystem::file_size(path, ec) == 0) throw CloudIoError("cloud file is empty: " + path);
  const std::string ext = lower_extension(path);
  pcl::PCLPointCloud2 blob;
  int rc = -1;
  try {
    if (ext == ".pcd") {
      validate_pcd_header(path);
      pcl::PCDReader reader;
      rc = reader.read(path, blob);
    } else if (ext == ".ply") {
      validate_ply_header(path);
      pcl::PLYReader reader;
      rc = reader.read(path, blob);
    } else {
      throw CloudIoError("unsupported cloud file extension '" + ext + "' (pcd or ply): " + path);
    }
  } catch (const CloudIoError&) {
    throw;
  } catch (const std::exception& e) {
    throw CloudIoError("cannot parse " + path + ": " + e.what());
  }
  if (rc < 0) throw CloudIoError("cannot parse " + path + " (corrupt or truncated)");
  if (!has_field(blob, "x") || !has_field(blob, "y") || !has_field(blob, "z")) {
    throw CloudIoError("cloud has no x/y/z fields: " + path);
  }
  const std::size_t n = static_cast<std::size_t>(blob.width) * blob.height;
  // An empty cloud is refused here: PCL's fromPCLPointCloud2 takes &cloud[0] of an empty vector
  // (undefined behaviour, found by tests/fuzz).
  if (n == 0) throw CloudIoError("cloud has no points (width*height is 0): " + path);
  if (blob.point_step == 0 || n > blob.data.size() / blob.point_step) {
    throw CloudIoError("cloud data shorter than width*height*point_step: " + path);
  }
  OrganizedCloud out;
  out.width = blob.width;
  out.height = std::max<std::uint32_t>(blob.height, 1);
  out.xyz.resize(n);
  const bool rgb = has_field(blob, "rgb") || has_field(blob, "rgba");
  if (rgb) {
    pcl::PointCloud<pcl::PointXYZRGB> c;
    pcl::fromPCLPointCloud2(blob, c);
    out.rgb.resize(n);
    for (std::size_t i = 0; i < n && i < c.size(); ++i) {
      out.xyz[i] = c[i].getVector3fMap();
      out.rgb[i] = {c[i].r, c[i].g, c[i].b};
    }
  } else {
    pcl::PointCloud<pcl::PointXYZ> c;
    pcl::fromPCLPointCloud2(blob, c);
    for (std::size_t i = 0; i < n && i < c.size(); ++i) out.xyz[i] = c[i].getVector3fMap();
  }
  if (out.xyz.size() != static_cast<std::size_t>(out.width) * out.height) {
    throw CloudIoError("cloud size does not match width*height: " + path);
  }
  return out;
}

void save_pcd(const std::string& path, const OrganizedCloud& cloud, bool ascii) {
  if (!cloud.valid_layout()) throw CloudIoError("save_pcd: cloud layout inconsistent");
  int rc = 0;
  if (cloud.has_rgb()) {
    pcl::PointCloud<pcl::PointXYZRGB> c(cloud.width, cloud.height);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      c[i].getVector3fMap() = cloud.xyz[i];
      c[i].r = cloud.rgb[i][0];
      c[i].g = cloud.rgb[i][1];
      c[i].b = cloud.rgb[i][2];
    }
    c.is_dense = false;
    rc = ascii ? pcl::io::savePCDFileASCII(path, c) : pcl::io::savePCDFileBinary(path, c);
  } else {
    pcl::PointCloud<pcl::PointXYZ> c(cloud.width, cloud.height);
    for (std::size_t i = 0; i < cloud.size(); ++i) c[i].getVector3fMap() = cloud.xyz[i];
    c.is_dense = false;
    rc = ascii ? pcl::io::savePCDFileASCII(path, c) : pcl::io::savePCDFileBinary(path, c);
  }
  if (rc < 0) throw CloudIoError("cannot write " + path);
}

}  // namespace iwm::camera
