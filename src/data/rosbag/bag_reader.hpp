#pragma once
// Point clouds and poses from a ROS 1 bag, read with Debian's ROS libraries
// (rosbag, sensor_msgs, nav_msgs, tf2); this header includes none of them, so
// only the roctomap_rosbag library links ROS.
//
// Clouds: sensor_msgs/PointCloud2 messages of one topic, in bag order, each
// decoded by decode_pointcloud2 (any field layout) and stamped with its
// header stamp. Poses of the lidar (lidar -> world), one of:
//   odometry    nav_msgs/Odometry of a topic: the base's pose in the odometry
//               frame, interpolated at the cloud's stamp, times the lidar's
//               mounting (base -> lidar): given, or from /tf_static (or /tf)
//               between the odometry's child frame and the cloud's frame, or
//               the identity when those frames are the same
//   tf          the transform fixed frame <- cloud frame at the cloud's stamp,
//               from every /tf and /tf_static message (tf2::BufferCore)
//   none        no poses (to be estimated later)
// Clouds outside the poses' time span (before the first odometry message,
// after the last transform) are skipped and counted.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "data/pointcloud2_decode.hpp"
#include "data/types.hpp"

namespace roctomap::data {

struct BagTopic {
  std::string name, type;
  size_t messages = 0;
};

// Every topic of the bag; DataError naming the file when it is not a bag.
std::vector<BagTopic> list_bag_topics(const std::string& path);

struct BagReadOptions {
  std::string cloud_topic;
  std::string odom_topic;               // "" : no odometry
  std::string fixed_frame;              // "" : no tf lookups (exclusive with odom_topic)
  std::optional<Pose> lidar_mount;      // T_base_lidar (lidar -> base); default: from tf (see above)
  size_t max_clouds = 0;                // stop after this many delivered clouds; 0: all
};

struct BagCloud {
  Scan scan;                 // points (sensor frame), intensity when present, time = header stamp (s)
  std::optional<Pose> pose;  // lidar -> world when poses were asked for
  size_t message = 0;        // 0-based index among the topic's messages
  std::string frame_id;
  DecodedCloud decoded;      // ring, per-point time, dropped count
};

struct BagReadReport {
  size_t clouds = 0;             // delivered
  size_t skipped_no_pose = 0;    // outside the poses' time span
  size_t dropped_points = 0;     // NaN or zero points
  std::string lidar_frame;       // of the first cloud
  std::string pose_source;       // for messages: "odometry /odom (base_link)", "tf map <- velodyne", "none"
};

// DataError naming the bag and, where it applies, the topic and message:
// a file that is not a bag, a topic that is not in the bag (the message lists
// the topics it has) or has another type, a cloud without x, y, z or with a
// bad layout, an empty cloud (no finite point), a stamp earlier than the
// previous cloud's (times going backwards), an odometry message with a
// non-finite pose, no lidar mounting to be found, frames tf cannot connect,
// or no cloud within the poses' time span.
BagReadReport read_bag_clouds(const std::string& path, const BagReadOptions& options,
                              const std::function<void(const BagCloud&)>& on_cloud);

}  // namespace roctomap::data
