#include "data/kitti_camera_view.hpp"

#include "core/classes.hpp"
#include "data/kitti_calib.hpp"

namespace roctomap::data {

bool CameraView::sees(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d uvw = velo_to_image * p.homogeneous();
  if (!(uvw.z() > 0)) return false;
  const double u = uvw.x() / uvw.z(), v = uvw.y() / uvw.z();
  return u >= 0 && u < width && v >= 0 && v < height;
}

CameraView read_kitti_raw_camera_view(const std::string& path, const Pose& velo_to_cam) {
  const auto calib = read_kitti_calib(path);
  const std::vector<double>& P = calib_entry(calib, "P_rect_02", 12, path);
  const std::vector<double>& R = calib_entry(calib, "R_rect_00", 9, path);
  const std::vector<double>& S = calib_entry(calib, "S_rect_02", 2, path);
  if (!(S[0] > 0 && S[1] > 0)) throw DataError(path, "S_rect_02: image size must be positive");
  Eigen::Matrix<double, 3, 4> Pm;
  Eigen::Matrix4d Rm = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) Pm(r, c) = P[static_cast<size_t>(4 * r + c)];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Rm(r, c) = R[static_cast<size_t>(3 * r + c)];
  CameraView view;
  view.velo_to_image = Pm * Rm * velo_to_cam.matrix();
  view.width = S[0];
  view.height = S[1];
  return view;
}

void ignore_background_outside_view(Scan& scan, const CameraView& view) {
  for (size_t i = 0; i < scan.label.size(); ++i)
    if (scan.label[i] == kBackground && !view.sees(scan.point(i).cast<double>())) scan.label[i] = kIgnoreLabel;
}

}  // namespace roctomap::data
