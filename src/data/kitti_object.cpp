#include "data/kitti_object.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "data/kitti_calib.hpp"
#include "data/velodyne_bin.hpp"
#include "core/classes.hpp"

namespace roctomap::data {

namespace {

namespace fs = std::filesystem;

const std::vector<std::string>& known_types() {
  static const std::vector<std::string> types{"Car",     "Van",  "Truck", "Pedestrian", "Person_sitting",
                                              "Cyclist", "Tram", "Misc",  "DontCare"};
  return types;
}

bool parse_number(const std::string& tok, double* v) {
  char* end = nullptr;
  *v = std::strtod(tok.c_str(), &end);
  return end != tok.c_str() && *end == '\0' && std::isfinite(*v);
}

// P2 * R0_rect * Tr_velo_to_cam: lidar point -> homogeneous left image point.
Eigen::Matrix<double, 3, 4> velo_to_image(const KittiCalib& calib) {
  return calib.P2 * calib.R0_rect * calib.velo_to_cam;
}

// Image position (u, v) and depth of a lidar point.
struct ImagePoint {
  double u, v, depth;
};
ImagePoint project(const Eigen::Matrix<double, 3, 4>& P, const Eigen::Vector3f& p) {
  const Eigen::Vector3d q = P * p.cast<double>().homogeneous();
  return {q.x() / q.z(), q.y() / q.z(), q.z()};
}

}  // namespace

KittiCalib read_kitti_object_calib(const std::string& path) {
  const auto entries = read_kitti_calib(path, /*numeric_only=*/false);
  KittiCalib c;
  const auto& r0 = calib_entry(entries, "R0_rect", 9, path);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c.R0_rect(i, j) = r0[3 * i + j];
  c.velo_to_cam = pose_from_3x4(calib_entry(entries, "Tr_velo_to_cam", 12, path), path, "Tr_velo_to_cam").matrix();
  const auto& p2 = calib_entry(entries, "P2", 12, path);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 4; ++j) c.P2(i, j) = p2[4 * i + j];
  return c;
}

Eigen::Matrix4d rect_to_velo(const KittiCalib& calib) { return (calib.R0_rect * calib.velo_to_cam).inverse(); }

std::vector<KittiLabel> read_kitti_labels(const std::string& path) {
  std::ifstream f(path);
  std::error_code ec;
  if (!f || fs::is_directory(path, ec)) throw DataError(path, "cannot open label file");
  std::vector<KittiLabel> labels;
  std::string line;
  int lineno = 0;
  while (std::getline(f, line)) {
    ++lineno;
    const std::string where = "line " + std::to_string(lineno) + ": ";
    std::istringstream ls(line);
    std::vector<std::string> fields;
    for (std::string tok; ls >> tok;) fields.push_back(tok);
    if (fields.empty()) continue;
    if (fields.size() != 15 && fields.size() != 16)
      throw DataError(path, where + "expected 15 fields (16 with a score), got " + std::to_string(fields.size()));
    KittiLabel l;
    l.type = fields[0];
    if (std::find(known_types().begin(), known_types().end(), l.type) == known_types().end())
      throw DataError(path, where + "unknown object type '" + l.type + "'");
    double v[15];
    for (size_t k = 1; k < fields.size(); ++k)
      if (!parse_number(fields[k], &v[k - 1]))
        throw DataError(path, where + "field " + std::to_string(k + 1) + " ('" + fields[k] + "') is not a number");
    if (v[1] != std::floor(v[1])) throw DataError(path, where + "occluded ('" + fields[2] + "') is not an integer");
    l.truncated = v[0];
    l.occluded = static_cast<int>(v[1]);
    l.alpha = v[2];
    for (int k = 0; k < 4; ++k) l.bbox[k] = v[3 + k];
    l.h = v[7];
    l.w = v[8];
    l.l = v[9];
    l.location_cam = {v[10], v[11], v[12]};
    l.rotation_y = v[13];
    l.has_score = fields.size() == 16;
    if (l.has_score) l.score = v[14];
    labels.push_back(std::move(l));
  }
  return labels;
}

int kitti_class(const std::string& type) {
  if (type == "Car") return kCar;
  if (type == "Pedestrian") return kPedestrian;
  if (type == "Cyclist") return kCyclist;
  return kIgnoreLabel;
}

bool has_3d_box(const KittiLabel& label) {
  return label.type != "DontCare" && label.h > 0 && label.w > 0 && label.l > 0;
}

Box3 label_to_lidar_box(const KittiLabel& label, const KittiCalib& calib) {
  Box3 b;
  const Eigen::Vector4d bottom = rect_to_velo(calib) * label.location_cam.homogeneous();
  b.center = bottom.head<3>();
  if (!has_3d_box(label)) return b;
  b.center.z() += 0.5 * label.h;
  b.size = {label.l, label.w, label.h};
  b.yaw = -label.rotation_y - 0.5 * std::numbers::pi;
  return b;
}

std::string kitti_frame_name(int index) {
  char name[16];
  std::snprintf(name, sizeof name, "%06d", index);
  return name;
}

KittiObjectFrame read_kitti_object_frame(const std::string& training_dir, int index) {
  const fs::path dir(training_dir);
  const std::string name = kitti_frame_name(index);
  KittiObjectFrame fr;
  fr.scan = read_velodyne_bin((dir / "velodyne" / (name + ".bin")).string());
  fr.scan.index = index;
  fr.calib = read_kitti_object_calib((dir / "calib" / (name + ".txt")).string());
  fr.labels = read_kitti_labels((dir / "label_2" / (name + ".txt")).string());
  for (const KittiLabel& l : fr.labels) {
    fr.boxes.push_back(label_to_lidar_box(l, fr.calib));
    fr.box_class.push_back(kitti_class(l.type));
  }
  return fr;
}

