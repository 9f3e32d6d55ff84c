#pragma once
// Resumable stages of a long job: a stage's folder holds stage.json with the
// fingerprint of its inputs, written last (atomically) when the stage has
// finished, so its presence with the same fingerprint means "done with these
// inputs".
#include <nlohmann/json.hpp>
#include <string>

namespace roctomap::pipeline {

// Whether DIR/stage.json exists and records `inputs` (any JSON: settings and
// the fingerprints of upstream stages).
bool stage_done(const std::string& dir, const nlohmann::json& inputs);
// Writes DIR/stage.json: the inputs, the seconds it took, and `outputs`.
void mark_stage_done(const std::string& dir, const nlohmann::json& inputs, double seconds,
                     const nlohmann::json& outputs = nlohmann::json::object());
// The stage.json of a finished stage (empty object when there is none).
nlohmann::json read_stage(const std::string& dir);

}  // namespace roctomap::pipeline
