#include "data/semantickitti.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "data/binary_file.hpp"
#include "data/kitti_calib.hpp"
#include "data/velodyne_bin.hpp"
#include "core/atomic_file.hpp"

namespace roctomap::data {
namespace fs = std::filesystem;
namespace {

// The non-blank lines of a text file, with their 1-based line numbers.
std::vector<std::pair<int, std::string>> read_lines(const std::string& path, const std::string& what) {
  std::ifstream f(path);
  if (!f) throw DataError(path, "cannot open " + what);
  std::vector<std::pair<int, std::string>> lines;
  std::string line;
  int lineno = 0;
  while (std::getline(f, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.emplace_back(lineno, line);
  }
  return lines;
}

// Every whitespace-separated token of `line` as a finite number.
std::vector<double> parse_numbers(const std::string& line, const std::string& path, int lineno) {
  std::istringstream ss(line);
  std::vector<double> v;
  std::string tok;
  while (ss >> tok) {
    char* end = nullptr;
    const double x = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0')
      throw DataError(path, "line " + std::to_string(lineno) + ": '" + tok + "' is not a number");
    if (!std::isfinite(x)) throw DataError(path, "line " + std::to_string(lineno) + ": NaN or infinite value");
    v.push_back(x);
  }
  return v;
}

// Frame number of a file named NNNNNN.ext; -1 when the stem is not all digits.
int64_t frame_of(const fs::path& p) {
  const std::string stem = p.stem().string();
  if (stem.empty() || stem.size() > 18 || !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return -1;
  return std::stoll(stem);
}

template <class WriteBody>
void write_text_atomic(const std::string& path, WriteBody body) {
  core::AtomicWrite out(path);
  {
    std::ofstream f(out.temp());
    if (!f) throw DataError(path, "cannot write");
    body(f);
    if (!f) throw DataError(path, "write failed");
  }
  out.commit();
}

// One number as `format` prints it.
std::string number(double v, NumberFormat format) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format.scientific ? "%.*e" : "%.*g", format.precision, v);
  return buf;
}

// The 12 numbers of a 3x4 row-major matrix on one line.
std::string matrix_line(const Eigen::Matrix4d& m, NumberFormat format) {
  std::string s;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) {
      s += number(m(r, c), format);
      s += r == 2 && c == 3 ? '\n' : ' ';
    }
  return s;
}

}  // namespace

std::vector<Pose> read_poses(const std::string& path, const Pose& Tr) {
  const Pose Tr_inv = Tr.inverse();
  std::vector<Pose> poses;
  for (const auto& [lineno, line] : read_lines(path, "poses file")) {
    const std::vector<double> m = parse_numbers(line, path, lineno);
    if (m.size() != 12)
      throw DataError(path, "line " + std::to_string(lineno) + ": expected 12 numbers (3x4 row-major), got " +
                                std::to_string(m.size()));
    // P is the camera pose; the lidar pose is Tr^-1 * P * Tr.
    poses.push_back(Tr_inv * pose_from_3x4(m, path, "line " + std::to_string(lineno)) * Tr);
  }
  return poses;
}

std::vector<double> read_times(const std::string& path) {
  std::vector<double> times;
  for (const auto& [lineno, line] : read_lines(path, "times file")) {
    const std::vector<double> v = parse_numbers(line, path, lineno);
    if (v.size() != 1)
      throw DataError(path, "line " + std::to_string(lineno) + ": expected one time, got " + std::to_string(v.size()) +
                                " numbers");
    if (!times.empty() && v[0] < times.back())
      throw DataError(path, "line " + std::to_string(lineno) + ": time goes backwards");
    times.push_back(v[0]);
  }
  return times;
}

void write_poses(const std::string& path, const std::vector<Pose>& poses, const Pose& Tr, NumberFormat format) {
  // With the identity the poses are written as they are (no products that
  // could turn a -0 into 0).
  const bool identity = Tr.matrix() == Eigen::Matrix4d::Identity();
  const Pose Tr_inv = Tr.inverse();
  write_text_atomic(path, [&](std::ostream& f) {
    for (const Pose& p : poses) f << matrix_line(identity ? p.matrix() : (Tr * p * Tr_inv).matrix(), format);
  });
}

void write_times(const std::string& path, const std::vector<double>& times, NumberFormat format) {
  write_text_atomic(path, [&](std::ostream& f) {
    for (double t : times) f << number(t, format) << '\n';
  });
}

void write_calib(const std::string& path, const Pose& Tr) {
  write_text_atomic(path, [&](std::ostream& f) {
    for (const char* p : {"P0", "P1", "P2", "P3"}) f << p << ": " << matrix_line(Eigen::Matrix4d::Identity(), {});
    f << "Tr: " << matrix_line(Tr.matrix(), {});
  });
}

void write_label_file(const std::string& path, std::span<const uint32_t> raw) {
  write_binary_atomic(path, raw.data(), raw.size() * sizeof(uint32_t), "label file");
}

void write_label_file(const std::string& path, const std::vector<uint32_t>& semantic_ids,
                      const std::vector<uint32_t>& instance_ids) {
  if (!instance_ids.empty() && instance_ids.size() != semantic_ids.size())
    throw std::invalid_argument("write_label_file: " + std::to_string(instance_ids.size()) + " instance ids for " +
                                std::to_string(semantic_ids.size()) + " points");
  std::vector<uint32_t> raw(semantic_ids.size());
  for (size_t i = 0; i < raw.size(); ++i) {
    const uint32_t inst = instance_ids.empty() ? 0 : instance_ids[i];
    if (semantic_ids[i] > 0xFFFF || inst > 0xFFFF)
      throw std::invalid_argument("write_label_file: id of point " + std::to_string(i) + " does not fit 16 bits");
    raw[i] = semantic_ids[i] | inst << 16;
  }
  write_label_file(path, std::span<const uint32_t>(raw));
}

