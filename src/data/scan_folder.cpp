#include "data/scan_folder.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "data/point_cloud_io.hpp"
#include "data/velodyne_bin.hpp"

namespace roctomap::data {
namespace fs = std::filesystem;
namespace {

std::string lower_extension(const fs::path& p) {
  std::string e = p.extension().string();
  for (char& ch : e) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return e;
}

// a < b with runs of digits compared by value ("scan_9" < "scan_10").
bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      std::string_view da(a.data() + i, ie - i), db(b.data() + j, je - j);
      while (da.size() > 1 && da[0] == '0') da.remove_prefix(1);
      while (db.size() > 1 && db[0] == '0') db.remove_prefix(1);
      if (da.size() != db.size()) return da.size() < db.size();
      if (da != db) return da < db;
      i = ie, j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i, ++j;
    }
  }
  return a.size() - i < b.size() - j || (a.size() - i == b.size() - j && a < b);
}

}  // namespace

std::vector<std::string> list_scan_files(const std::string& dir) {
  if (!fs::is_directory(dir)) throw DataError(dir, "scan folder does not exist");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string ext = lower_extension(e.path());
    if (e.is_regular_file() && (ext == ".pcd" || ext == ".ply" || ext == ".bin")) names.push_back(e.path().filename().string());
  }
  if (names.empty()) throw DataError(dir, "no scan files (*.pcd, *.ply, *.bin)");
  std::sort(names.begin(), names.end(), natural_less);
  for (std::string& n : names) n = (fs::path(dir) / n).string();
  return names;
}

Scan read_scan_file(const std::string& path) {
  if (lower_extension(path) == ".bin") return read_velodyne_bin(path);
  PointCloudReadOptions o;
  o.drop_nan_points = true;
  return read_point_cloud(path, o);
}

}  // namespace roctomap::data
