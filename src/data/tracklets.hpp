#pragma once
// KITTI raw ground-truth tracks (tracklet_labels.xml, boost::serialization
// XML): per object a type, a box size and one pose per frame from
// first_frame on, in the Velodyne frame. Read by a small parser of that
// fixed format (elements and text only; attributes, declarations and
// comments are skipped).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "data/types.hpp"

namespace roctomap::data {

struct TrackletPose {
  double tx = 0, ty = 0, tz = 0;  // bottom centre of the box, Velodyne frame
  double rx = 0, ry = 0, rz = 0;  // rz: yaw about z; rx, ry are 0 in KITTI
};

struct Tracklet {
  std::string type;           // Car, Van, Truck, Pedestrian, Person_sitting, Cyclist, Tram, Misc
  double h = 0, w = 0, l = 0;  // box height (z), width (y), length (x), metres
  int first_frame = 0;
  std::vector<TrackletPose> poses;  // frames first_frame, first_frame + 1, ...

  int last_frame() const { return first_frame + static_cast<int>(poses.size()) - 1; }
};

// Every tracklet of the file. DataError naming the file (and the line) for
// malformed XML, a missing or non-numeric field, or a count element that
// disagrees with the items present.
std::vector<Tracklet> read_tracklets(const std::string& path);

// One tracklet's box in one frame.
struct TrackletBox {
  int tracklet = 0;  // index into the tracklet list
  std::string type;
  Eigen::Vector3d center;  // box centre: the pose's bottom centre raised by h/2
  double h = 0, w = 0, l = 0, yaw = 0;

  // Whether p (Velodyne frame) lies inside the box (boundary included).
  bool contains(const Eigen::Vector3d& p) const;
};

// The boxes of every tracklet that has a pose in `frame`.
std::vector<TrackletBox> boxes_at_frame(const std::vector<Tracklet>& tracklets, int frame);

}  // namespace roctomap::data
