#include "data/day_writer.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "core/classes.hpp"
#include "data/day_meta.hpp"
#include "data/semantickitti.hpp"
#include "data/velodyne_bin.hpp"

namespace roctomap::data {
namespace fs = std::filesystem;
namespace {

std::string frame_name(size_t i) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06zu", i);
  return buf;
}

}  // namespace

uint32_t DayWriter::semantic_id(int32_t cls) {
  switch (cls) {
    case kCar: return 10;
    case kPedestrian: return 30;
    case kCyclist: return 31;
    case kBackground: return 99;
    default: return 0;  // do not care
  }
}

DayWriter::DayWriter(const std::string& root, const std::string& day) : day_(day) {
  const fs::path seqs = fs::path(root) / "sequences";
  target_ = (seqs / day).string();
  if (day.empty() || day.size() > 4 || !std::all_of(day.begin(), day.end(), [](char c) { return c >= '0' && c <= '9'; }))
    throw DataError(target_, "day name '" + day + "' is not a sequence number (1 to 4 digits, e.g. 01)");
  if (fs::exists(target_)) throw DataError(target_, "day already exists (remove it to import again)");
  temp_ = (seqs / ("." + day + ".tmp." + std::to_string(::getpid()))).string();
  std::error_code ec;
  fs::remove_all(temp_, ec);
  fs::create_directories(fs::path(temp_) / "velodyne", ec);
  if (ec) throw DataError(temp_, "cannot create folder: " + ec.message());
}

DayWriter::~DayWriter() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(temp_, ec);
}

void DayWriter::add(const Scan& scan) {
  const int labelled = scan.label.empty() ? 0 : 1;
  if (labelled_ >= 0 && labelled != labelled_)
    throw DataError(target_, "scan " + std::to_string(scans_) + (labelled ? " has labels but earlier scans have none"
                                                                           : " has no labels but earlier scans have"));
  if (labelled_ < 0 && labelled) fs::create_directories(fs::path(temp_) / "labels");
  labelled_ = labelled;
  const std::string name = frame_name(scans_);
  write_velodyne_bin((fs::path(temp_) / "velodyne" / (name + ".bin")).string(), scan);
  if (labelled) {
    raw_.resize(scan.label.size());
    for (size_t i = 0; i < raw_.size(); ++i) {
      const uint32_t inst = scan.instance.size() == raw_.size() ? std::min<uint32_t>(scan.instance[i], 0xFFFF) : 0;
      raw_[i] = semantic_id(scan.label[i]) | inst << 16;
    }
    write_label_file((fs::path(temp_) / "labels" / (name + ".label")).string(), std::span<const uint32_t>(raw_));
  }
  ++scans_;
}

std::string DayWriter::commit(const DayFinish& f) {
  if (scans_ == 0) throw DataError(target_, "no scans to write");
  if (f.times.size() != scans_)
    throw std::invalid_argument("DayWriter::commit: " + std::to_string(f.times.size()) + " times for " + std::to_string(scans_) + " scans");
  if (!f.poses.empty() && f.poses.size() != scans_)
    throw std::invalid_argument("DayWriter::commit: " + std::to_string(f.poses.size()) + " poses for " + std::to_string(scans_) + " scans");
  const fs::path dir(temp_);
  const double start = std::floor(f.times.front() * 10.0) / 10.0;
  std::vector<double> rel(f.times.size());
  for (size_t i = 0; i < rel.size(); ++i) rel[i] = f.times[i] - start;
  write_times((dir / "times.txt").string(), rel);
  if (!f.poses.empty()) write_poses((dir / "poses.txt").string(), f.poses, f.lidar_to_camera);
  write_calib((dir / "calib.txt").string(), f.lidar_to_camera);
  write_day_yaml((dir / "day.yaml").string(), {std::stoi(day_), start, scans_, f.start_note});

  if (fs::exists(target_)) throw DataError(target_, "day appeared while importing (another import?)");
  std::error_code ec;
  fs::rename(temp_, target_, ec);
  if (ec) throw DataError(target_, "cannot rename the imported day into place: " + ec.message());
  committed_ = true;
  return target_;
}

}  // namespace roctomap::data
