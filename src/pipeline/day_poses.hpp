#pragma once
// Poses for every day of a run (infer, train fusion): a day with its own
// poses.txt uses it; a day without one has its poses estimated by lidar
// odometry, aligned to the map of the days before it (pipeline/day_odometry.hpp),
// and written into the run's output folder, OUT/poses/SS/poses.txt: the
// user's data folder is never changed. A rerun (or --resume) over the same
// output folder reuses the poses estimated before.
//
// The registration map of all the run's days (a loaded map's first) is
// built on the way, from every stride-th scan, so that the saved map can
// align later days.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "data/class_map.hpp"
#include "pipeline/day_odometry.hpp"

namespace roctomap::pipeline {

struct DayPoses {
  std::map<std::string, std::string> pose_files;  // estimated days: day -> OUT/poses/SS/poses.txt
  odometry::RegistrationMap map;                  // prior days, then the run's days
};

DayPoses prepare_day_poses(const std::string& root, const std::vector<std::string>& days, const std::string& out_dir,
                           const data::ClassMap& class_map, std::optional<odometry::RegistrationMap> prior,
                           size_t stride, const DayOdometryConfig& config, bool progress);

}  // namespace roctomap::pipeline
