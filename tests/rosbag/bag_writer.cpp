#include "rosbag/bag_writer.hpp"

#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <sensor_msgs/PointCloud2.h>
#include <tf2_msgs/TFMessage.h>

#include <cstring>

namespace roctomap::testing {
namespace {

void add_field(sensor_msgs::PointCloud2& c, const std::string& name, uint32_t offset, uint8_t type) {
  sensor_msgs::PointField f;
  f.name = name;
  f.offset = offset;
  f.datatype = type;
  f.count = 1;
  c.fields.push_back(f);
}

geometry_msgs::Transform transform_of(const data::Pose& T) {
  geometry_msgs::Transform t;
  t.translation.x = T.translation().x(), t.translation.y = T.translation().y(), t.translation.z = T.translation().z();
  const Eigen::Quaterniond q(T.rotation());
  t.rotation.w = q.w(), t.rotation.x = q.x(), t.rotation.y = q.y(), t.rotation.z = q.z();
  return t;
}

sensor_msgs::PointCloud2 cloud_message(const TestCloud& tc) {
  sensor_msgs::PointCloud2 c;
  c.header.stamp = ros::Time(tc.stamp + tc.header_offset);
  c.header.frame_id = tc.frame;
  const uint32_t vs = tc.float64 ? 8 : 4;
  const uint8_t vt = tc.float64 ? sensor_msgs::PointField::FLOAT64 : sensor_msgs::PointField::FLOAT32;
  uint32_t off = 0;
  add_field(c, "x", off, vt), off += vs;
  add_field(c, "y", off, vt), off += vs;
  if (!tc.without_z) add_field(c, "z", off, vt);
  off += vs;
  const uint32_t intensity_at = off;
  if (!tc.intensity.empty()) add_field(c, "intensity", off, sensor_msgs::PointField::FLOAT32), off += 4;
  const uint32_t extras_at = off;
  if (tc.velodyne_extras) {
    add_field(c, "ring", off, sensor_msgs::PointField::UINT16), off += 2;
    add_field(c, "time", off, sensor_msgs::PointField::FLOAT32), off += 4;
  }
  const size_t n = tc.xyz.size() / 3;
  c.height = 1;
  c.width = static_cast<uint32_t>(n);
  c.point_step = off;
  c.row_step = off * c.width;
  c.is_bigendian = false;
  c.is_dense = true;
  c.data.assign(static_cast<size_t>(c.row_step), 0);
  for (size_t i = 0; i < n; ++i) {
    uint8_t* p = c.data.data() + i * off;
    for (int k = 0; k < 3; ++k) {
      if (tc.float64) {
        const double v = tc.xyz[3 * i + k];
        std::memcpy(p + k * 8, &v, 8);
      } else {
        std::memcpy(p + k * 4, &tc.xyz[3 * i + k], 4);
      }
    }
    if (!tc.intensity.empty()) std::memcpy(p + intensity_at, &tc.intensity[i], 4);
    if (tc.velodyne_extras) {
      const uint16_t ring = static_cast<uint16_t>(i % 64);
      const float t = 0.1f * static_cast<float>(i) / static_cast<float>(n);
      std::memcpy(p + extras_at, &ring, 2);
      std::memcpy(p + extras_at + 2, &t, 4);
    }
  }
  return c;
}

}  // namespace

void write_test_bag(const std::string& path, const TestBag& b) {
  rosbag::Bag bag(path, rosbag::bagmode::Write);
  for (const TestCloud& c : b.clouds) bag.write(b.cloud_topic, ros::Time(c.stamp), cloud_message(c));
  for (const TestOdom& o : b.odom) {
    nav_msgs::Odometry m;
    m.header.stamp = ros::Time(o.stamp);
    m.header.frame_id = o.frame;
    m.child_frame_id = o.child;
    const geometry_msgs::Transform t = transform_of(o.pose);
    m.pose.pose.position.x = t.translation.x, m.pose.pose.position.y = t.translation.y, m.pose.pose.position.z = t.translation.z;
    m.pose.pose.orientation = t.rotation;
    bag.write(b.odom_topic, ros::Time(o.stamp), m);
  }
  for (const TestTf& t : b.tf) {
    tf2_msgs::TFMessage m;
    geometry_msgs::TransformStamped ts;
    ts.header.stamp = ros::Time(t.stamp);
    ts.header.frame_id = t.parent;
    ts.child_frame_id = t.child;
    ts.transform = transform_of(t.transform);
    m.transforms.push_back(ts);
    bag.write(t.is_static ? "/tf_static" : "/tf", ros::Time(t.stamp), m);
  }
  bag.close();
}

}  // namespace roctomap::testing
