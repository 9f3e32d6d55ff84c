#include "data/rosbag/bag_reader.hpp"

#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2/buffer_core.h>
#include <tf2/exceptions.h>
#include <tf2_msgs/TFMessage.h>

#include <algorithm>
#include <numeric>
#include <cmath>
#include <limits>

#include "data/trajectory.hpp"

namespace roctomap::data {
namespace {

void open_bag(rosbag::Bag& bag, const std::string& path) {
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw DataError(path, std::string("cannot read ROS bag: ") + e.what());
  }
}

// The topic's type; DataError listing the bag's topics when it is absent.
std::string topic_type(const std::string& path, const std::vector<BagTopic>& topics, const std::string& topic) {
  for (const BagTopic& t : topics)
    if (t.name == topic) return t.type;
  std::string have;
  for (const BagTopic& t : topics) have += (have.empty() ? "" : ", ") + t.name + " (" + t.type + ")";
  throw DataError(path, "topic " + topic + " is not in the bag (topics: " + (have.empty() ? "none" : have) + ")");
}

void require_type(const std::string& path, const std::vector<BagTopic>& topics, const std::string& topic,
                  const std::string& type) {
  const std::string have = topic_type(path, topics, topic);
  if (have != type) throw DataError(path, "topic " + topic + " has type " + have + ", not " + type);
}

Pose pose_of(const geometry_msgs::Point& p, const geometry_msgs::Quaternion& q, const std::string& path,
             const std::string& where) {
  Eigen::Quaterniond r(q.w, q.x, q.y, q.z);
  const double n = r.norm();
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || !std::isfinite(n) || n < 1e-6)
    throw DataError(path, where + ": pose is not finite or its quaternion is zero");
  Pose T = Pose::Identity();
  T.translation() << p.x, p.y, p.z;
  T.linear() = r.normalized().toRotationMatrix();
  return T;
}

Pose pose_of(const geometry_msgs::Transform& t) {
  geometry_msgs::Point p;
  p.x = t.translation.x, p.y = t.translation.y, p.z = t.translation.z;
  return pose_of(p, t.rotation, "", "transform");
}

bool is_tf_topic(const std::string& name) { return name == "/tf" || name == "tf" || name == "/tf_static" || name == "tf_static"; }
bool is_static_topic(const std::string& name) { return name == "/tf_static" || name == "tf_static"; }

// Every /tf and /tf_static transform into one buffer spanning the bag.
void fill_tf(rosbag::Bag& bag, const std::vector<BagTopic>& topics, tf2::BufferCore& buffer, const std::string& path) {
  std::vector<std::string> names;
  for (const BagTopic& t : topics)
    if (is_tf_topic(t.name) && t.type == "tf2_msgs/TFMessage") names.push_back(t.name);
  if (names.empty()) return;
  rosbag::View view(bag, rosbag::TopicQuery(names));
  for (const rosbag::MessageInstance& m : view) {
    const auto msg = m.instantiate<tf2_msgs::TFMessage>();
    if (!msg) continue;
    const bool is_static = is_static_topic(m.getTopic());
    for (const geometry_msgs::TransformStamped& t : msg->transforms) {
      try {
        (void)pose_of(t.transform);
      } catch (const DataError&) {
        throw DataError(path, "topic " + m.getTopic() + ": transform " + t.header.frame_id + " <- " + t.child_frame_id +
                                  " is not finite or its quaternion is zero");
      }
      buffer.setTransform(t, "bag", is_static);
    }
  }
}

CloudLayout layout_of(const sensor_msgs::PointCloud2& c) {
  CloudLayout l;
  l.height = c.height;
  l.width = c.width;
  l.point_step = c.point_step;
  l.row_step = c.row_step;
  l.is_bigendian = c.is_bigendian != 0;
  for (const sensor_msgs::PointField& f : c.fields) l.fields.push_back({f.name, f.offset, f.datatype, f.count});
  return l;
}

}  // namespace

std::vector<BagTopic> list_bag_topics(const std::string& path) {
  rosbag::Bag bag;
  open_bag(bag, path);
  rosbag::View view(bag);
  std::vector<BagTopic> topics;
  for (const rosbag::ConnectionInfo* c : view.getConnections()) {
    auto it = std::find_if(topics.begin(), topics.end(), [&](const BagTopic& t) { return t.name == c->topic; });
    if (it == topics.end()) topics.push_back({c->topic, c->datatype, 0});
  }
  for (BagTopic& t : topics) t.messages = rosbag::View(bag, rosbag::TopicQuery(t.name)).size();
  std::sort(topics.begin(), topics.end(), [](const BagTopic& a, const BagTopic& b) { return a.name < b.name; });
  return topics;
}

