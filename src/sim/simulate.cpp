#include "sim/simulate.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "core/atomic_file.hpp"
#include "data/day_meta.hpp"
#include "data/semantickitti.hpp"
#include "data/velodyne_bin.hpp"
#include "sim/bev.hpp"
#include "sim/hash_rng.hpp"
#include "sim/labels.hpp"

namespace roctomap::sim {
namespace fs = std::filesystem;
namespace {

// poses.txt and times.txt: 10 and 7 significant digits (sub-micrometre, and
// microseconds within a day).
constexpr data::NumberFormat kPoseFormat{true, 9}, kTimeFormat{true, 6};

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void check_config(const SimConfig& c) {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("simulator config: " + what);
  };
  need(c.days >= 1 && c.days <= 99, "days must be 1..99 (two-digit sequence names)");
  need(c.scans_per_day >= 1 && c.scans_per_day <= 999999, "scans per day must be 1..999999");
  need(c.turn_stride >= 0, "turn stride must be >= 0");
  need(c.rate_hz > 0.0, "sensor rate must be positive");
  need(c.sensor.azimuth_steps >= 8, "azimuth steps must be at least 8");
  need(c.sensor.max_range > c.sensor.min_range && c.sensor.min_range >= 0.0f, "need 0 <= min range < max range");
  need(c.sensor.range_sigma >= 0.0f, "range noise must be >= 0");
  need(c.sensor.dropout >= 0.0f && c.sensor.dropout < 1.0f, "dropout must be in [0, 1)");
  need(c.lot.robot_speed > 0.0, "robot speed must be positive");
  for (int d : c.bev_days) need(d >= 1 && d <= c.days, "bird's-eye-view day " + std::to_string(d) + " is not simulated");
}

// Refuses a folder that already holds a dataset, unless forced; then clears
// what an earlier run wrote.
void prepare_output(const std::string& out_dir, bool force) {
  const fs::path root(out_dir);
  const fs::path seq = root / "sequences";
  if (fs::exists(seq) && !fs::is_empty(seq)) {
    if (!force)
      throw std::runtime_error("output folder '" + out_dir +
                               "' already contains a dataset (sequences/); use --force to replace it");
    fs::remove_all(seq);
  }
  if (force && fs::exists(root)) {
    fs::remove(root / "summary.json");
    for (const auto& e : fs::directory_iterator(root)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("bev_day", 0) == 0 && e.path().extension() == ".png") fs::remove(e.path());
    }
  }
  fs::create_directories(seq);
}

// The sensor turns (0-based, at rate_hz) whose scans are written.
std::vector<int64_t> written_turns(const SimConfig& cfg, double duration) {
  const int64_t turns = std::max<int64_t>(1, static_cast<int64_t>(std::floor(duration * cfg.rate_hz)) + 1);
  std::vector<int64_t> out;
  if (cfg.turn_stride > 0) {
    for (int64_t i = 0; i < cfg.scans_per_day && i * cfg.turn_stride < turns; ++i) out.push_back(i * cfg.turn_stride);
  } else {
    const int64_t n = std::min<int64_t>(cfg.scans_per_day, turns);
    for (int64_t i = 0; i < n; ++i) out.push_back(n == 1 ? 0 : i * (turns - 1) / (n - 1));
  }
  return out;
}

nlohmann::json summary_json(const SimSummary& s) {
  nlohmann::json per_id = nlohmann::json::object(), names = nlohmann::json::object();
  for (const auto& [id, n] : s.points_per_semantic) {
    per_id[std::to_string(id)] = n;
    names[std::to_string(id)] = semantic_name(id);
  }
  nlohmann::json per_class = nlohmann::json::object();
  for (int c = 0; c < kNumClasses; ++c) per_class[class_names()[c]] = s.points_per_class[c];
  per_class["unlabeled"] = s.points_unlabeled;
  nlohmann::json days = nlohmann::json::array();
  for (const DayStats& d : s.per_day)
    days.push_back({{"day", d.day}, {"scans", d.scans}, {"mean_points", d.mean_points}, {"seconds", d.seconds}});
  return {{"preset", s.preset},
          {"seed", s.seed},
          {"days", s.days},
          {"scans_per_day", s.scans_per_day},
          {"azimuth_steps", s.azimuth_steps},
          {"scans", s.scans},
          {"mean_points_per_scan", s.mean_points_per_scan},
          {"points_per_semantic_id", per_id},
          {"semantic_names", names},
          {"points_per_class", per_class},
          {"per_day", days},
          {"wall_seconds", s.wall_seconds}};
}

}  // namespace

SimConfig preset(const std::string& name) {
  SimConfig c;
  c.preset = name;
  if (name == "small") {
    c.scans_per_day = 80;
    c.sensor.azimuth_steps = 512;
  } else if (name == "paper") {
    c.scans_per_day = 400;
    c.sensor.azimuth_steps = 2170;
  } else {
    throw std::invalid_argument("unknown simulator preset '" + name + "' (known: small, paper)");
  }
  return c;
}

