#pragma once
// How the cell store keeps the LSTM states (cell_store.hpp): fp32, or 16 bits
// per value (fp16 or bf16, core/half.hpp), widened to fp32 for the LSTM step
// and rounded to nearest even when stored back. docs/DESIGN.md, "16-bit cell
// states", has the measurements behind the default.
#include <cstddef>
#include <string>

namespace roctomap::mapping {

enum class StatePrecision { kF32, kF16, kBF16 };

// "fp32" | "fp16" | "bf16"; std::invalid_argument naming the text otherwise.
StatePrecision parse_state_precision(const std::string& s);
std::string state_precision_name(StatePrecision p);
size_t state_value_bytes(StatePrecision p);  // 4 or 2

}  // namespace roctomap::mapping
