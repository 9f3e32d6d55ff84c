#include "pipeline/stage.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;

nlohmann::json read_stage(const std::string& dir) {
  const fs::path p = fs::path(dir) / "stage.json";
  std::ifstream in(p);
  if (!in) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nlohmann::json::object();  // a damaged stamp: the stage reruns
  }
}

bool stage_done(const std::string& dir, const nlohmann::json& inputs) {
  const nlohmann::json s = read_stage(dir);
  return s.contains("inputs") && s["inputs"] == inputs;
}

void mark_stage_done(const std::string& dir, const nlohmann::json& inputs, double seconds,
                     const nlohmann::json& outputs) {
  fs::create_directories(dir);
  const std::string path = (fs::path(dir) / "stage.json").string();
  core::AtomicWrite w(path);
  {
    std::ofstream out(w.temp());
    out << nlohmann::json{{"inputs", inputs}, {"seconds", seconds}, {"outputs", outputs}}.dump(2) << '\n';
    if (!out) throw std::runtime_error(path + ": cannot write");
  }
  w.commit();
}

}  // namespace roctomap::pipeline
