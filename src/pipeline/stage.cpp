#include "pipeline/stage.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "core/atomic_file.hpp"

namespace roctomap::pipeline {
namespace fs = std::filesystem;
using nlohmann::json;

json read_stage(const std::string& dir) {
  const fs::path p = fs::path(dir) / "stage.json";
  std::ifstream in(p);
  if (!in) return json::object();
  try {
    return json::parse(in);
  } catch (const json::exception&) {
    return json::object();  // a damaged stamp: the stage reruns
  }
}

bool stage_done(const std::string& dir, const json& inputs) {
  const json s = read_stage(dir);
  return s.contains("inputs") && s["inputs"] == inputs;
}

void mark_stage_done(const std::string& dir, const json& inputs, double seconds, const json& outputs) {
  fs::create_directories(dir);
  core::write_text_atomic((fs::path(dir) / "stage.json").string(),
                  json{{"inputs", inputs}, {"seconds", seconds}, {"outputs", outputs}}.dump(2) + "\n");
}

StageTime run_stage(const std::string& name, const std::string& dir, const json& inputs,
                    const std::function<json(bool resume)>& fn) {
  StageTime t{name, 0, false};
  if (stage_done(dir, inputs)) {
    t.reused = true;
    t.seconds = read_stage(dir).value("seconds", 0.0);
    spdlog::info("[{}] up to date, reused ({})", name, dir);
    return t;
  }
  const std::string started = (fs::path(dir) / "stage.started.json").string();
  bool resume = false;
  {
    std::ifstream in(started);
    if (in) {
      try {
        resume = json::parse(in) == inputs;
      } catch (const json::exception&) {
      }
    }
  }
  fs::create_directories(dir);
  fs::remove(fs::path(dir) / "stage.json");
  core::write_text_atomic(started, inputs.dump(2) + "\n");
  spdlog::info("[{}] {}", name, resume ? "resuming" : "running");
  const auto start = std::chrono::steady_clock::now();
  const json outputs = fn(resume);
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  mark_stage_done(dir, inputs, t.seconds, outputs);
  spdlog::info("[{}] done in {:.1f} s", name, t.seconds);
  return t;
}

}  // namespace roctomap::pipeline
