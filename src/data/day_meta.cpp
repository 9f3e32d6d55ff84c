#include "data/day_meta.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/atomic_file.hpp"
#include "data/types.hpp"

namespace roctomap::data {

void write_day_yaml(const std::string& path, const DayMeta& meta) {
  char start[64];
  std::snprintf(start, sizeof start, "%.1f", meta.start_time);
  const std::string text = "day: " + std::to_string(meta.day) + "\nstart_time: " + start +
                           (meta.start_note.empty() ? "" : "  # " + meta.start_note) +
                           "\nscans: " + std::to_string(meta.scans) + "\n";
  core::AtomicWrite out(path);
  {
    std::ofstream f(out.temp());
    f << text;
    if (!f) throw DataError(path, "write failed");
  }
  out.commit();
}

std::optional<double> read_day_start_time(const std::string& path) {
  if (!std::filesystem::exists(path)) return std::nullopt;
  YAML::Node node;
  try {
    node = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw DataError(path, std::string("not valid YAML: ") + e.what());
  }
  if (!node["start_time"]) return std::nullopt;
  double t = 0;
  try {
    t = node["start_time"].as<double>();
  } catch (const YAML::Exception&) {
    throw DataError(path, "start_time is not a number");
  }
  if (!std::isfinite(t)) throw DataError(path, "start_time is not finite");
  return t;
}

}  // namespace roctomap::data
