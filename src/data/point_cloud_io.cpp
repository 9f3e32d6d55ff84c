#include "data/point_cloud_io.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/exceptions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include "nn/atomic_file.hpp"
#include "train/classes.hpp"

namespace roctomap::data {
namespace {

enum class Format { kPcd, kPly };

Format format_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".pcd") return Format::kPcd;
  if (ext == ".ply") return Format::kPly;
  throw DataError(path, "unknown point cloud extension '" + ext + "' (expected .pcd or .ply)");
}

bool has_field(const pcl::PCLPointCloud2& blob, const std::string& name) {
  return std::any_of(blob.fields.begin(), blob.fields.end(), [&](const pcl::PCLPointField& f) { return f.name == name; });
}

// PCL reports its own errors on stderr; ours are exceptions naming the file.
void quiet_pcl() { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); }

// PCL 1.13's PCD reader crashes on some files that are not PCD (empty, or
// no header), so the header is checked here first: keywords, one SIZE, TYPE
// and COUNT per field, a DATA line, and for binary data enough bytes.
void check_pcd_header(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw DataError(path, "cannot open point cloud file");
  std::map<std::string, std::vector<std::string>> header;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    std::string key, tok;
    ss >> key;
    static const std::set<std::string> keys{"VERSION", "FIELDS", "COLUMNS", "SIZE", "TYPE", "COUNT",
                                            "WIDTH", "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
    if (!keys.count(key)) throw DataError(path, "corrupt PCD file: unexpected header line '" + line.substr(0, 40) + "'");
    while (ss >> tok) header[key].push_back(tok);
    if (key == "DATA") break;
  }
  if (!header.count("DATA")) throw DataError(path, "corrupt PCD file: no DATA line");
  for (const char* key : {"FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT"})
    if (!header.count(key)) throw DataError(path, std::string("corrupt PCD file: no ") + key + " line");
  const size_t nfields = header["FIELDS"].size();
  if (header["SIZE"].size() != nfields || header["TYPE"].size() != nfields ||
      (header.count("COUNT") && header["COUNT"].size() != nfields))
    throw DataError(path, "corrupt PCD file: SIZE, TYPE and COUNT need one entry per field");
  const std::string data = header["DATA"].empty() ? "" : header["DATA"][0];
  if (data != "ascii" && data != "binary" && data != "binary_compressed")
    throw DataError(path, "corrupt PCD file: unknown DATA '" + data + "'");
  if (data != "binary") return;  // PCL checks the others' lengths itself
  try {
    size_t point_bytes = 0;
    for (size_t k = 0; k < nfields; ++k)
      point_bytes += std::stoul(header["SIZE"][k]) * (header.count("COUNT") ? std::stoul(header["COUNT"][k]) : 1);
    const size_t points = std::stoul(header["WIDTH"][0]) * std::stoul(header["HEIGHT"][0]);
    const std::streamoff data_start = f.tellg();
    f.seekg(0, std::ios::end);
    if (data_start < 0 || static_cast<size_t>(f.tellg() - data_start) < points * point_bytes)
      throw DataError(path, "corrupt PCD file: binary data shorter than " + std::to_string(points) + " points");
  } catch (const std::logic_error&) {
    throw DataError(path, "corrupt PCD file: SIZE, COUNT, WIDTH or HEIGHT is not a number");
  }
}

// ASCII PLY, written here because PCL's ASCII PLY writer ignores its precision
// argument and prints 6 significant digits (0.2 mm steps at 100 m).
bool write_ascii_ply(const std::string& path, const Scan& scan, int digits) {
  std::ofstream f(path);
  f << "ply\nformat ascii 1.0\ncomment roctomap\nelement vertex " << scan.size()
    << "\nproperty float x\nproperty float y\nproperty float z\n";
  if (!scan.label.empty()) f << "property uint label\n";
  f << "end_header\n";
  f.precision(digits);
  for (size_t i = 0; i < scan.size(); ++i) {
    f << scan.xyz[3 * i] << ' ' << scan.xyz[3 * i + 1] << ' ' << scan.xyz[3 * i + 2];
    if (!scan.label.empty()) f << ' ' << static_cast<uint32_t>(scan.label[i]);
    f << '\n';
  }
  return static_cast<bool>(f);
}

// The blob's geometry must describe its data exactly before PCL's
// conversions index into it (they trust width, height and the steps; a file
// with HEIGHT 0 and data, for one, made them read out of bounds).
void check_layout(const std::string& path, const pcl::PCLPointCloud2& blob) {
  const uint64_t points = uint64_t{blob.width} * blob.height;
  if (points > (uint64_t{1} << 32)) throw DataError(path, "point cloud claims more than 2^32 points");
  if (points > 0 && blob.point_step == 0) throw DataError(path, "point cloud has points of zero size");
  if (uint64_t{blob.row_step} != uint64_t{blob.width} * blob.point_step)
    throw DataError(path, "point cloud row size does not match its width and point size");
  if (blob.data.size() != points * blob.point_step)
    throw DataError(path, "point cloud data (" + std::to_string(blob.data.size()) + " bytes) does not match " +
                              std::to_string(blob.width) + " x " + std::to_string(blob.height) + " points of " +
                              std::to_string(blob.point_step) + " bytes");
  for (const pcl::PCLPointField& f : blob.fields) {
    const int size = pcl::getFieldSize(f.datatype);
    if (size == 0) throw DataError(path, "point cloud field '" + f.name + "' has an unknown type");
    if (uint64_t{f.offset} + uint64_t(size) * std::max<uint32_t>(f.count, 1) > blob.point_step)
      throw DataError(path, "point cloud field '" + f.name + "' lies outside the point");
  }
}

}  // namespace

