#pragma once
// Model-free objectness detection by adaptive clustering (Sec. III-B, after
// Yan et al. 2017): the non-ground points are split into nested range bands
// around the sensor and each band is clustered by Euclidean distance with a
// tolerance that grows with range, as the beams spread:
//   band k covers 3D ranges (R_k, R_k + w_k], R_k = w_0 + ... + w_{k-1};
//   tolerance_k = base_tolerance + tolerance_step * k.
// Two points of a band are connected when their distance is below the band's
// tolerance (strictly, as PCL's kd-tree radius search), and (merge_across_bands)
// two points of neighbouring bands when it is below the inner band's; a
// cluster is a connected component of min_cluster_size .. max_cluster_size
// points.
// Points beyond the last band, of the ground, or of components of another
// size belong to no cluster.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "data/types.hpp"

namespace roctomap::mapping {

struct ClusterConfig {
  // Bands: the published widths (metres, 40 m in all) followed by three
  // wider ones that reach the HDL-64E's useful range.
  std::vector<float> band_widths = {2, 3, 3, 3, 3, 3, 3, 2, 3, 3, 3, 3, 3, 3, 10, 10, 10};
  // Tolerance per band (metres): base + step * k, the published scheme.
  float base_tolerance = 0.1f;
  float tolerance_step = 0.1f;
  // Cluster sizes (points)
  int min_cluster_size = 5;
  int max_cluster_size = 20000;
  // Join the components of neighbouring bands wherever a point of the outer
  // band is closer than the inner band's tolerance to one of the inner band:
  // an object standing across a band boundary is otherwise cut in two (on
  // the KITTI sample 84 car clusters of 81 boxes were 61 after the merge).
  // Sizes are checked after the merge. Off: the published per-band scheme
  // (and bundles written before the merge).
  bool merge_across_bands = true;
};

struct Cluster {
  std::vector<int32_t> indices;  // into the scan, ascending
  Eigen::Vector3f min, max;      // axis-aligned box
  Eigen::Vector3f centroid;
  // z of the ground under the cluster (ground_level; NaN until
  // Detector::segment sets it): where its height is measured from.
  float ground_z = std::numeric_limits<float>::quiet_NaN();
};

// The distance tolerance of band k.
double band_tolerance(const ClusterConfig& config, int band);

// [n] band of each point (its 3D range from the sensor), -1 beyond the last
// band and for points with skip[i] != 0 (`skip` may be empty).
std::vector<int32_t> range_bands(const data::Scan& scan, const std::vector<uint8_t>& skip,
                                 const ClusterConfig& config);

// The run-time clustering: per band, a hash grid with the band's tolerance as
// cell size and union-find over the point pairs of neighbouring cells.
// `skip` (e.g. the ground mask) is empty or has one entry per point.
std::vector<Cluster> cluster_scan(const data::Scan& scan, const std::vector<uint8_t>& skip,
                                  const ClusterConfig& config = {});

// The same clusters from pcl::EuclideanClusterExtraction per band: the
// reference for cluster_scan.
std::vector<Cluster> cluster_reference(const data::Scan& scan, const std::vector<uint8_t>& skip,
                                       const ClusterConfig& config = {});

// [n_points] index of each point's cluster, -1 for points in none.
std::vector<int32_t> cluster_ids(const std::vector<Cluster>& clusters, size_t n_points);

}  // namespace roctomap::mapping
