#include "train/metrics_csv.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "core/atomic_file.hpp"

namespace roctomap {

void MetricsCsv::add(const std::vector<double>& row) {
  if (row.size() != columns_.size())
    throw std::invalid_argument("MetricsCsv: row of " + std::to_string(row.size()) + " values for " +
                                std::to_string(columns_.size()) + " columns");
  rows_.push_back(row);
}

void MetricsCsv::write(const std::string& path) const {
  const std::string tmp = core::temp_path_for(path);
  {
    std::ofstream f(tmp);
    if (!f) throw std::runtime_error(path + ": cannot write");
    for (size_t i = 0; i < columns_.size(); ++i) f << (i ? "," : "") << columns_[i];
    f << '\n';
    char buf[32];
    for (const auto& r : rows_) {
      for (size_t i = 0; i < r.size(); ++i) {
        std::snprintf(buf, sizeof buf, "%.6g", r[i]);
        f << (i ? "," : "") << buf;
      }
      f << '\n';
    }
    if (!f) throw std::runtime_error(path + ": write failed");
  }
  core::commit_atomic(tmp, path);
}

}  // namespace roctomap
