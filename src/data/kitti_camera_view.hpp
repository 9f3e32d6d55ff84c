#pragma once
// The front camera's field of view in a KITTI raw drive: where its tracklets
// were annotated. A Velodyne point p is seen by camera 2 (the left colour
// camera) when its projection
//   (u, v, w) = P_rect_02 * R_rect_00 * T_velo_to_cam * p     (homogeneous)
// has w > 0 and falls inside the rectified image (S_rect_02, pixels), as in
// the KITTI raw devkit's run_demoVelodyne.m.
#include <string>

#include <Eigen/Core>

#include "data/types.hpp"

namespace roctomap::data {

struct CameraView {
  Eigen::Matrix<double, 3, 4> velo_to_image = Eigen::Matrix<double, 3, 4>::Zero();
  double width = 0, height = 0;  // pixels

  bool sees(const Eigen::Vector3d& p_velo) const;
};

// From calib_cam_to_cam.txt (P_rect_02, R_rect_00, S_rect_02) and the
// Velodyne-to-camera transform (calib_velo_to_cam.txt); DataError naming the
// file and entry for a missing or malformed one.
CameraView read_kitti_raw_camera_view(const std::string& cam_to_cam_path, const Pose& velo_to_cam);

// Points labelled background that the camera does not see become "do not
// care" (kIgnoreLabel): nobody looked there for objects.
void ignore_background_outside_view(Scan& scan, const CameraView& view);

}  // namespace roctomap::data
