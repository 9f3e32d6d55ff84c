#include "mapping/state_precision.hpp"

#include <stdexcept>

namespace roctomap::mapping {

StatePrecision parse_state_precision(const std::string& s) {
  if (s == "fp32") return StatePrecision::kF32;
  if (s == "fp16") return StatePrecision::kF16;
  if (s == "bf16") return StatePrecision::kBF16;
  throw std::invalid_argument("state precision '" + s + "': expected fp32, fp16 or bf16");
}

std::string state_precision_name(StatePrecision p) {
  switch (p) {
    case StatePrecision::kF32: return "fp32";
    case StatePrecision::kF16: return "fp16";
    case StatePrecision::kBF16: return "bf16";
  }
  return "fp32";
}

size_t state_value_bytes(StatePrecision p) { return p == StatePrecision::kF32 ? 4 : 2; }

}  // namespace roctomap::mapping
