#pragma once
// Detector training samples from a KITTI object directory (Sec. IV-B: "we first
// pre-train ... on the KITTI 3D object challenge ... we convert the KITTI point
// cloud into rings and down-sample the rings depending on the HDL32's vertical
// angle interval"):
//   - objects: the points inside each Car / Pedestrian / Cyclist box;
//   - background: clusters of the objectness detector (ground removed, adaptive
//     clustering) whose points are all background, i.e. inside the front
//     camera's view (KITTI labels cover only that view) and in no box or
//     ignore region (Van, Truck, Misc, DontCare...).
#include <string>
#include <vector>

#include "data/kitti_object.hpp"
#include "data/types.hpp"
#include "mapping/clustering.hpp"
#include "mapping/ground.hpp"
#include "nn/rng.hpp"
#include "train/synthetic_objects.hpp"

namespace roctomap {

// Where the samples come from:
//  - Boxes: objects are the points inside each Car / Pedestrian / Cyclist box,
//    background the clusters made only of background points;
//  - Clusters: the detector's own clusters (ground removed, adaptive
//    clustering), each labelled by the majority of its points' labels (a
//    box's class inside it, do-not-care near boxes, outside the camera's view
//    and for the other classes, background elsewhere); clusters without a
//    strict majority are skipped. What the run-time detector sees, and how
//    `eval detector --kitti` scores.
//  - ClustersAndBoxes: both, the box samples as extra views of the objects
//    (training only).
enum class KittiSamples { Boxes, Clusters, ClustersAndBoxes };

struct KittiSampleConfig {
  KittiSamples samples = KittiSamples::Clusters;
  bool to_hdl32 = true;          // convert the HDL-64E scans to HDL-32E rings first
  int min_object_points = 10;    // boxes with fewer points are skipped
  int min_background_points = 10;
  // Clusters: a cluster whose do-not-care points are at least as many as
  // those of its majority class is skipped (it lies mostly in a region
  // nobody labelled). Off: do-not-care points only abstain.
  bool skip_mostly_dont_care = true;
  int max_points = 512;          // per sample (a random subset beyond)
  // Training: each scan is converted to HDL-32E rings this many times, the
  // beam elevations shifted by k / ring_phases of a beam spacing (4/3
  // degree; k = 0 first, the others wrapped to within +-2/3 degree), as an
  // HDL-32E tilted by that much would see the scene. Each conversion is cut
  // into its own samples (same source, ObjectSample::view = k): different
  // HDL-64E rings, so different real points of every object. 1: the
  // conversion that is scored only.
  int ring_phases = 1;
  mapping::GroundConfig ground;
  mapping::ClusterConfig clusters;
};

struct KittiSampleStats {
  int frames = 0;
  std::vector<int64_t> samples_per_class = std::vector<int64_t>(4, 0);
  int64_t skipped_clusters = 0;  // Boxes: clusters touching objects or ignore regions; Clusters: without majority
};

// Samples from every frame of TRAINING_DIR (velodyne/, label_2/, calib/).
// `max_frames` > 0 limits the frames read. Deterministic for a seed.
std::vector<ObjectSample> kitti_object_samples(const std::string& training_dir, const KittiSampleConfig& config,
                                               uint64_t seed, int max_frames = 0, KittiSampleStats* stats = nullptr);

// The beam offset of conversion `phase` of `phases` (degrees): 0 for phase 0,
// else phase / phases of the 4/3-degree beam spacing, wrapped to within
// +-2/3 degree (three phases: 0, +4/9, -4/9).
double ring_phase_offset_deg(int phase, int phases);

// The samples of one labelled scan of the source sensor (HDL-64E), appended
// to `out` with `source`: `scan.label` holds the per-point classes (box
// classes, do-not-care, background), `box_of` per point the object box
// holding it (-1: none) and `box_class` that box's class (kCar..kCyclist for
// every box a point names). The scan is converted to HDL-32E rings, its ground
// removed and its clusters cut as the run-time detector does; the box and
// cluster samples follow config.samples, for each of config.ring_phases
// conversions. Counts one frame in `st`. With `converted`, the scan the
// samples were cut from (HDL-32E rings; the first conversion) is left there.
void labelled_scan_samples(const data::Scan& scan, const std::vector<int32_t>& box_of,
                           const std::vector<int>& box_class, const KittiSampleConfig& config, int64_t source,
                           nn::Rng& rng, std::vector<ObjectSample>& out, KittiSampleStats& st,
                           data::Scan* converted = nullptr);

// The samples of one frame of TRAINING_DIR, appended to `out` exactly as
// kitti_object_samples cuts them; returns the frame read (its labels and
// boxes). With `converted`, the scan the samples were cut from.
data::KittiObjectFrame kitti_frame_samples(const std::string& training_dir, int index, const KittiSampleConfig& config,
                                           uint64_t seed, std::vector<ObjectSample>& out, KittiSampleStats& st,
                                           data::Scan* converted = nullptr);

}  // namespace roctomap
