#pragma once
// The registration map (odometry::RegistrationMap) inside a map file: the
// group /registration_map of map.h5, added to a saved semantic map. Its own
// format_version; a map file without the group (older files, maps of days
// that all had poses and no odometry) loads as before and has none.
//
//   /registration_map                 attrs format_version (1), voxel_size,
//                                     max_points_per_voxel, num_points (n), day_names [d]
//   /registration_map/points          float64 [n, 3], world frame, in insertion order
//   /registration_map/day_end         int64 [d]: points after each day
//   /registration_map/day_start       float64 [d, 4, 4]: each day's first pose
#include <optional>
#include <string>

#include "odometry/registration_map.hpp"

namespace roctomap::pipeline {

inline constexpr int64_t kRegistrationMapFormatVersion = 1;

// Adds the group to an existing HDF5 file (replacing one already there).
void write_registration_map(const std::string& path, const odometry::RegistrationMap& map);
// The map in the file, or none when it has no group; data::DataError naming
// the file for a damaged group or another version.
std::optional<odometry::RegistrationMap> read_registration_map(const std::string& path);

}  // namespace roctomap::pipeline
