#include "data/oxts.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace roctomap::data {
namespace fs = std::filesystem;

OxtsRecord read_oxts_record(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw DataError(path, "cannot open oxts record");
  std::vector<double> v;
  std::string tok;
  while (f >> tok) {
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') throw DataError(path, "value '" + tok + "' is not a number");
    v.push_back(x);
  }
  if (v.size() != 30) throw DataError(path, "expected 30 values, got " + std::to_string(v.size()));
  for (int k = 0; k < 6; ++k)
    if (!std::isfinite(v[k])) throw DataError(path, "value " + std::to_string(k) + " is NaN or infinite");
  return {v[0], v[1], v[2], v[3], v[4], v[5]};
}

std::vector<OxtsRecord> read_oxts_dir(const std::string& dir) {
  if (!fs::is_directory(dir)) throw DataError(dir, "oxts folder does not exist");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".txt") names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  std::vector<OxtsRecord> records;
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string stem = fs::path(names[i]).stem().string();
    const bool digits = !stem.empty() && std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!digits || std::stoull(stem) != i)
      throw DataError((fs::path(dir) / names[i]).string(), "expected frame " + std::to_string(i) + " (records must be 0..n-1)");
    records.push_back(read_oxts_record((fs::path(dir) / names[i]).string()));
  }
  return records;
}

namespace {

// The pose of a record in the Mercator frame of scale s.
Pose mercator_pose(const OxtsRecord& r, double scale) {
  constexpr double er = 6378137.0;  // earth radius (approx.) in metres
  Pose T = Pose::Identity();
  T.translation() << scale * er * r.lon * M_PI / 180.0, scale * er * std::log(std::tan((90.0 + r.lat) * M_PI / 360.0)), r.alt;
  T.linear() = (Eigen::AngleAxisd(r.yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(r.pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(r.roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

}  // namespace

OxtsOrigin oxts_origin(const OxtsRecord& first) { return {first, std::cos(first.lat * M_PI / 180.0)}; }

std::vector<Pose> oxts_to_imu_poses(const std::vector<OxtsRecord>& records, const OxtsOrigin& origin) {
  const Pose origin_inv = mercator_pose(origin.record, origin.mercator_scale).inverse();
  std::vector<Pose> poses;
  poses.reserve(records.size());
  for (const OxtsRecord& r : records) poses.push_back(origin_inv * mercator_pose(r, origin.mercator_scale));
  return poses;
}

std::vector<Pose> oxts_to_imu_poses(const std::vector<OxtsRecord>& records) {
  if (records.empty()) return {};
  return oxts_to_imu_poses(records, oxts_origin(records[0]));
}

std::vector<Pose> oxts_to_velo_poses(const std::vector<OxtsRecord>& records, const Pose& T_velo_imu) {
  std::vector<Pose> poses = oxts_to_imu_poses(records);
  const Pose T_imu_velo = T_velo_imu.inverse();
  for (Pose& p : poses) p = p * T_imu_velo;
  return poses;
}

}  // namespace roctomap::data
