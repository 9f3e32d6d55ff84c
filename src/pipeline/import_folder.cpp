// roctomap import folder: a folder of PCD / PLY / .bin scans with a times file.
#include <spdlog/spdlog.h>

#include "data/day_writer.hpp"
#include "data/scan_folder.hpp"
#include "data/semantickitti.hpp"
#include "pipeline/import_job.hpp"

namespace roctomap::pipeline {

ImportReport import_folder(const ImportFolderConfig& c) {
  const std::vector<std::string> files = data::list_scan_files(c.dir);
  data::DayFinish finish;
  finish.times = data::read_times(c.times);  // non-decreasing, errors name the line
  if (finish.times.size() != files.size())
    throw data::DataError(c.times, "has " + std::to_string(finish.times.size()) + " times for " + std::to_string(files.size()) +
                                       " scans in " + c.dir);
  if (!c.poses.empty()) {
    finish.poses = data::read_poses(c.poses);
    if (finish.poses.size() != files.size())
      throw data::DataError(c.poses, "has " + std::to_string(finish.poses.size()) + " poses for " +
                                         std::to_string(files.size()) + " scans in " + c.dir);
  }
  const size_t n = c.max_scans > 0 ? std::min(c.max_scans, files.size()) : files.size();
  finish.times.resize(n);
  if (!finish.poses.empty()) finish.poses.resize(n);

  data::DayWriter out(c.root, c.day);
  bool labelled = false;
  for (size_t i = 0; i < n; ++i) {
    const data::Scan s = data::read_scan_file(files[i]);
    if (s.size() == 0) throw data::DataError(files[i], "empty scan (no finite point)");
    labelled = !s.label.empty();
    out.add(s);
    if (c.progress && (i + 1) % std::max<size_t>(1, n / 10) == 0) spdlog::info("import: {}/{} scans", i + 1, n);
  }
  finish.start_note = "the times file's first time, rounded down to 0.1 s";
  ImportReport r;
  r.day_dir = out.commit(finish);
  r.scans = n;
  r.labelled = labelled;
  r.has_poses = !finish.poses.empty();
  r.notes = r.has_poses ? "poses from " + c.poses : "no poses file: poses.txt to be estimated (lidar odometry)";
  return r;
}

}  // namespace roctomap::pipeline
