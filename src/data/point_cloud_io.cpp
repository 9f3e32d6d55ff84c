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
#include <stdexcept>

#include "data/point_cloud_parse.hpp"
#include "core/atomic_file.hpp"
#include "core/classes.hpp"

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

// PCL reports its own errors on stderr; ours are exceptions naming the file.
void quiet_pcl() { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); }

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

}  // namespace

Scan read_point_cloud(const std::string& path, const PointCloudReadOptions& options) {
  const Format format = format_of(path);
  if (!std::filesystem::is_regular_file(path)) throw DataError(path, "cannot open point cloud file");
  const ParsedCloud cloud = format == Format::kPcd ? parse_pcd(path) : parse_ply(path);
  const bool with_label = !cloud.label.empty(), with_intensity = !cloud.intensity.empty();
  Scan s;
  s.xyz.reserve(3 * cloud.points);
  for (size_t i = 0; i < cloud.points; ++i) {
    const float* p = &cloud.xyz[3 * i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      if (options.drop_nan_points) continue;
      throw DataError(path, "point " + std::to_string(i) + " has a NaN or infinite coordinate");
    }
    s.xyz.insert(s.xyz.end(), p, p + 3);
    if (with_intensity) s.intensity.push_back(cloud.intensity[i]);
    if (!with_label) continue;
    const uint32_t raw = cloud.label[i];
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
  core::AtomicWrite out(path);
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
