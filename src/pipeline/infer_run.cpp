#include "pipeline/infer_run.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "mapping/map_export.hpp"
#include "mapping/mapping_run.hpp"
#include "core/atomic_file.hpp"
#include "core/image.hpp"
#include "train/progress.hpp"
#include "core/timing.hpp"
#include "pipeline/day_poses.hpp"
#include "pipeline/registration_map_file.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

// The cells observed during the day (last observation at or after its start).
std::vector<mapping::CellView> day_cells(const mapping::SemanticMap& map, double day_start) {
  std::vector<mapping::CellView> cells = map.cells();
  std::erase_if(cells, [&](const mapping::CellView& c) { return c.last_time < day_start; });
  return cells;
}

// Cells of a follower map take the first map's occupancy (followers keep no tree).
void take_occupancy(std::vector<mapping::CellView>& cells, const mapping::SemanticMap& first) {
  const octomap::OcTree& tree = first.occupancy().tree();
  for (mapping::CellView& c : cells) {
    const octomap::OcTreeNode* n = tree.search(c.key);
    c.occupancy = n ? static_cast<float>(n->getOccupancy()) : 0.0f;
  }
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// OUT/progress.json of an interrupted run, or an empty object.
nlohmann::json read_progress(const std::string& out_dir) {
  const std::string path = (fs::path(out_dir) / "progress.json").string();
  if (!fs::exists(path)) return nlohmann::json::object();
  try {
    nlohmann::json j = nlohmann::json::parse(read_file(path));
    if (!j.contains("days_done") || !j.contains("next_frame")) throw std::runtime_error("incomplete");
    return j;
  } catch (const std::exception& e) {
    throw data::DataError(path, std::string("not a progress file of roctomap infer: ") + e.what());
  }
}

// The registration map as it was after `day`.
odometry::RegistrationMap registration_map_until(const odometry::RegistrationMap& map, const std::string& day) {
  for (size_t k = map.days().size(); k-- > 0;)
    if (map.days()[k].name == day) return map.first_days(k + 1);
  return map;
}

}  // namespace

