#include "data/class_map.hpp"

#include <yaml-cpp/yaml.h>

#include <string>

#include "data/types.hpp"
#include "core/classes.hpp"

namespace roctomap::data {
namespace {

// A class name ("car", "ignore", ...) or index (-1 .. kNumClasses - 1).
int32_t parse_class(const YAML::Node& node, const std::string& path, const std::string& where) {
  if (!node.IsScalar()) throw DataError(path, where + ": expected a class name or index");
  const std::string s = node.Scalar();
  if (s == "ignore") return kIgnoreLabel;
  const auto& names = class_names();
  for (size_t c = 0; c < names.size(); ++c)
    if (s == names[c]) return static_cast<int32_t>(c);
  int32_t index = 0;
  if (YAML::convert<int32_t>::decode(node, index) && index >= kIgnoreLabel && index < kNumClasses) return index;
  throw DataError(path, where + ": unknown class '" + s + "' (expected background, car, pedestrian, cyclist, ignore or -1.." +
                            std::to_string(kNumClasses - 1) + ")");
}

}  // namespace

ClassMap load_class_map(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw DataError(path, "cannot open class map");
  } catch (const YAML::Exception& e) {
    throw DataError(path, std::string("malformed YAML: ") + e.what());
  }
  if (!root.IsMap()) throw DataError(path, "expected a map with keys learning_map and default");
  const YAML::Node lm = root["learning_map"];
  if (!lm || !lm.IsMap()) throw DataError(path, "missing map 'learning_map' (semantic id: class)");
  const YAML::Node def = root["default"];
  if (!def) throw DataError(path, "missing key 'default' (the class of ids not in learning_map)");

  ClassMap cm;
  cm.default_class = parse_class(def, path, "default");
  for (const auto& kv : lm) {
    uint32_t id = 0;
    if (!kv.first.IsScalar() || !YAML::convert<uint32_t>::decode(kv.first, id) || id > 0xFFFF)
      throw DataError(path, "learning_map key '" + (kv.first.IsScalar() ? kv.first.Scalar() : std::string("?")) +
                                "' is not a semantic id (0..65535)");
    const std::string where = "learning_map[" + std::to_string(id) + "]";
    if (cm.map.count(id)) throw DataError(path, where + " is given twice");
    cm.map[id] = parse_class(kv.second, path, where);
  }
  return cm;
}

ClassMap default_semantickitti_class_map() {
  ClassMap cm;
  cm.default_class = kBackground;
  // Every id of semantic-kitti.yaml, so the table reads like the file.
  for (uint32_t id : {11u, 13u, 15u, 16u, 18u, 20u, 32u, 40u, 44u, 48u, 49u, 50u, 51u, 52u, 60u, 70u, 71u, 72u,
                      80u, 81u, 99u, 255u, 256u, 257u, 258u, 259u})
    cm.map[id] = kBackground;
  cm.map[0] = kIgnoreLabel;  // unlabeled
  cm.map[1] = kIgnoreLabel;  // outlier
  cm.map[10] = kCar;         // car
  cm.map[252] = kCar;        // moving-car
  cm.map[30] = kPedestrian;  // person
  cm.map[254] = kPedestrian; // moving-person
  cm.map[31] = kCyclist;     // bicyclist
  cm.map[253] = kCyclist;    // moving-bicyclist
  return cm;
}

int32_t map_label(const ClassMap& cm, uint32_t semantic_id) {
  const auto it = cm.map.find(semantic_id & 0xFFFFu);
  return it == cm.map.end() ? cm.default_class : it->second;
}

}  // namespace roctomap::data
