#include "data/kitti_calib.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

namespace roctomap::data {

std::map<std::string, std::vector<double>> read_kitti_calib(const std::string& path, bool numeric_only) {
  std::ifstream f(path);
  if (!f) throw DataError(path, "cannot open calibration file");
  std::map<std::string, std::vector<double>> out;
  std::string line;
  int lineno = 0;
  while (std::getline(f, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const size_t colon = line.find(':');
    if (colon == std::string::npos)
      throw DataError(path, "line " + std::to_string(lineno) + ": expected 'KEY: values'");
    const std::string key = line.substr(0, colon);
    std::istringstream vs(line.substr(colon + 1));
    std::vector<double> values;
    std::string tok;
    bool numeric = true;
    while (vs >> tok) {
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0' || !std::isfinite(v)) {
        numeric = false;
        break;
      }
      values.push_back(v);
    }
    if (!numeric) {
      if (numeric_only) continue;
      throw DataError(path, "line " + std::to_string(lineno) + ": value of " + key + " is not a list of numbers");
    }
    out[key] = std::move(values);
  }
  return out;
}

const std::vector<double>& calib_entry(const std::map<std::string, std::vector<double>>& calib,
                                       const std::string& key, size_t count, const std::string& path) {
  auto it = calib.find(key);
  if (it == calib.end()) throw DataError(path, "missing calibration entry " + key);
  if (it->second.size() != count)
    throw DataError(path, "calibration entry " + key + " has " + std::to_string(it->second.size()) +
                              " values, expected " + std::to_string(count));
  return it->second;
}

Pose pose_from_3x4(const std::vector<double>& m, const std::string& path, const std::string& what) {
  if (m.size() != 12) throw DataError(path, what + ": expected 12 numbers, got " + std::to_string(m.size()));
  Eigen::Matrix3d R;
  R << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3)
    throw DataError(path, what + ": the rotation part is not orthonormal");
  Pose p = Pose::Identity();
  p.linear() = R;
  p.translation() << m[3], m[7], m[11];
  return p;
}

}  // namespace roctomap::data
