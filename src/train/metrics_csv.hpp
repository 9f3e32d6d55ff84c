#pragma once
// A table of per-epoch numbers written as CSV (atomically).
#include <string>
#include <vector>

namespace roctomap {

// A header line of `columns`, then one line per row (%.6g). Throws
// std::invalid_argument when a row's length differs from the columns'.
void write_metrics_csv(const std::string& path, const std::vector<std::string>& columns,
                       const std::vector<std::vector<double>>& rows);

}  // namespace roctomap
