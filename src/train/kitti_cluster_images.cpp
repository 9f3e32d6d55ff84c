#include "train/kitti_cluster_images.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <utility>

#include "core/atomic_file.hpp"
#include "core/canvas.hpp"
#include "core/classes.hpp"
#include "core/image.hpp"
#include "data/box.hpp"
#include "mapping/map_export.hpp"
#include "train/detector_eval.hpp"
#include "train/detector_training.hpp"

namespace roctomap {
namespace {

// Lidar (x, y) to pixels: x up, y to the left.
struct Projection {
  ClusterImageConfig v;
  double u(double y) const { return (v.y_max - y) * v.pixels_per_metre; }
  double w(double x) const { return (v.x_max - x) * v.pixels_per_metre; }
};

void draw_box(Canvas& canvas, const Projection& pr, const data::Box3& b, Rgb c) {
  const double cy = std::cos(b.yaw), sy = std::sin(b.yaw), hl = b.size.x() / 2, hw = b.size.y() / 2;
  std::vector<std::pair<double, double>> pts;
  for (const auto& [a, d] : {std::pair{hl, hw}, {-hl, hw}, {-hl, -hw}, {hl, -hw}, {hl, hw}})
    pts.emplace_back(pr.u(b.center.y() + sy * a + cy * d), pr.w(b.center.x() + cy * a - sy * d));
  canvas.polyline(pts, c, 1.5);
}

std::string csv_row(const KittiClusterRecord& r) {
  char line[256];
  std::snprintf(line, sizeof line, "%06d,%s,%s,%.4f,%d,%.3f,%.3f,%.3f,%.3f,%.2f\n", r.frame,
                class_names()[r.truth].c_str(), class_names()[r.predicted].c_str(), r.confidence, r.points, r.x, r.y,
                r.z, std::hypot(r.x, r.y), r.extent);
  return line;
}

}  // namespace

std::vector<KittiClusterRecord> write_kitti_cluster_images(const nn::PointNet& model, const std::string& training_dir,
                                                           const KittiSampleConfig& config, bool z_from_ground,
                                                           const std::string& out_dir, int max_frames,
                                                           const std::vector<int>& only, uint64_t seed,
                                                           const ClusterImageConfig& view, ClusterEval* pooled,
                                                           KittiSampleStats* stats) {
  namespace fs = std::filesystem;
  fs::create_directories(out_dir);
  std::vector<int> frames = data::list_labelled_kitti_frames(training_dir);
  if (max_frames > 0 && static_cast<int>(frames.size()) > max_frames) frames.resize(max_frames);
  if (!only.empty()) {
    for (int f : only)
      if (std::find(frames.begin(), frames.end(), f) == frames.end())
        throw data::DataError(training_dir, "has no labelled frame " + data::kitti_frame_name(f));
    frames = only;
  }
  KittiSampleConfig kc = config;
  kc.samples = KittiSamples::Clusters;
  const Projection pr{view};
  const int width = static_cast<int>(std::lround((view.y_max - view.y_min) * view.pixels_per_metre));
  const int height = static_cast<int>(std::lround((view.x_max - view.x_min) * view.pixels_per_metre));
  std::vector<KittiClusterRecord> records;
  KittiSampleStats local_stats;
  KittiSampleStats& st = stats ? *stats : local_stats;
  std::vector<ClusterEval> per_frame;  // with `pooled`
  for (int index : frames) {
    std::vector<ObjectSample> samples;
    data::Scan scan;
    const data::KittiObjectFrame frame = kitti_frame_samples(training_dir, index, kc, seed, samples, st, &scan);
    ClusterEval ev = evaluate_clusters(model, samples, 32, z_from_ground);
    if (ev.labels.size() != samples.size()) throw std::logic_error("write_kitti_cluster_images: unscored clusters");

    Image img(width, height, {255, 255, 255});
    Canvas canvas(img);
    for (size_t k = 0; k < scan.size(); ++k) {
      const Eigen::Vector3f p = scan.point(k);
      // The labelled view darker: outside it nothing was annotated.
      const bool seen = data::in_camera_view(frame.calib, p);
      const uint8_t g = seen ? 110 : 200;
      canvas.fill_rect(pr.u(p.y()) - 0.75, pr.w(p.x()) - 0.75, 1.5, 1.5, {g, g, g});
    }
    for (size_t b = 0; b < frame.boxes.size(); ++b)
      if (frame.box_class[b] >= kCar) draw_box(canvas, pr, frame.boxes[b], mapping::class_colour(frame.box_class[b]));
    int wrong = 0;
    for (size_t s = 0; s < samples.size(); ++s) {
      const ObjectSample& sample = samples[s];
      const float* p = ev.probs.data() + s * kNumClasses;
      KittiClusterRecord r;
      r.frame = index;
      r.truth = sample.label;
      r.predicted = static_cast<int>(std::max_element(p, p + kNumClasses) - p);
      r.confidence = p[r.predicted];
      r.points = static_cast<int>(sample.points.size() / 3);
      float lo[2] = {1e9f, 1e9f}, hi[2] = {-1e9f, -1e9f};
      for (int k = 0; k < r.points; ++k) {
        const float* q = &sample.points[3 * k];
        r.x += q[0], r.y += q[1], r.z += q[2];
        for (int a = 0; a < 2; ++a) lo[a] = std::min(lo[a], q[a]), hi[a] = std::max(hi[a], q[a]);
      }
      r.x /= r.points, r.y /= r.points, r.z /= r.points;
      r.extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
      const Rgb c = mapping::class_colour(r.predicted);
      for (int k = 0; k < r.points; ++k) canvas.disc(pr.u(sample.points[3 * k + 1]), pr.w(sample.points[3 * k]), 1.6, c);
      if (r.predicted != r.truth) {
        ++wrong;
        const double radius = (r.extent / 2 + 0.8) * view.pixels_per_metre;
        const double cu = pr.u(r.y), cw = pr.w(r.x);
        std::vector<std::pair<double, double>> ring;
        for (int a = 0; a <= 32; ++a)
          ring.emplace_back(cu + radius * std::cos(a * M_PI / 16), cw + radius * std::sin(a * M_PI / 16));
        canvas.polyline(ring, {220, 30, 30}, 1.5);
        char tag[96];
        std::snprintf(tag, sizeof tag, "%s > %s %.2f", class_names()[r.truth].c_str(),
                      class_names()[r.predicted].c_str(), r.confidence);
        canvas.text(cu + radius + 2, cw, tag, {180, 20, 20}, 11);
      }
      records.push_back(r);
    }
    char title[160];
    std::snprintf(title, sizeof title, "KITTI %s: %zu clusters scored, %d wrong (red)", data::kitti_frame_name(index).c_str(),
                  samples.size(), wrong);
    canvas.text(8, 18, title, {0, 0, 0}, 14, Weight::kBold);
    // The sensor, and a 10 m scale bar.
    canvas.disc(pr.u(0), pr.w(0), 3, {0, 0, 0});
    canvas.line(8, height - 12, 8 + 10 * view.pixels_per_metre, height - 12, {0, 0, 0}, 2);
    canvas.text(12 + 10 * view.pixels_per_metre, height - 8, "10 m", {0, 0, 0}, 11);
    canvas.finish();
    write_png(img, (fs::path(out_dir) / (data::kitti_frame_name(index) + ".png")).string());
    if (pooled) per_frame.push_back(std::move(ev));
  }
  if (pooled) {
    std::vector<const ClusterEval*> frames_scored;
    for (const ClusterEval& ev : per_frame) frames_scored.push_back(&ev);
    *pooled = pool_cluster_evals(frames_scored);
  }
  return records;
}

void write_cluster_csv(const std::string& path, const std::vector<KittiClusterRecord>& records) {
  std::string csv = "frame,truth,predicted,confidence,points,x,y,z,range,extent\n";
  for (const KittiClusterRecord& r : records) csv += csv_row(r);
  core::write_text_atomic(path, csv);
}

}  // namespace roctomap
