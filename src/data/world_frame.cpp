#include "data/world_frame.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/atomic_file.hpp"
#include "data/kitti_calib.hpp"

namespace roctomap::data {
namespace fs = std::filesystem;
namespace {

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

double finite_number(const YAML::Node& node, const std::string& key, const std::string& path) {
  const YAML::Node v = node[key];
  if (!v || !v.IsScalar()) throw DataError(path, "missing key '" + key + "'");
  double x = 0;
  try {
    x = v.as<double>();
  } catch (const YAML::Exception&) {
    throw DataError(path, "'" + key + "' is not a number");
  }
  if (!std::isfinite(x)) throw DataError(path, "'" + key + "' is NaN or infinite");
  return x;
}

}  // namespace

std::string world_frame_path(const std::string& root) { return (fs::path(root) / "world_frame.yaml").string(); }

std::optional<KittiWorldFrame> read_world_frame(const std::string& path) {
  if (!fs::exists(path)) return std::nullopt;
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw DataError(path, std::string("malformed YAML: ") + e.what());
  }
  if (!doc.IsMap()) throw DataError(path, "expected a YAML map");
  const YAML::Node o = doc["oxts_origin"];
  if (!o || !o.IsMap()) throw DataError(path, "missing key 'oxts_origin'");
  KittiWorldFrame f;
  OxtsRecord& r = f.oxts_origin.record;
  r.lat = finite_number(o, "lat", path);
  r.lon = finite_number(o, "lon", path);
  r.alt = finite_number(o, "alt", path);
  r.roll = finite_number(o, "roll", path);
  r.pitch = finite_number(o, "pitch", path);
  r.yaw = finite_number(o, "yaw", path);
  f.oxts_origin.mercator_scale = finite_number(o, "mercator_scale", path);
  if (!(f.oxts_origin.mercator_scale > 0 && f.oxts_origin.mercator_scale <= 1))
    throw DataError(path, "mercator_scale must be in (0, 1] (cos of a latitude)");
  const YAML::Node m = doc["velo_from_imu"];
  if (!m || !m.IsSequence() || m.size() != 12) throw DataError(path, "'velo_from_imu' must be a list of 12 numbers");
  std::vector<double> v;
  for (size_t k = 0; k < 12; ++k) {
    YAML::Node one;
    one["v"] = m[k];
    v.push_back(finite_number(one, "v", path));
  }
  f.velo_from_imu = pose_from_3x4(v, path, "velo_from_imu");
  if (doc["first_day"]) f.first_day = doc["first_day"].as<std::string>("");
  return f;
}

void write_world_frame(const std::string& path, const KittiWorldFrame& f) {
  const OxtsRecord& r = f.oxts_origin.record;
  std::string text =
      "# The world frame of the days imported from KITTI raw drives (roctomap import kitti-raw):\n"
      "# the IMU frame at oxts_origin (Mercator scale mercator_scale), seen from the first day's\n"
      "# lidar (velo_from_imu, 3x4 row-major). Later drives are converted with these values.\n"
      "source: kitti_raw_oxts\n"
      "first_day: \"" + f.first_day + "\"\n"
      "oxts_origin:\n"
      "  lat: " + number(r.lat) + "\n  lon: " + number(r.lon) + "\n  alt: " + number(r.alt) +
      "\n  roll: " + number(r.roll) + "\n  pitch: " + number(r.pitch) + "\n  yaw: " + number(r.yaw) +
      "\n  mercator_scale: " + number(f.oxts_origin.mercator_scale) + "\nvelo_from_imu: [";
  const Eigen::Matrix4d M = f.velo_from_imu.matrix();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) text += number(M(i, j)) + (i == 2 && j == 3 ? "]\n" : ", ");
  core::write_text_atomic(path, text);
}

std::vector<Pose> kitti_world_velo_poses(const std::vector<OxtsRecord>& records, const Pose& velo_from_imu,
                                         const KittiWorldFrame& frame) {
  std::vector<Pose> poses = oxts_to_imu_poses(records, frame.oxts_origin);
  const Pose imu_from_velo = velo_from_imu.inverse();
  for (Pose& p : poses) p = frame.velo_from_imu * p * imu_from_velo;
  return poses;
}

}  // namespace roctomap::data
