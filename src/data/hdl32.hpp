#pragma once
// HDL-64E -> HDL-32E conversion of KITTI scans, as the paper does: "convert
// the KITTI point cloud into rings and down-sample the rings depending on the
// HDL32's vertical angle interval".
//
// The HDL-32E has 32 beams from -30.67 to +10.67 degrees, 4/3 degree apart
// (1.33 in its datasheet). The HDL-64E only covers -24.9 to +2.0 degrees, so
// only the 20 HDL-32E beams inside that range (-24.00 .. +1.33) can receive
// points; the converted scan has the HDL-32E's ring spacing but not its full
// field of view. Beams outside that range are dropped even when some points
// reach them: a KITTI point's elevation seen from the lidar origin is not
// exactly its laser's angle (each laser fires from up to about 0.2 m off the
// origin), so close-range hits of the top lasers appear up to about +8
// degrees, but no HDL-64E laser looks there.
//
// The HDL-64E's rings are about 0.4 degrees apart (1/2 degree in its lower
// block, below about -8.5 degrees, 1/3 degree in its upper block). A
// tolerance of 0.2 degrees, half that spacing, gives each HDL-32E beam a
// 0.4-degree window: in the lower block it holds at most one HDL-64E ring, in
// the upper block about one ring's worth of points (0.4 / 0.33). Each kept
// ring is then as thin as a real beam, the kept rings are 4/3 degrees apart as
// on the HDL-32E, and about 20 x 0.4 / 26.9 = 30% of the points remain (28.7%
// measured over the 16 KITTI object frames). A wider tolerance would merge
// neighbouring HDL-64E rings into thick bands the HDL-32E never sees.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "data/types.hpp"

namespace roctomap::data {

// The HDL-32E's beam spacing, degrees (1.33 in its datasheet).
inline constexpr double kHdl32BeamSpacingDeg = 4.0 / 3.0;

// The HDL-32E's 32 beam elevations in degrees, ascending: -30.67 + 4/3 k.
std::vector<double> hdl32_elevations_deg();

// The lidar elevation angle of a point, degrees: atan2(z, sqrt(x^2 + y^2)).
double elevation_deg(const Eigen::Vector3f& p);

// Index of the elevation (ascending list, degrees) nearest to the point's
// elevation, or -1 when that one is farther than `tolerance_deg`.
int ring_of(const Eigen::Vector3f& p, const std::vector<double>& elevations, double tolerance_deg);

struct Hdl32Config {
  double tolerance_deg = 0.2;  // half the HDL-64E ring spacing (see above)
  // Height of the virtual HDL-32E above the scan's origin, metres: the
  // elevations are measured from (0, 0, sensor_height_offset). The output
  // points stay in the scan's frame.
  double sensor_height_offset = 0.0;
  // Tilt of the virtual HDL-32E, degrees: every beam elevation is shifted by
  // this much. Shifts within one beam spacing (4/3 degree) pick other
  // HDL-64E rings, so one KITTI scan gives several distinct HDL-32E scans
  // (KittiSampleConfig::ring_phases).
  double elevation_offset_deg = 0.0;
  // Vertical field of view of the source sensor (HDL-64E), degrees: only the
  // HDL-32E beams inside it are kept.
  double source_min_elevation_deg = -24.9;
  double source_max_elevation_deg = 2.0;
};

// The points of `scan` within `tolerance_deg` of an HDL-32E beam elevation
// inside the source sensor's field of view, in their original order; intensity, label and instance follow the kept
// points. `kept_indices` receives the kept points' indices into `scan` and
// `rings` their HDL-32E beam (0 = -30.67 degrees .. 31 = +10.67 degrees).
Scan convert_to_hdl32(const Scan& scan, const Hdl32Config& config = {}, std::vector<int32_t>* kept_indices = nullptr,
                      std::vector<int>* rings = nullptr);

}  // namespace roctomap::data
