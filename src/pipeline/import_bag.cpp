// roctomap import bag: a ROS 1 bag's point clouds (and poses) as one day.
#include <spdlog/spdlog.h>

#include <stdexcept>

#include "data/day_writer.hpp"
#include "pipeline/import_job.hpp"
#ifdef ROCTOMAP_HAVE_ROSBAG
#include "data/rosbag/bag_reader.hpp"
#endif

namespace roctomap::pipeline {

#ifdef ROCTOMAP_HAVE_ROSBAG
bool bag_import_available() { return true; }

ImportReport import_bag(const ImportBagConfig& c) {
  if (!c.odom_topic.empty() && !c.fixed_frame.empty())
    throw std::invalid_argument("import bag: give an odometry topic or a fixed frame, not both");
  data::BagReadOptions o;
  o.cloud_topic = c.cloud_topic;
  o.odom_topic = c.odom_topic;
  o.fixed_frame = c.fixed_frame;
  o.lidar_mount = c.lidar_mount;
  o.max_clouds = c.max_scans;
  size_t total = 0;
  for (const data::BagTopic& t : data::list_bag_topics(c.bag))
    if (t.name == c.cloud_topic) total = c.max_scans > 0 ? std::min(c.max_scans, t.messages) : t.messages;

  data::DayWriter out(c.root, c.day);
  data::DayFinish finish;
  const data::BagReadReport report = data::read_bag_clouds(c.bag, o, [&](const data::BagCloud& cloud) {
    out.add(cloud.scan);
    finish.times.push_back(cloud.scan.time);
    if (cloud.pose) finish.poses.push_back(*cloud.pose);
    if (c.progress && total > 0 && out.size() % std::max<size_t>(1, total / 10) == 0)
      spdlog::info("import: {}/{} clouds", out.size(), total);
  });
  finish.start_note = "s, the first cloud's header stamp rounded down to 0.1 s";
  ImportReport r;
  r.day_dir = out.commit(finish);
  r.scans = report.clouds;
  r.has_poses = !finish.poses.empty();
  r.notes = "lidar frame '" + report.lidar_frame + "', poses: " + report.pose_source +
            (r.has_poses ? "" : " (poses.txt to be estimated: lidar odometry)");
  if (report.skipped_no_pose > 0)
    r.notes += "; " + std::to_string(report.skipped_no_pose) + " clouds outside the poses' time span skipped";
  if (report.dropped_points > 0) r.notes += "; " + std::to_string(report.dropped_points) + " NaN or zero points dropped";
  return r;
}
#else
bool bag_import_available() { return false; }

ImportReport import_bag(const ImportBagConfig&) {
  throw std::runtime_error(
      "import bag: this roctomap was built without the ROS 1 bag libraries (librosbag-dev, libsensor-msgs-dev, "
      "libnav-msgs-dev, libtf2-msgs-dev, libtf2-dev: scripts/setup.sh installs them; then rebuild)");
}
#endif

}  // namespace roctomap::pipeline
