#include "pipeline/ground_truth_job.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>

#include "core/hash.hpp"
#include "data/class_map.hpp"
#include "data/point_cloud_io.hpp"
#include "data/semantickitti.hpp"
#include "data/types.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
namespace {

std::string fingerprinted(const std::string& path) { return path + " (" + core::file_fingerprint(path) + ")"; }

// cache: where `roctomap groundtruth` would cache a map built from scans ("" for no hint).
DayGroundTruth build(const GroundTruthSource& s, const std::string& day, double resolution,
                     const std::string& annotation_file, const std::string& cache) {
  mapping::GroundTruthConfig config = s.build;
  config.resolution = resolution;
  const data::ClassMap cm =
      s.class_map.empty() ? data::default_semantickitti_class_map() : data::load_class_map(s.class_map);
  const auto pose_file = s.pose_files.find(day);
  const auto seq = data::SemanticKittiSequence::open(
      s.data_root, day, cm, {pose_file == s.pose_files.end() ? std::string() : pose_file->second});
  const std::string annotation = !annotation_file.empty() ? annotation_file : mapping::find_annotation(seq.dir());
  DayGroundTruth gt;
  if (!annotation.empty()) {
    spdlog::info("day {}: ground truth from the annotated map {}", day, annotation);
    gt.source = fingerprinted(annotation);
    gt.map = mapping::ground_truth_from_annotation(data::read_point_cloud(annotation), config);
    return gt;
  }
  if (cache.empty())
    spdlog::info("day {}: ground truth from {} labelled scans", day, seq.size());
  else
    spdlog::info("day {}: ground truth from {} labelled scans (cache it with `roctomap groundtruth --out {}`)", day,
                 seq.size(), cache);
  gt.source = "labelled scans of " + seq.dir();
  if (!s.class_map.empty()) gt.source += " (class map " + fingerprinted(s.class_map) + ")";
  gt.map = mapping::build_ground_truth(seq, config);
  return gt;
}

}  // namespace

DayGroundTruth build_day_ground_truth(const GroundTruthSource& s, const std::string& day, double resolution,
                                      const std::string& annotation) {
  return build(s, day, resolution, annotation, "");
}

DayGroundTruth day_ground_truth(const GroundTruthSource& s, const std::string& day, double resolution) {
  const std::string given = s.dir.empty() ? "" : (fs::path(s.dir) / (day + ".ply")).string();
  const std::string cached = s.data_root.empty() ? "" : (fs::path(s.data_root) / "groundtruth" / (day + ".ply")).string();
  for (const std::string& p : {given, cached})
    if (!p.empty() && fs::exists(p)) {
      spdlog::info("day {}: ground truth {}", day, p);
      return {mapping::load_ground_truth(p, resolution), fingerprinted(p)};
    }
  if (s.data_root.empty()) throw data::DataError(given, "no ground truth of day " + day);
  return build(s, day, resolution, "", cached);
}

}  // namespace roctomap::pipeline
