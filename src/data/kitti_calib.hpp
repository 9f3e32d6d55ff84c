#pragma once
// KITTI calibration files: lines "KEY: v1 v2 ..." (object and SemanticKITTI
// calib.txt, raw calib_*.txt with "R:", "T:" and text lines such as
// "calib_time: ..."), and 3x4 row-major matrices as rigid transforms.
#include <map>
#include <string>
#include <vector>

#include "data/types.hpp"

namespace roctomap::data {

// Every "KEY: numbers" line. Lines whose values are not all numbers are kept
// out of the map when `numeric_only` (e.g. calib_time); otherwise a value that
// does not parse is a DataError naming the file, line and key.
std::map<std::string, std::vector<double>> read_kitti_calib(const std::string& path,
                                                            bool numeric_only = true);

// The value of `key` with exactly `count` numbers; DataError naming the file
// and key when it is missing or has another count.
const std::vector<double>& calib_entry(const std::map<std::string, std::vector<double>>& calib,
                                       const std::string& key, size_t count, const std::string& path);

// A 3x4 row-major [R | t] (12 numbers) as a transform; DataError when R is
// not a rotation (|R^T R - I| > 1e-3).
Pose pose_from_3x4(const std::vector<double>& m, const std::string& path, const std::string& what);

}  // namespace roctomap::data