Scan read_point_cloud(const std::string& path, const PointCloudReadOptions& options) {
  const Format format = format_of(path);
  if (!std::filesystem::is_regular_file(path)) throw DataError(path, "cannot open point cloud file");
  if (format == Format::kPcd) check_pcd_header(path);
  quiet_pcl();
  pcl::PCLPointCloud2 blob;
  int rc = -1;
  try {
    rc = format == Format::kPcd ? pcl::io::loadPCDFile(path, blob) : pcl::io::loadPLYFile(path, blob);
  } catch (const pcl::PCLException& e) {
    throw DataError(path, std::string("corrupt point cloud file: ") + e.what());
  }
  if (rc < 0) throw DataError(path, "corrupt or unreadable point cloud file");
  if (!has_field(blob, "x") || !has_field(blob, "y") || !has_field(blob, "z"))
    throw DataError(path, "point cloud has no x, y, z fields");
  check_layout(path, blob);
  // No points: an empty scan. (PCL's conversions take &cloud[0] of the empty
  // cloud, which the second fuzz finding showed.)
  if (uint64_t{blob.width} * blob.height == 0) return Scan{};

  pcl::PointCloud<pcl::PointXYZ> xyz;
  pcl::fromPCLPointCloud2(blob, xyz);
  const bool with_label = has_field(blob, "label"), with_intensity = has_field(blob, "intensity");
  pcl::PointCloud<pcl::PointXYZL> labelled;
  pcl::PointCloud<pcl::PointXYZI> intense;
  if (with_label) pcl::fromPCLPointCloud2(blob, labelled);
  if (with_intensity) pcl::fromPCLPointCloud2(blob, intense);

  Scan s;
  s.xyz.reserve(3 * xyz.size());
  for (size_t i = 0; i < xyz.size(); ++i) {
    const pcl::PointXYZ& p = xyz[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      if (options.drop_nan_points) continue;
      throw DataError(path, "point " + std::to_string(i) + " has a NaN or infinite coordinate");
    }
    s.xyz.insert(s.xyz.end(), {p.x, p.y, p.z});
    if (with_intensity) s.intensity.push_back(intense[i].intensity);
    if (!with_label) continue;
    const uint32_t raw = labelled[i].label;
    if (options.raw_labels) {
      s.label.push_back(map_label(*options.raw_labels, raw));
      s.instance.push_back(raw >> 16);
    } else {
      const int32_t c = static_cast<int32_t>(raw);
      if (c < kIgnoreLabel || c >= kNumClasses)
        throw DataError(path, "label " + std::to_string(raw) + " of point " + std::to_string(i) +
                                  " is not a class id (-1.." + std::to_string(kNumClasses - 1) +
                                  "); raw dataset labels need a class map");
      s.label.push_back(c);
    }
  }
  return s;
}

void write_point_cloud(const std::string& path, const Scan& scan, bool binary) {
  const Format format = format_of(path);
  const size_t n = scan.size();
  if (n == 0) throw DataError(path, "cannot write an empty point cloud");
  const bool with_label = !scan.label.empty();
  if (with_label && scan.label.size() != n)
    throw DataError(path, "scan has " + std::to_string(scan.label.size()) + " labels for " + std::to_string(n) + " points");
  for (size_t i = 0; i < 3 * n; ++i)
    if (!std::isfinite(scan.xyz[i])) throw DataError(path, "point " + std::to_string(i / 3) + " is NaN or infinite");

  pcl::PCLPointCloud2 blob;
  if (with_label) {
    pcl::PointCloud<pcl::PointXYZL> cloud;
    cloud.resize(n);
    for (size_t i = 0; i < n; ++i) {
      cloud[i].x = scan.xyz[3 * i];
      cloud[i].y = scan.xyz[3 * i + 1];
      cloud[i].z = scan.xyz[3 * i + 2];
      cloud[i].label = static_cast<uint32_t>(scan.label[i]);
    }
    pcl::toPCLPointCloud2(cloud, blob);
  } else {
    pcl::PointCloud<pcl::PointXYZ> cloud;
    cloud.resize(n);
    for (size_t i = 0; i < n; ++i) cloud[i] = pcl::PointXYZ(scan.xyz[3 * i], scan.xyz[3 * i + 1], scan.xyz[3 * i + 2]);
    pcl::toPCLPointCloud2(cloud, blob);
  }

  quiet_pcl();
  nn::AtomicWrite out(path);
  constexpr int kFloatDigits = 9;  // round-trips float32 in ASCII
  int rc = -1;
  try {
    if (format == Format::kPcd) {
      pcl::PCDWriter w;
      rc = binary ? w.writeBinary(out.temp(), blob) : w.writeASCII(out.temp(), blob, Eigen::Vector4f::Zero(),
                                                                  Eigen::Quaternionf::Identity(), kFloatDigits);
    } else {
      pcl::PLYWriter w;
      if (binary)
        rc = w.writeBinary(out.temp(), blob, Eigen::Vector4f::Zero(), Eigen::Quaternionf::Identity(), false);
      else
        rc = write_ascii_ply(out.temp(), scan, kFloatDigits) ? 0 : -1;
    }
  } catch (const pcl::PCLException& e) {
    throw DataError(path, std::string("write failed: ") + e.what());
  }
  if (rc < 0) throw DataError(path, "write failed");
  out.commit();
}

}  // namespace roctomap::data