std::vector<int> list_kitti_object_frames(const std::string& training_dir) {
  const fs::path dir = fs::path(training_dir) / "velodyne";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw DataError(dir.string(), "KITTI object scan folder not found");
  std::vector<int> frames;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string stem = e.path().stem().string();
    if (e.path().extension() != ".bin" || stem.size() != 6 ||
        !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    frames.push_back(std::stoi(stem));
  }
  if (ec) throw DataError(dir.string(), "cannot list folder: " + ec.message());
  std::sort(frames.begin(), frames.end());
  return frames;
}

std::vector<int> list_labelled_kitti_frames(const std::string& training_dir) {
  const std::vector<int> frames = list_kitti_object_frames(training_dir);
  const fs::path dir(training_dir);
  std::error_code ec;
  for (const char* sub : {"label_2", "calib"})
    if (!fs::is_directory(dir / sub, ec))
      throw DataError((dir / sub).string(), std::string("KITTI ") + (sub[0] == 'l' ? "label" : "calibration") +
                                                " folder not found (the scans in velodyne/ need it)");
  for (int index : frames) {
    const std::string name = kitti_frame_name(index);
    for (const char* sub : {"label_2", "calib"})
      if (!fs::is_regular_file(dir / sub / (name + ".txt"), ec))
        throw DataError((dir / sub / (name + ".txt")).string(),
                        "missing: the scan velodyne/" + name + ".bin has no " +
                            (sub[0] == 'l' ? "label file" : "calibration file"));
  }
  // Label files of frames that have no scan.
  for (const auto& e : fs::directory_iterator(dir / "label_2", ec)) {
    const std::string stem = e.path().stem().string();
    if (e.path().extension() != ".txt" || stem.size() != 6 ||
        !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; }))
      continue;
    if (!std::binary_search(frames.begin(), frames.end(), std::stoi(stem)))
      throw DataError(e.path().string(), "labels for frame " + stem + ", which has no scan (velodyne/" + stem + ".bin)");
  }
  if (ec) throw DataError((dir / "label_2").string(), "cannot list folder: " + ec.message());
  return frames;
}

bool in_camera_view(const KittiCalib& calib, const Eigen::Vector3f& p) {
  const ImagePoint q = project(velo_to_image(calib), p);
  return q.depth > 0 && q.u >= 0 && q.u < calib.image_width && q.v >= 0 && q.v < calib.image_height;
}

std::vector<int32_t> label_points(const KittiObjectFrame& frame, const PointLabelConfig& config) {
  const Scan& scan = frame.scan;
  const size_t n = scan.size();
  std::vector<int32_t> label(n, kBackground);

  // Outside the labelled view, and inside DontCare image regions.
  if (config.ignore_outside_camera || config.ignore_dontcare_regions) {
    const Eigen::Matrix<double, 3, 4> P = velo_to_image(frame.calib);
    const KittiCalib& c = frame.calib;
    for (size_t i = 0; i < n; ++i) {
      const ImagePoint q = project(P, scan.point(i));
      const bool visible = q.depth > 0 && q.u >= 0 && q.u < c.image_width && q.v >= 0 && q.v < c.image_height;
      if (!visible) {
        if (config.ignore_outside_camera) label[i] = kIgnoreLabel;
        continue;
      }
      if (!config.ignore_dontcare_regions) continue;
      for (const KittiLabel& l : frame.labels)
        if (l.type == "DontCare" && q.u >= l.bbox[0] && q.u <= l.bbox[2] && q.v >= l.bbox[1] && q.v <= l.bbox[3]) {
          label[i] = kIgnoreLabel;
          break;
        }
    }
  }

  // Around every box: other vehicle types, and the uncertain rim of ours.
  for (size_t b = 0; b < frame.boxes.size(); ++b) {
    if (!has_3d_box(frame.labels[b])) continue;
    for (int32_t i : points_in_box(scan, frame.boxes[b], config.ignore_margin)) label[i] = kIgnoreLabel;
  }

  // Inside a Car, Pedestrian or Cyclist box.
  for (size_t b = 0; b < frame.boxes.size(); ++b) {
    if (frame.box_class[b] == kIgnoreLabel || !has_3d_box(frame.labels[b])) continue;
    for (int32_t i : points_in_box(scan, frame.boxes[b], 0.0f)) label[i] = frame.box_class[b];
  }
  return label;
}

std::vector<ObjectSampleRef> object_samples(const KittiObjectFrame& frame, int min_points) {
  std::vector<ObjectSampleRef> samples;
  for (size_t b = 0; b < frame.boxes.size(); ++b) {
    if (frame.box_class[b] == kIgnoreLabel || !has_3d_box(frame.labels[b])) continue;
    ObjectSampleRef s;
    s.frame = static_cast<int>(frame.scan.index);
    s.box = static_cast<int>(b);
    s.label = frame.box_class[b];
    s.point_indices = points_in_box(frame.scan, frame.boxes[b], 0.0f);
    if (static_cast<int>(s.point_indices.size()) >= min_points) samples.push_back(std::move(s));
  }
  return samples;
}

}  // namespace roctomap::data
