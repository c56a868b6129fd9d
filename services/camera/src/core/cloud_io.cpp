#include "iwm/camera/cloud_io.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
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
/// The integers of a PCD header line after its key; a token that is not an integer in
/// [0, 10^9] is refused (operator>> would stop silently, or saturate, where PCL reads on).
std::vector<long> header_ints(std::istringstream& ls, const std::string& key,
                              const std::string& path) {
  std::vector<long> out;
  for (std::string tok; ls >> tok;) {
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(tok.c_str(), &end, 10);
    if (end == tok.c_str() || *end != '\0' || errno == ERANGE || v < 0 || v > 1'000'000'000) {
      throw CloudIoError("PCD " + key + " value '" + tok.substr(0, 20) + "' is not a count: " +
                         path);
    }
    out.push_back(v);
  }
  return out;
}

/// The single integer of a PCD header line (WIDTH, HEIGHT, POINTS).
long header_int(std::istringstream& ls, const std::string& key, const std::string& path) {
  const auto v = header_ints(ls, key, path);
  if (v.size() != 1) throw CloudIoError("PCD " + key + " needs one value: " + path);
  return v[0];
}

/// A header line of plain text: no control byte but tab, nothing above ASCII.
bool plain_text(const std::string& line) {
  return std::none_of(line.begin(), line.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return (u < 0x20 && c != '\t') || u >= 0x7f;
  });
}

