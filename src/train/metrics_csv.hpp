#pragma once
// A table of per-epoch numbers written as CSV (atomically).
#include <string>
#include <vector>

namespace roctomap {

class MetricsCsv {
 public:
  explicit MetricsCsv(std::vector<std::string> columns) : columns_(std::move(columns)) {}
  void add(const std::vector<double>& row);
  void write(const std::string& path) const;
  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<std::vector<double>>& rows() const { return rows_; }

 private:
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
};

}  // namespace roctomap
