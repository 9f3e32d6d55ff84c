#pragma once
// The semantic classes of the paper, in the order of the networks' outputs.
#include <array>
#include <string>
#include <vector>

namespace roctomap {

enum Class : int { kBackground = 0, kCar = 1, kPedestrian = 2, kCyclist = 3 };
inline constexpr int kNumClasses = 4;
inline constexpr int kIgnoreLabel = -1;  // "do not care": skipped by losses and metrics

inline const std::vector<std::string>& class_names() {
  static const std::vector<std::string> names{"background", "car", "pedestrian", "cyclist"};
  return names;
}

}  // namespace roctomap