InferSummary run_infer(const InferConfig& config, const mapping::Detector& detector, const nn::FusionLstm* lstm,
                       const std::vector<MapOutput>& outputs) {
  if (outputs.empty()) throw std::invalid_argument("run_infer: no map to build");
  // Resume: the days already in the saved maps (the same for every output).
  std::vector<std::string> days = config.days;
  std::vector<std::string> days_done;
  int64_t resume_frame = -1;
  if (config.resume) {
    const nlohmann::json p = read_progress(outputs[0].out_dir);
    if (!p.empty()) {
      days_done = p["days_done"].get<std::vector<std::string>>();
      resume_frame = p["next_frame"].get<int64_t>();
      if (days_done.size() > days.size() || !std::equal(days_done.begin(), days_done.end(), days.begin()))
        throw std::invalid_argument("--resume: " + outputs[0].out_dir + " holds days that are not the first of --days");
      days.erase(days.begin(), days.begin() + static_cast<std::ptrdiff_t>(days_done.size()));
    }
  }
  const bool resuming = resume_frame >= 0;
  std::vector<std::unique_ptr<mapping::SemanticMap>> maps;
  for (size_t m = 0; m < outputs.size(); ++m) {
    const MapOutput& out = outputs[m];
    if (out.config.fusion != mapping::FusionType::kBayes && lstm == nullptr) {
      throw std::invalid_argument("map '" + out.name + "': " + mapping::fusion_type_name(out.config.fusion) +
                                  " fusion needs fusion weights (an LSTM)");
    }
    if (config.resume && !out.save_map)
      throw std::invalid_argument("map '" + out.name + "' is not saved, so its run cannot resume");
    std::error_code ec;
    fs::create_directories(fs::path(out.out_dir) / "days", ec);
    if (ec) throw std::runtime_error(out.out_dir + ": cannot create the output folder: " + ec.message());
    const std::string saved =
        (fs::path(out.out_dir) / read_progress(out.out_dir).value("map", std::string("map.h5"))).string();
    if (resuming) {
      maps.push_back(mapping::SemanticMap::load(saved, lstm));
      spdlog::info("resuming {} after day {} ({} cells)", out.out_dir, days_done.back(), maps.back()->num_cells());
    } else if (m == 0 && !config.load_map.empty()) {
      maps.push_back(mapping::SemanticMap::load(config.load_map, lstm));
      spdlog::info("continuing the map {} ({} cells)", config.load_map, maps.back()->num_cells());
    } else {
      maps.push_back(std::make_unique<mapping::SemanticMap>(out.config, lstm));
    }
  }
  mapping::SemanticMap& first = *maps[0];
  // The LSTM maps that follow a Bayes map step from the same pooled input
  // products as when they lead (the same bits whichever map leads).
  for (size_t m = 1; m < maps.size(); ++m)
    if (outputs[m].config.fusion != mapping::FusionType::kBayes) first.pool_input_gates_for(lstm);
  const double resolution = first.config().occupancy.resolution;

  mapping::MapRunConfig run;
  run.scan_stride = config.scan_stride;
  // Poses: the days' own, else estimated into OUT/poses; the registration map on the way.
  std::optional<odometry::RegistrationMap> prior;
  if (!config.load_map.empty()) prior = read_registration_map(config.load_map);
  std::vector<std::string> all_days = days_done;
  all_days.insert(all_days.end(), days.begin(), days.end());
  DayPoses day_poses = prepare_day_poses(config.data_root, all_days, outputs[0].out_dir, run.class_map,
                                         std::move(prior), run.scan_stride, config.odometry, config.progress);
  run.pose_files = day_poses.pose_files;
  for (const mapping::CellView& c : first.cells()) run.first_frame = std::max(run.first_frame, c.last_frame + 1);
  if (resuming) run.first_frame = resume_frame;

  const std::string timing_path = (fs::path(outputs[0].out_dir) / "timing.csv").string();
  std::string timing =
      "day,scan,frame,points,clusters,ground_ms,cluster_ms,network_ms,transform_ms,insert_ms,"
      "pooling_ms,fusion_ms,total_ms,observed_cells,map_cells\n";
  if (resuming && fs::exists(timing_path)) {
    // timing.csv is written before progress.json: keep the rows of the days
    // the saved map holds (a run killed in between wrote the next day's too).
    std::istringstream in(read_file(timing_path));
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      const std::string day = line.substr(0, line.find(','));
      if (std::find(days_done.begin(), days_done.end(), day) != days_done.end()) timing += line + "\n";
    }
  }
  std::vector<double> ground, cluster, network, insert, pooling, fusion, total;
  InferSummary summary;
  summary.day_cells.resize(maps.size());
  std::unique_ptr<ProgressBar> bar;
  const auto started = std::chrono::steady_clock::now();

  mapping::MapRunCallbacks cb;
  cb.day_start = [&](const mapping::DayInfo& day) {
    bar = std::make_unique<ProgressBar>("day " + day.name, static_cast<int64_t>(day.scans),
                                        config.progress ? stderr : nullptr);
  };
  cb.scan = [&](const mapping::ScanRecord& r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (size_t m = 1; m < maps.size(); ++m) maps[m]->fuse(r.observations);
    const double follow_ms = core::ms_since(t0);
    const mapping::DetectorTimings& d = r.detection.timings;
    const mapping::ScanTimings& t = r.timings;
    const double scan_ms = d.total_ms + t.total_ms;
    char row[320];
    std::snprintf(row, sizeof row, "%s,%zu,%lld,%zu,%lld,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%zu,%zu\n",
                  r.day.name.c_str(), r.index, static_cast<long long>(r.frame), r.scan.size(),
                  static_cast<long long>(r.detection.num_clusters()), d.ground_ms, d.cluster_ms, d.network_ms,
                  t.transform_ms, t.insert_ms, t.pooling_ms, t.fusion_ms, scan_ms, r.observations.keys.size(),
                  first.num_cells());
    timing += row;
    ground.push_back(d.ground_ms);
    cluster.push_back(d.cluster_ms);
    network.push_back(d.network_ms);
    insert.push_back(t.insert_ms);
    pooling.push_back(t.pooling_ms);
    fusion.push_back(t.fusion_ms);
    total.push_back(scan_ms);
    ++summary.scans;
    char status[96];
    std::snprintf(status, sizeof status, "%.0f ms/scan, %zu cells%s", scan_ms, first.num_cells(),
                  maps.size() > 1 ? (", +" + std::to_string(static_cast<int>(follow_ms)) + " ms other maps").c_str() : "");
    bar->update(static_cast<int64_t>(r.index) + 1, status);
  };
  cb.day_end = [&](const mapping::DayInfo& day) {
    bar->finish();
    for (size_t m = 0; m < maps.size(); ++m) {
      std::vector<mapping::CellView> cells = day_cells(*maps[m], day.offset);
      if (m > 0) take_occupancy(cells, first);
      summary.day_cells[m].push_back(cells.size());
      const fs::path dir = fs::path(outputs[m].out_dir) / "days" / day.name;
      fs::create_directories(dir);
      mapping::write_cells_ply((dir / "cells.ply").string(), cells, resolution);
      if (outputs[m].write_exports) {
        write_png(mapping::render_cells_bev(cells, resolution, mapping::MapBevView{},
                                            outputs[m].name + ": day " + day.name + " (" +
                                                std::to_string(cells.size()) + " cells)"),
                  (dir / "bev.png").string());
      }
    }
  };
  // After every day: its map saved atomically, then the progress that names it.
  const auto day_exports = cb.day_end;
  cb.day_end = [&](const mapping::DayInfo& day) {
    day_exports(day);
    days_done.push_back(day.name);
    core::write_text_atomic(timing_path, timing);
    // The map of each day gets its own file and progress.json, written after
    // it, is what names the current one: a run killed between the two finds
    // the previous day's map and progress together.
    for (size_t m = 0; m < maps.size(); ++m) {
      if (!outputs[m].save_map) continue;
      const fs::path dir(outputs[m].out_dir);
      const std::string previous = read_progress(dir.string()).value("map", std::string());
      const std::string name = "map_day" + day.name + ".h5";
      maps[m]->save((dir / name).string());
      write_registration_map((dir / name).string(), registration_map_until(day_poses.map, day.name));
      const nlohmann::json progress = {{"days_done", days_done},
                                       {"next_frame", day.first_frame + static_cast<int64_t>(day.scans)},
                                       {"map", name}};
      core::write_text_atomic((dir / "progress.json").string(), progress.dump(2) + "\n");
      if (!previous.empty() && previous != name) fs::remove(dir / previous);
    }
  };
  if (!days.empty()) mapping::map_days(config.data_root, days, detector, first, run, cb);

  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  summary.median = {median(ground), median(cluster), median(network), median(insert),
                    median(pooling), median(fusion), median(total)};
  core::write_text_atomic(timing_path, timing);
  // The last day's map becomes map.h5 (a hard link, then the progress, then
  // the day's name goes: a kill at any point leaves progress.json naming a file
  // that exists).
  for (size_t m = 0; m < maps.size(); ++m) {
    if (!outputs[m].save_map) continue;
    const fs::path dir(outputs[m].out_dir);
    nlohmann::json progress = read_progress(dir.string());
    const std::string name = progress.value("map", std::string());
    if (name.empty() || name == "map.h5") continue;
    fs::remove(dir / "map.h5");
    std::error_code ec;
    fs::create_hard_link(dir / name, dir / "map.h5", ec);
    if (ec) fs::copy_file(dir / name, dir / "map.h5", fs::copy_options::overwrite_existing);
    progress["map"] = "map.h5";
    core::write_text_atomic((dir / "progress.json").string(), progress.dump(2) + "\n");
    fs::remove(dir / name);
  }
  for (size_t m = 0; m < maps.size(); ++m) {
    const fs::path dir(outputs[m].out_dir);
    summary.map_cells.push_back(maps[m]->num_cells());
    summary.map_bytes.push_back(maps[m]->memory_bytes());
    if (outputs[m].write_exports) {
      std::vector<mapping::CellView> cells = maps[m]->cells();
      if (m > 0) take_occupancy(cells, first);
      std::erase_if(cells, [&](const mapping::CellView& c) { return c.occupancy <= 0.5f; });
      mapping::write_color_octree((dir / "map.ot").string(), cells, resolution);
      mapping::write_cells_ply((dir / "map.ply").string(), cells, resolution);
    }
  }
  return summary;
}

}  // namespace roctomap::pipeline
