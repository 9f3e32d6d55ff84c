#pragma once
// Resumable stages of a long job: a stage's folder holds stage.json with the
// fingerprint of its inputs, written last (atomically) when the stage has
// finished, so its presence with the same fingerprint means "done with these
// inputs".
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

namespace roctomap::pipeline {

struct StageTime {
  std::string stage;
  double seconds = 0;
  bool reused = false;
};

// Whether DIR/stage.json exists and records `inputs` (any JSON: settings and
// the fingerprints of upstream stages).
bool stage_done(const std::string& dir, const nlohmann::json& inputs);
// Writes DIR/stage.json: the inputs, the seconds it took, and `outputs`.
void mark_stage_done(const std::string& dir, const nlohmann::json& inputs, double seconds,
                     const nlohmann::json& outputs = nlohmann::json::object());
// The stage.json of a finished stage (empty object when there is none).
nlohmann::json read_stage(const std::string& dir);

// A stage: skipped when done with the same inputs, else run and stamped with
// what fn returns. The inputs are also written when the stage starts
// (DIR/stage.started.json), so a stage interrupted and rerun with the same
// inputs resumes its training checkpoints (fn(true)); with other inputs it
// starts over (fn(false)).
StageTime run_stage(const std::string& name, const std::string& dir, const nlohmann::json& inputs,
                    const std::function<nlohmann::json(bool resume)>& fn);


}  // namespace roctomap::pipeline
