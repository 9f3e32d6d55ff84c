#include "mapping/side_file.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "data/types.hpp"

namespace roctomap::mapping {

double read_resolution_side_file(const std::string& side_path, const std::string& of) {
  std::ifstream f(side_path);
  if (!f) throw data::DataError(side_path, "missing: " + of + " needs its side file with the resolution");
  nlohmann::json side;
  try {
    side = nlohmann::json::parse(f);
  } catch (const std::exception& e) {
    throw data::DataError(side_path, std::string("not valid JSON: ") + e.what());
  }
  if (!side.is_object() || !side.contains("resolution") || !side["resolution"].is_number())
    throw data::DataError(side_path, "no numeric 'resolution'");
  const double res = side["resolution"];
  if (!(res >= 0.001 && res <= 100.0))
    throw data::DataError(side_path, "resolution " + std::to_string(res) + " m is not between 1 mm and 100 m");
  return res;
}

}  // namespace roctomap::mapping
