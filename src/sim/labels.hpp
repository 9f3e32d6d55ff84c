#pragma once
// SemanticKITTI semantic ids used by the simulator, their names, and the
// paper's four classes they fall into. A .label entry is
// semantic id | instance id << 16.
#include <cstdint>
#include <string>

#include "core/classes.hpp"

namespace roctomap::sim {

// SemanticKITTI ids (semantic-kitti.yaml).
namespace sk {
enum : uint16_t {
  kUnlabeled = 0,
  kCar = 10,
  kBicyclist = 31,
  kPerson = 30,
  kRoad = 40,
  kParking = 44,
  kSidewalk = 48,
  kBuilding = 50,
  kFence = 51,
  kVegetation = 70,
  kTrunk = 71,
  kTerrain = 72,
  kPole = 80,
  kTrafficSign = 81,
  kOtherObject = 99,
  kMovingCar = 252,
  kMovingBicyclist = 253,
  kMovingPerson = 254,
};
}  // namespace sk

inline uint32_t pack_label(uint16_t semantic, uint16_t instance) {
  return static_cast<uint32_t>(semantic) | static_cast<uint32_t>(instance) << 16;
}
inline uint16_t semantic_of(uint32_t label) { return static_cast<uint16_t>(label & 0xFFFFu); }
inline uint16_t instance_of(uint32_t label) { return static_cast<uint16_t>(label >> 16); }

// The paper's class of a semantic id; kIgnoreLabel for unlabeled.
inline int class_of(uint16_t semantic) {
  switch (semantic) {
    case sk::kUnlabeled: return kIgnoreLabel;
    case sk::kCar: case sk::kMovingCar: return roctomap::kCar;
    case sk::kPerson: case sk::kMovingPerson: return roctomap::kPedestrian;
    case sk::kBicyclist: case sk::kMovingBicyclist: return roctomap::kCyclist;
    default: return roctomap::kBackground;
  }
}

// SemanticKITTI's name of an id ("moving-car"), or "id-N" for others.
inline std::string semantic_name(uint16_t semantic) {
  switch (semantic) {
    case sk::kUnlabeled: return "unlabeled";
    case sk::kCar: return "car";
    case sk::kBicyclist: return "bicyclist";
    case sk::kPerson: return "person";
    case sk::kRoad: return "road";
    case sk::kParking: return "parking";
    case sk::kSidewalk: return "sidewalk";
    case sk::kBuilding: return "building";
    case sk::kFence: return "fence";
    case sk::kVegetation: return "vegetation";
    case sk::kTrunk: return "trunk";
    case sk::kTerrain: return "terrain";
    case sk::kPole: return "pole";
    case sk::kTrafficSign: return "traffic-sign";
    case sk::kOtherObject: return "other-object";
    case sk::kMovingCar: return "moving-car";
    case sk::kMovingBicyclist: return "moving-bicyclist";
    case sk::kMovingPerson: return "moving-person";
    default: return "id-" + std::to_string(semantic);
  }
}

}  // namespace roctomap::sim