SimSummary simulate_dataset(const SimConfig& cfg, const std::string& out_dir, const ProgressFn& progress) {
  const auto t_start = Clock::now();
  check_config(cfg);
  prepare_output(out_dir, cfg.force);
  const ParkingLot lot(cfg.lot, cfg.seed, cfg.days);

  SimSummary sum;
  sum.preset = cfg.preset;
  sum.seed = cfg.seed;
  sum.days = cfg.days;
  sum.scans_per_day = cfg.scans_per_day;
  sum.azimuth_steps = cfg.sensor.azimuth_steps;
  uint64_t total_points = 0;

  for (int k = 1; k <= cfg.days; ++k) {
    const auto t_day = Clock::now();
    const Day day = lot.day(k);
    const Scene scene(lot.ground(), day.statics);
    const std::vector<int64_t> turns = written_turns(cfg, day.duration());

    char seq_name[16];
    std::snprintf(seq_name, sizeof seq_name, "%02d", k);
    const fs::path seq = fs::path(out_dir) / "sequences" / seq_name;
    fs::create_directories(seq / "velodyne");
    fs::create_directories(seq / "labels");

    const bool draw = std::find(cfg.bev_days.begin(), cfg.bev_days.end(), k) != cfg.bev_days.end();
    const size_t bev_every = std::max<size_t>(1, (turns.size() + cfg.bev_scans - 1) / std::max(1, cfg.bev_scans));
    std::vector<float> bev_points;
    std::vector<uint32_t> bev_labels;
    std::vector<Eigen::Vector2d> bev_path;

    std::vector<data::Pose> poses;
    std::vector<double> times;
    std::vector<Primitive> movers;
    uint64_t day_points = 0;
    for (size_t i = 0; i < turns.size(); ++i) {
      // Pose and movers at the turn's time, then one turn of the lidar.
      const double t = static_cast<double>(turns[i]) / cfg.rate_hz;
      const Eigen::Isometry3d pose = lot.robot_pose(day, t);
      movers.clear();
      movers_at(day, t, movers);
      const LidarScan scan = scan_hdl32(scene, movers, pose, cfg.sensor, hash_key(cfg.seed, 0x5343414E, k, i));

      // Files: x y z reflectance (always 0) and the labels.
      const size_t n = scan.size();
      char frame[32];
      std::snprintf(frame, sizeof frame, "%06zu", i);
      data::write_velodyne_bin((seq / "velodyne" / (std::string(frame) + ".bin")).string(), scan.xyz);
      data::write_label_file((seq / "labels" / (std::string(frame) + ".label")).string(),
                             std::span<const uint32_t>(scan.label));
      poses.push_back(pose);
      times.push_back(t);

      // Statistics.
      day_points += n;
      for (uint32_t l : scan.label) {
        const uint16_t sem = semantic_of(l);
        ++sum.points_per_semantic[sem];
        const int c = class_of(sem);
        if (c == kIgnoreLabel) {
          ++sum.points_unlabeled;
        } else {
          ++sum.points_per_class[c];
        }
      }

      // Bird's-eye view: every bev_every-th scan in the world frame.
      if (draw && i % bev_every == 0) {
        const Eigen::Matrix3f R = pose.linear().cast<float>();
        const Eigen::Vector3f o = pose.translation().cast<float>();
        for (size_t p = 0; p < n; ++p) {
          const Eigen::Vector3f w = R * Eigen::Vector3f(scan.xyz[3 * p], scan.xyz[3 * p + 1], scan.xyz[3 * p + 2]) + o;
          bev_points.insert(bev_points.end(), {w.x(), w.y(), w.z()});
        }
        bev_labels.insert(bev_labels.end(), scan.label.begin(), scan.label.end());
      }
    }
    data::write_poses((seq / "poses.txt").string(), poses, data::Pose::Identity(), kPoseFormat);
    data::write_times((seq / "times.txt").string(), times, kTimeFormat);
    data::write_calib((seq / "calib.txt").string());
    data::write_day_yaml((seq / "day.yaml").string(),
                         {k, day_start_time(k), turns.size(), "s, day k starts at (k - 1) * 86400 + 9 * 3600"});

    if (draw) {
      for (double s = 0.0; s <= day.robot_path.length(); s += 0.5) bev_path.push_back(day.robot_path.at(s));
      char name[32], title[64];
      std::snprintf(name, sizeof name, "bev_day%02d.png", k);
      std::snprintf(title, sizeof title, "day %d: %zu scans", k, (turns.size() + bev_every - 1) / bev_every);
      write_png(render_bev(bev_points, bev_labels, bev_path, {lot.bounds(), 6.0f, title}),
                (fs::path(out_dir) / name).string());
    }

    DayStats st;
    st.day = k;
    st.scans = static_cast<int>(turns.size());
    st.mean_points = turns.empty() ? 0.0 : static_cast<double>(day_points) / turns.size();
    st.seconds = seconds_since(t_day);
    sum.per_day.push_back(st);
    sum.scans += st.scans;
    total_points += day_points;
    if (progress) progress(st);
  }

  sum.mean_points_per_scan = sum.scans ? static_cast<double>(total_points) / sum.scans : 0.0;
  sum.wall_seconds = seconds_since(t_start);
  const std::string summary_path = (fs::path(out_dir) / "summary.json").string();
  core::write_text_atomic(summary_path, summary_json(sum).dump(2) + "\n");
  return sum;
}

}  // namespace roctomap::sim