BagReadReport read_bag_clouds(const std::string& path, const BagReadOptions& o,
                              const std::function<void(const BagCloud&)>& on_cloud) {
  if (!o.odom_topic.empty() && !o.fixed_frame.empty())
    throw std::invalid_argument("read_bag_clouds: odometry topic and fixed frame exclude each other");
  const std::vector<BagTopic> topics = list_bag_topics(path);
  require_type(path, topics, o.cloud_topic, "sensor_msgs/PointCloud2");
  if (!o.odom_topic.empty()) require_type(path, topics, o.odom_topic, "nav_msgs/Odometry");
  rosbag::Bag bag;
  open_bag(bag, path);

  BagReadReport report;
  report.pose_source = "none";
  // tf over the whole bag (also where the odometry's lidar mounting comes from).
  const bool need_tf = !o.fixed_frame.empty() || (!o.odom_topic.empty() && !o.lidar_mount);
  // Cache the whole bag: no transform is dropped while the clouds are read.
  double span = 0;
  {
    rosbag::View all(bag);
    span = all.size() > 0 ? (all.getEndTime() - all.getBeginTime()).toSec() : 0;
  }
  tf2::BufferCore buffer(ros::Duration(span + 3600.0));
  if (need_tf) fill_tf(bag, topics, buffer, path);

  // Odometry: the base's poses, sorted by stamp.
  std::vector<StampedPose> odom;
  std::string base_frame;
  if (!o.odom_topic.empty()) {
    size_t i = 0;
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(o.odom_topic))) {
      const auto msg = m.instantiate<nav_msgs::Odometry>();
      const std::string where = "topic " + o.odom_topic + ", message " + std::to_string(i++);
      if (!msg) throw DataError(path, where + ": not a nav_msgs/Odometry");
      odom.push_back({msg->header.stamp.toSec(), pose_of(msg->pose.pose.position, msg->pose.pose.orientation, path, where)});
      if (base_frame.empty()) base_frame = msg->child_frame_id;
    }
    // By time, ties in bag order. Not std::stable_sort on the poses
    // themselves: g++ 12's temporary buffer comes from plain operator new,
    // not aligned for Eigen's fixed-size types with AVX-512 (64 bytes), and
    // the aligned moves into it crashed.
    std::vector<size_t> order(odom.size());
    std::iota(order.begin(), order.end(), size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return odom[a].time < odom[b].time; });
    std::vector<StampedPose> sorted;
    sorted.reserve(odom.size());
    for (const size_t k : order) sorted.push_back(odom[k]);
    odom = std::move(sorted);
    report.pose_source = "odometry " + o.odom_topic + (base_frame.empty() ? "" : " (" + base_frame + ")");
  } else if (!o.fixed_frame.empty()) {
    report.pose_source = "tf " + o.fixed_frame;
  }

  std::optional<Pose> mount = o.lidar_mount;
  size_t index = 0;
  double last_stamp = -std::numeric_limits<double>::infinity();
  BagCloud cloud;
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(o.cloud_topic))) {
    if (o.max_clouds > 0 && report.clouds >= o.max_clouds) break;
    const std::string where = "topic " + o.cloud_topic + ", message " + std::to_string(index);
    const auto msg = m.instantiate<sensor_msgs::PointCloud2>();
    if (!msg) throw DataError(path, where + ": not a sensor_msgs/PointCloud2");
    cloud.message = index++;
    cloud.frame_id = msg->header.frame_id;
    const double stamp = msg->header.stamp.toSec();
    if (stamp < last_stamp)
      throw DataError(path, where + ": stamp " + std::to_string(stamp) + " s is earlier than the previous cloud's (" +
                                std::to_string(last_stamp) + " s): times go backwards");
    last_stamp = stamp;

    decode_pointcloud2(layout_of(*msg), msg->data.data(), msg->data.size(), path + ": " + where,
                       cloud.decoded);
    if (cloud.decoded.size() == 0)
      throw DataError(path, where + ": empty cloud (" + std::to_string(cloud.decoded.dropped) + " points, none finite and non-zero)");
    if (report.lidar_frame.empty()) report.lidar_frame = cloud.frame_id;

    // The lidar's pose at the stamp.
    cloud.pose.reset();
    if (!odom.empty()) {
      if (!mount) {
        if (cloud.frame_id == base_frame || base_frame.empty() || cloud.frame_id.empty()) {
          mount = Pose::Identity();
        } else {
          try {
            mount = pose_of(buffer.lookupTransform(base_frame, cloud.frame_id, ros::Time(0)).transform);
          } catch (const tf2::TransformException& e) {
            throw DataError(path, "no mounting of the lidar frame '" + cloud.frame_id + "' on the odometry's frame '" +
                                      base_frame + "' in /tf_static or /tf (" + e.what() + "); give it as an option");
          }
        }
      }
      const std::optional<Pose> base = interpolate_pose(odom, stamp);
      if (base) cloud.pose = *base * *mount;
    } else if (!o.fixed_frame.empty()) {
      if (cloud.frame_id.empty()) throw DataError(path, where + ": the cloud has no frame_id to look up in tf");
      try {
        cloud.pose = pose_of(buffer.lookupTransform(o.fixed_frame, cloud.frame_id, msg->header.stamp).transform);
      } catch (const tf2::ExtrapolationException&) {
        // outside the transforms' time span: skipped below
      } catch (const tf2::TransformException& e) {
        throw DataError(path, where + ": no transform " + o.fixed_frame + " <- " + cloud.frame_id + " in /tf, /tf_static (" +
                                  e.what() + ")");
      }
    }
    if ((!o.odom_topic.empty() || !o.fixed_frame.empty()) && !cloud.pose) {
      ++report.skipped_no_pose;
      continue;
    }

    Scan& s = cloud.scan;
    s.xyz.swap(cloud.decoded.xyz);
    s.intensity.swap(cloud.decoded.intensity);
    s.time = stamp;
    s.index = static_cast<int64_t>(cloud.message);
    report.dropped_points += cloud.decoded.dropped;
    on_cloud(cloud);
    // Hand the buffers back for the next message.
    s.xyz.swap(cloud.decoded.xyz);
    s.intensity.swap(cloud.decoded.intensity);
    ++report.clouds;
  }
  if (index == 0) throw DataError(path, "topic " + o.cloud_topic + " has no messages");
  if (report.clouds == 0)
    throw DataError(path, "no cloud of topic " + o.cloud_topic + " lies within the time span of the poses (" +
                              report.pose_source + "): " + std::to_string(report.skipped_no_pose) + " skipped");
  return report;
}

}  // namespace roctomap::data