/// Reads a PCD file itself (ascii and binary; every byte checked), or, for binary_compressed,
/// validates the header and returns nothing so PCL decompresses it. pcl::PCDReader (1.13) crashed
/// on many malformed files tests/fuzz made (tests/fuzz/crashes/cloud_io_pcd_*), so untrusted
/// ascii/binary files never reach it.
std::optional<OrganizedCloud> read_pcd(const std::string& path) {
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
    if (line.empty()) continue;
    // PCL and this check must read the same header: a control byte inside a line (e.g.
    // 'HEIGHT 2\x02VIEWPOINT 0'), even in a comment, tokenises differently in each, and PCL's
    // reader dereferenced null on such files (found by tests/fuzz). A PCD header is plain text.
    if (!plain_text(line)) {
      throw CloudIoError("PCD header line has control or non-ASCII bytes: " + path);
    }
    if (line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") {
      for (std::string f; ls >> f;) fields.push_back(f);
    } else if (key == "SIZE") {
      sizes = header_ints(ls, key, path);
    } else if (key == "TYPE") {
      for (std::string t; ls >> t;) types.push_back(t);
    } else if (key == "COUNT") {
      counts = header_ints(ls, key, path);
    } else if (key == "WIDTH") {
      width = header_int(ls, key, path);
    } else if (key == "HEIGHT") {
      height = header_int(ls, key, path);
    } else if (key == "POINTS") {
      points = header_int(ls, key, path);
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
    // PCL knows float32/float64 only; an 'F' of another size has no PCL datatype and its reader
    // dereferenced null on it (found by tests/fuzz).
    if (types[i] == "F" && sizes[i] != 4 && sizes[i] != 8) {
      throw CloudIoError("PCD field '" + fields[i] + "': TYPE F needs SIZE 4 or 8: " + path);
    }
    // Point clouds of a camera have scalar fields; PCL's reader dereferenced null on files
    // with COUNT > 1 that the fuzzer made (tests/fuzz/crashes), so array fields are refused.
    if (counts[i] != 1) {
      throw CloudIoError("PCD field '" + fields[i] + "' has COUNT " + std::to_string(counts[i]) +
                         " (only scalar fields, COUNT 1, are read): " + path);
    }
  }
  for (const char* f : {"x", "y", "z"}) {
    if (std::find(fields.begin(), fields.end(), f) == fields.end()) {
      throw CloudIoError(std::string("PCD has no field ") + f + ": " + path);
    }
  }
  if (width < 0 || (height < 0 && points < 0))
    throw CloudIoError("PCD WIDTH/HEIGHT missing: " + path);
  // Bounded before they are multiplied (a header value of 10^60 reads as LONG_MAX).
  constexpr long kMaxPoints = 100'000'000;
  if (width > kMaxPoints || height > kMaxPoints || points > kMaxPoints) {
    throw CloudIoError("PCD WIDTH/HEIGHT/POINTS above " + std::to_string(kMaxPoints) + ": " + path);
  }
  if (height < 0) height = 1;
  if (points < 0) points = width * height;
  if (width * height != points || points <= 0 || points > kMaxPoints) {
    throw CloudIoError("PCD WIDTH*HEIGHT != POINTS or no points: " + path);
  }
  // Every COUNT is 1 (checked above): a point has one value per field.
  const long per_row = static_cast<long>(fields.size());
  std::vector<double> values;  // ascii: row-major, per_row values per point
  if (data == "ascii") {
    // PCL's ASCII reader crashed on rows whose token count disagrees with COUNT (found by
    // tests/fuzz): every row must have one number per field, and there must be POINTS rows.
    values.reserve(static_cast<std::size_t>(points * per_row));
    long rows = 0;
    while (rows < points && std::getline(in, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty()) continue;
      std::istringstream ls(line);
      long tokens = 0;
      for (std::string tok; ls >> tok; ++tokens) {
        char* end = nullptr;
        const double v = std::strtod(tok.c_str(), &end);
        values.push_back(v);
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
    for (char c; in.get(c);) {
      if (!std::isspace(static_cast<unsigned char>(c))) {
        throw CloudIoError("PCD ascii data goes on after its POINTS rows: " + path);
      }
    }
  }
  std::vector<std::uint8_t> bytes;
  long step = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) step += sizes[i] * counts[i];
  if (data == "binary") {
    const auto fsize = std::filesystem::file_size(path);
    if (fsize < header_bytes + static_cast<std::size_t>(points * step)) {
      throw CloudIoError("PCD binary data truncated: " + path);
    }
    bytes.resize(static_cast<std::size_t>(points * step));
    std::ifstream body(path, std::ios::binary);
    body.seekg(static_cast<std::streamoff>(header_bytes));
    if (!body.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()))) {
      throw CloudIoError("PCD binary data truncated: " + path);
    }
  }
  if (data == "binary_compressed") return std::nullopt;  // PCL decompresses (header checked)

  // Column (ascii) / byte offset (binary) of each field; x, y, z must be floats.
  auto index_of = [&](const std::string& name) -> long {
    const auto it = std::find(fields.begin(), fields.end(), name);
    return it == fields.end() ? -1 : static_cast<long>(it - fields.begin());
  };
  std::vector<long> offset(fields.size(), 0);
  for (std::size_t i = 1; i < fields.size(); ++i) offset[i] = offset[i - 1] + sizes[i - 1];
  const long xi = index_of("x"), yi = index_of("y"), zi = index_of("z");
  for (long i : {xi, yi, zi}) {
    if (types[i] != "F") throw CloudIoError("PCD x/y/z must be TYPE F: " + path);
  }
  long ci = index_of("rgb");
  if (ci < 0) ci = index_of("rgba");
  if (ci >= 0 && sizes[ci] != 4) throw CloudIoError("PCD rgb must be 4 bytes: " + path);
  auto float_at = [&](long point, long field) -> float {
    if (data == "ascii") return static_cast<float>(values[point * per_row + field]);
    const std::uint8_t* b = bytes.data() + point * step + offset[field];
    if (sizes[field] == 8) {
      double d;
      std::memcpy(&d, b, 8);
      return static_cast<float>(d);
    }
    float f;
    std::memcpy(&f, b, 4);
    return f;
  };
  auto rgb_at = [&](long point) -> Rgb {
    std::uint32_t packed = 0;
    if (data == "ascii") {
      const double v = values[point * per_row + ci];
      if (types[ci] == "F") {
        const float f = static_cast<float>(v);
        std::memcpy(&packed, &f, 4);
      } else {
        packed = static_cast<std::uint32_t>(std::clamp(v, 0.0, 4294967295.0));
      }
    } else {
      std::memcpy(&packed, bytes.data() + point * step + offset[ci], 4);
    }
    return {static_cast<std::uint8_t>((packed >> 16) & 0xff),
            static_cast<std::uint8_t>((packed >> 8) & 0xff),
            static_cast<std::uint8_t>(packed & 0xff)};
  };
  OrganizedCloud out;
  out.width = static_cast<std::uint32_t>(width);
  out.height = static_cast<std::uint32_t>(height);
  out.xyz.resize(static_cast<std::size_t>(points));
  if (ci >= 0) out.rgb.resize(static_cast<std::size_t>(points));
  for (long p = 0; p < points; ++p) {
    out.xyz[p] = Eigen::Vector3f(float_at(p, xi), float_at(p, yi), float_at(p, zi));
    if (ci >= 0) out.rgb[p] = rgb_at(p);
  }
  return out;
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
    // Plain-text lines of the known keywords only: PCL's PLY parser aborts (assert) on some
    // malformed ones, e.g. an obj_info line (found by tests/fuzz).
    if (!plain_text(line)) {
      throw CloudIoError("PLY header line has control or non-ASCII bytes: " + path);
    }
    {
      std::istringstream ks(line);
      std::string key;
      ks >> key;
      if (key != "format" && key != "comment" && key != "element" && key != "property" &&
          key != "end_header") {
        throw CloudIoError("PLY header line '" + line.substr(0, 40) + "' is not understood: " +
                           path);
      }
    }
    if (line.rfind("element vertex", 0) == 0) {
      // PCL allocates the vertex count it reads: bound it by what the file can hold (a vertex
      // has x, y and z, at least 3 bytes in any format), so a tiny file cannot claim billions.
      std::istringstream ls(line.substr(14));
      const long n = header_int(ls, "element vertex", path);
      if (n > 100'000'000 || 3 * n > static_cast<long>(std::filesystem::file_size(path))) {
        throw CloudIoError("PLY claims " + std::to_string(n) + " vertices, more than the file holds: " +
                           path);
      }
      vertex = true;
    }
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
      if (auto own = read_pcd(path)) return *std::move(own);
      pcl::PCDReader reader;  // binary_compressed, header already checked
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
