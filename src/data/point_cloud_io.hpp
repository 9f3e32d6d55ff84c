#pragma once
// PCD and PLY point clouds, chosen by the file extension (.pcd, .ply; any
// case): read by our own strict parsers (data/point_cloud_parse.hpp), written
// through PCL.
//
// Fields: x, y, z (float), optional "intensity", optional "label". Labels in
// files are our class ids (roctomap::Class, kIgnoreLabel = -1 stored as the
// uint32 0xFFFFFFFF); with PointCloudReadOptions::raw_labels set, they are
// raw dataset labels instead (SemanticKITTI style: semantic id in the lower
// 16 bits, instance id in the upper 16) mapped through that class map.
#include <string>

#include "data/class_map.hpp"
#include "data/types.hpp"

namespace roctomap::data {

struct PointCloudReadOptions {
  const ClassMap* raw_labels = nullptr;  // labels are raw ids to map (see above)
  bool drop_nan_points = false;          // default: a NaN or infinite point is an error
};

// DataError naming the file for a missing or corrupt file, an unknown
// extension, a cloud without x, y, z, a NaN point (unless dropped) or a label
// that is not a class id.
Scan read_point_cloud(const std::string& path, const PointCloudReadOptions& options = {});

// Writes x, y, z and, when the scan has labels, label (the int32 bits as
// uint32); binary or ASCII; atomic. Intensity is not written. DataError for
// an empty scan (PCL writes none), a non-finite point or a failed write.
void write_point_cloud(const std::string& path, const Scan& scan, bool binary = true);

}  // namespace roctomap::data