std::vector<uint32_t> read_label_file(const std::string& path, size_t expected_count) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) throw DataError(path, "cannot open label file");
  const std::streamoff bytes = f.tellg();
  if (bytes < 0) throw DataError(path, "cannot read label file");
  if (bytes % 4 != 0)
    throw DataError(path, "size " + std::to_string(bytes) + " bytes is not a multiple of 4 (uint32 per point): truncated");
  const size_t n = static_cast<size_t>(bytes / 4);
  if (n != expected_count)
    throw DataError(path, "has " + std::to_string(n) + " labels for " + std::to_string(expected_count) + " points");
  std::vector<uint32_t> raw(n);
  f.seekg(0);
  if (n > 0 && !f.read(reinterpret_cast<char*>(raw.data()), bytes)) throw DataError(path, "read failed");
  return raw;
}

SemanticKittiSequence SemanticKittiSequence::open(const std::string& root, const std::string& seq,
                                                  const ClassMap& class_map, const PoseSource& pose_source) {
  SemanticKittiSequence s;
  s.class_map_ = class_map;
  s.dir_ = (fs::path(root) / "sequences" / seq).string();
  if (!fs::is_directory(s.dir_)) throw DataError(s.dir_, "sequence folder does not exist");
  const fs::path velo = fs::path(s.dir_) / "velodyne";
  if (!fs::is_directory(velo)) throw DataError(velo.string(), "scan folder does not exist");

  // Scans, by frame number.
  std::vector<std::pair<int64_t, fs::path>> scans;
  for (const auto& e : fs::directory_iterator(velo)) {
    if (e.path().extension() != ".bin") continue;
    const int64_t frame = frame_of(e.path());
    if (frame < 0) throw DataError(e.path().string(), "scan file name is not a frame number (NNNNNN.bin)");
    scans.emplace_back(frame, e.path());
  }
  std::sort(scans.begin(), scans.end());
  for (const auto& [frame, p] : scans) {
    s.frames_.push_back(frame);
    s.scan_paths_.push_back(p.string());
  }

  // Labels: all or none.
  const fs::path labels = fs::path(s.dir_) / "labels";
  s.has_labels_ = fs::is_directory(labels);
  if (s.has_labels_)
    for (const auto& [frame, p] : scans) {
      const fs::path lp = labels / (p.stem().string() + ".label");
      if (!fs::is_regular_file(lp)) throw DataError(lp.string(), "label file missing for scan " + p.filename().string());
      s.label_paths_.push_back(lp.string());
    }

  const std::string calib = (fs::path(s.dir_) / "calib.txt").string();
  if (fs::exists(calib)) s.tr_ = pose_from_3x4(calib_entry(read_kitti_calib(calib), "Tr", 12, calib), calib, "Tr");

  const std::string poses = pose_source.path.empty() ? (fs::path(s.dir_) / "poses.txt").string() : pose_source.path;
  if (!(pose_source.optional && pose_source.path.empty() && !fs::exists(poses))) s.poses_ = read_poses(poses, s.tr_);
  if (!s.poses_.empty() && s.poses_.size() != scans.size())
    throw DataError(poses, "poses.txt has " + std::to_string(s.poses_.size()) + " poses for " +
                               std::to_string(scans.size()) + " scans");
  if (s.poses_.empty() && !scans.empty() && !pose_source.optional)
    throw DataError(poses, "poses.txt has 0 poses for " + std::to_string(scans.size()) + " scans");
  const std::string times = (fs::path(s.dir_) / "times.txt").string();
  s.times_ = read_times(times);
  if (s.times_.size() != scans.size())
    throw DataError(times, "times.txt has " + std::to_string(s.times_.size()) + " times for " +
                               std::to_string(scans.size()) + " scans");
  return s;
}

const Pose& SemanticKittiSequence::pose(size_t i) const {
  if (poses_.empty()) throw DataError((fs::path(dir_) / "poses.txt").string(), "the sequence has no poses");
  return poses_.at(i);
}

bool has_poses_file(const std::string& root, const std::string& seq) {
  return fs::exists(fs::path(root) / "sequences" / seq / "poses.txt");
}

Scan SemanticKittiSequence::scan(size_t i) const {
  Scan s = read_velodyne_bin(scan_paths_.at(i));
  s.time = times_[i];
  s.index = frames_[i];
  if (has_labels_) {
    const std::vector<uint32_t> raw = read_label_file(label_paths_[i], s.size());
    s.label.resize(raw.size());
    s.instance.resize(raw.size());
    s.semantic.resize(raw.size());
    for (size_t k = 0; k < raw.size(); ++k) {
      s.label[k] = map_label(class_map_, raw[k]);
      s.instance[k] = raw[k] >> 16;
      s.semantic[k] = static_cast<uint16_t>(raw[k] & 0xFFFF);
    }
  }
  return s;
}

std::vector<std::string> list_sequences(const std::string& root) {
  const fs::path dir = fs::path(root) / "sequences";
  if (!fs::is_directory(dir)) throw DataError(dir.string(), "no sequences folder");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory()) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace roctomap::data
