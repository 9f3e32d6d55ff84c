#pragma once
// The KITTI 3D object detection layout:
//   training/velodyne/NNNNNN.bin  HDL-64E scan (see velodyne_bin.hpp)
//   training/label_2/NNNNNN.txt   ground truth, one object per line, in the rectified camera frame
//   training/calib/NNNNNN.txt     P0-P3, R0_rect, Tr_velo_to_cam, Tr_imu_to_velo
// and the conversion of its labels into lidar boxes, per-point classes and
// object samples for the detector.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "data/box.hpp"
#include "data/types.hpp"

namespace roctomap::data {

struct KittiCalib {
  Eigen::Matrix4d velo_to_cam = Eigen::Matrix4d::Identity();  // Tr_velo_to_cam, rigid
  Eigen::Matrix4d R0_rect = Eigen::Matrix4d::Identity();      // 3x3 rectifying rotation in a 4x4
  Eigen::Matrix<double, 3, 4> P2 = Eigen::Matrix<double, 3, 4>::Zero();  // left colour camera projection
  // KITTI's calib files carry no image size; 1242 x 375 is the common one.
  int image_width = 1242;
  int image_height = 375;
};

// Reads R0_rect (9 numbers), Tr_velo_to_cam (12, a rigid transform) and P2
// (12). DataError naming the file and the entry when one is missing, has
// another count or does not parse.
KittiCalib read_kitti_object_calib(const std::string& path);

// Rectified camera coordinates -> lidar coordinates: inverse(R0_rect * Tr_velo_to_cam).
Eigen::Matrix4d rect_to_velo(const KittiCalib& calib);

// One line of label_2 (the KITTI object devkit's readme).
struct KittiLabel {
  std::string type;  // Car, Van, Truck, Pedestrian, Person_sitting, Cyclist, Tram, Misc, DontCare
  double truncated = 0.0;  // 0 (inside the image) .. 1 (leaving it)
  int occluded = 0;        // 0 fully visible, 1 partly, 2 largely occluded, 3 unknown
  double alpha = 0.0;      // observation angle, radians
  double bbox[4] = {0, 0, 0, 0};  // 2D box in the left colour image: left, top, right, bottom (pixels)
  double h = 0.0, w = 0.0, l = 0.0;  // 3D size, metres
  Eigen::Vector3d location_cam = Eigen::Vector3d::Zero();  // bottom centre, rectified camera frame
  double rotation_y = 0.0;  // about the camera's y axis (down), radians
  bool has_score = false;   // detection results carry a 16th field
  double score = 0.0;
};

// Every object of a label file; blank lines are skipped. A line needs 15
// fields (16 with a score) of which all but the type are numbers, and a known
// type; otherwise DataError naming the file and the line number.
std::vector<KittiLabel> read_kitti_labels(const std::string& path);

// The paper's class of a KITTI type: Car, Pedestrian, Cyclist; every other
// type (Van, Truck, Tram, Person_sitting, Misc, DontCare) is kIgnoreLabel.
int kitti_class(const std::string& type);

// Whether the label has a 3D box (DontCare marks a 2D image region only).
bool has_3d_box(const KittiLabel& label);

// The object's box in the lidar frame. The label's location is the bottom
// centre of the box in the rectified camera frame; it goes to the lidar
// through inverse(R0_rect * Tr_velo_to_cam) and the centre is h/2 above it
// along lidar z. The camera's heading (cos ry, 0, -sin ry) maps to the
// lidar's (-sin ry, -cos ry, 0) because camera z is lidar x and camera x is
// lidar -y, so yaw = -rotation_y - pi/2. DontCare gives a zero-sized box.
Box3 label_to_lidar_box(const KittiLabel& label, const KittiCalib& calib);

struct KittiObjectFrame {
  Scan scan;  // scan.index is the frame number
  KittiCalib calib;
  std::vector<KittiLabel> labels;
  std::vector<Box3> boxes;     // [labels.size()], lidar frame
  std::vector<int> box_class;  // [labels.size()], Class or kIgnoreLabel
};

// "NNNNNN": the 6-digit file stem of a frame.
std::string kitti_frame_name(int index);

// Reads velodyne/, label_2/ and calib/ of one frame under `training_dir`.
KittiObjectFrame read_kitti_object_frame(const std::string& training_dir, int index);

// The frame numbers with a NNNNNN.bin in `training_dir`/velodyne, ascending;
// DataError when that folder is missing.
std::vector<int> list_kitti_object_frames(const std::string& training_dir);

// The frames of a labelled KITTI object folder (training, evaluation): those of
// list_kitti_object_frames, after checking that every scan has its
// label_2/NNNNNN.txt and calib/NNNNNN.txt and that no label file names a frame
// without a scan (a copy that lost files). DataError naming the file otherwise.
std::vector<int> list_labelled_kitti_frames(const std::string& training_dir);

// Whether a lidar point lies in the left colour camera's image: projected
// with P2 * R0_rect * Tr_velo_to_cam it is in front of the camera and inside
// the image.
bool in_camera_view(const KittiCalib& calib, const Eigen::Vector3f& p);

struct PointLabelConfig {
  // Points within this distance of a Van, Truck, Tram, Person_sitting or
  // Misc box, or around (not inside) a Car, Pedestrian or Cyclist box, are
  // "do not care": box edges are uncertain and nearby vehicles are not
  // background.
  float ignore_margin = 0.2f;
  // KITTI labels cover only the front camera: outside its view a full scan
  // holds unlabelled objects, so those points are not background either.
  bool ignore_outside_camera = true;
  // DontCare labels mark image regions with unlabelled objects (too far or
  // too small); points seen in those regions are not background either.
  bool ignore_dontcare_regions = true;
};

// One label per scan point: the class of the Car, Pedestrian or Cyclist box
// that holds it (these win over every ignore rule); kIgnoreLabel under the
// rules of `config`; kBackground otherwise.
std::vector<int32_t> label_points(const KittiObjectFrame& frame, const PointLabelConfig& config = {});

// The points of one labelled object: a training sample for the detector.
struct ObjectSampleRef {
  int frame = 0;  // frame number
  int box = 0;    // index into the frame's labels and boxes
  int label = 0;  // kCar, kPedestrian or kCyclist
  std::vector<int32_t> point_indices;  // into the frame's scan
};

// Every Car, Pedestrian and Cyclist box of the frame with at least
// `min_points` points inside.
std::vector<ObjectSampleRef> object_samples(const KittiObjectFrame& frame, int min_points = 10);

}  // namespace roctomap::data
