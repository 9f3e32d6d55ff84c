#pragma once
// The JSON side file beside a cells PLY or a ground-truth cloud (FILE.json):
// it carries the map's resolution, which the PLY/PCD itself cannot.
#include <string>

namespace roctomap::mapping {

// The side file's "resolution" in metres; data::DataError naming the side
// file when it is missing, not JSON, has no numeric resolution, or one
// outside [1 mm, 100 m] (OctoMap's 16-bit keys span 65,536 cells). `of`
// says what needs it ("a cells file", "a ground-truth map").
double read_resolution_side_file(const std::string& side_path, const std::string& of);

}  // namespace roctomap::mapping
