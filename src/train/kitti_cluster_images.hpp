#pragma once
// What the detector makes of each KITTI object frame, to look at: one
// bird's-eye image per frame (OUT/NNNNNN.png) and one record per scored
// cluster (write_cluster_csv), the clusters cut and labelled as `eval detector
// --kitti` scores them (kitti_samples.hpp, Clusters).
//
// The image shows the frame converted to HDL-32E rings seen from above, x
// (forward) up, the sensor a black dot: points in grey, darker inside the
// front camera's view (where the labels are), each Car / Pedestrian /
// Cyclist box outlined in its class colour, and every scored cluster's
// network points in the colour of the class predicted. A mistake is circled
// in red and tagged "truth > prediction confidence".
#include <string>
#include <vector>

#include "nn/models/pointnet.hpp"
#include "train/detector_training.hpp"
#include "train/kitti_samples.hpp"

namespace roctomap {

struct ClusterImageConfig {
  float x_min = -10, x_max = 70;  // lidar x shown, metres (forward)
  float y_min = -40, y_max = 40;  // lidar y shown (left)
  float pixels_per_metre = 8;
};

// One scored cluster.
struct KittiClusterRecord {
  int frame = 0;
  int truth = 0, predicted = 0;
  float confidence = 0;        // the predicted class's probability
  int points = 0;              // network points (at most config.max_points)
  float x = 0, y = 0, z = 0;   // centroid, lidar frame
  float extent = 0;            // largest horizontal side of its x-y box, metres
};

// Scores `model` on the frames of TRAINING_DIR (the first max_frames; 0: all)
// or only on `frames` when that is not empty (DataError for one the folder
// does not have), and writes their images to OUT (created). Samples are cut
// with `seed` as kitti_object_samples cuts them (1: as
// evaluate_detector_on_kitti does), so the records count that confusion.
// With `pooled`, the frames' evaluation (as evaluate_clusters scores all of
// their samples at once) is left there, and with `stats` their sample counts,
// so a caller need not score the frames a second time.
std::vector<KittiClusterRecord> write_kitti_cluster_images(const nn::PointNet& model, const std::string& training_dir,
                                                           const KittiSampleConfig& config, bool z_from_ground,
                                                           const std::string& out_dir, int max_frames = 0,
                                                           const std::vector<int>& frames = {}, uint64_t seed = 1,
                                                           const ClusterImageConfig& view = {},
                                                           ClusterEval* pooled = nullptr, KittiSampleStats* stats = nullptr);

// The records as CSV (frame, truth, predicted, confidence, points, x, y, z,
// range, extent), written atomically.
void write_cluster_csv(const std::string& path, const std::vector<KittiClusterRecord>& records);

}  // namespace roctomap
