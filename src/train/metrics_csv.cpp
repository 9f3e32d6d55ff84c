#include "train/metrics_csv.hpp"

#include <cstdio>
#include <stdexcept>

#include "core/atomic_file.hpp"

namespace roctomap {

void write_metrics_csv(const std::string& path, const std::vector<std::string>& columns,
                       const std::vector<std::vector<double>>& rows) {
  std::string text;
  for (size_t i = 0; i < columns.size(); ++i) text += (i ? "," : "") + columns[i];
  text += '\n';
  char buf[32];
  for (const auto& r : rows) {
    if (r.size() != columns.size())
      throw std::invalid_argument("write_metrics_csv: row of " + std::to_string(r.size()) + " values for " +
                                  std::to_string(columns.size()) + " columns");
    for (size_t i = 0; i < r.size(); ++i) {
      std::snprintf(buf, sizeof buf, "%.6g", r[i]);
      text += (i ? "," : "");
      text += buf;
    }
    text += '\n';
  }
  core::write_text_atomic(path, text);
}

}  // namespace roctomap
