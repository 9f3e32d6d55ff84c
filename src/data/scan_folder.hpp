#pragma once
// A plain folder of scans, as a robot's own tools write them: *.pcd, *.ply
// and *.bin (KITTI float32 x, y, z, reflectance) files, any case, in
// file-name order (numbers in the names are compared as numbers, so scan_9
// comes before scan_10).
#include <string>
#include <vector>

#include "data/types.hpp"

namespace roctomap::data {

// The scan files of `dir`, in order; DataError naming the folder when it does
// not exist or holds no scan file.
std::vector<std::string> list_scan_files(const std::string& dir);

// One scan file by its extension: .bin (velodyne_bin.hpp) or .pcd / .ply
// (point_cloud_io.hpp; NaN points, an organized cloud's "no return", dropped).
Scan read_scan_file(const std::string& path);

}  // namespace roctomap::data
