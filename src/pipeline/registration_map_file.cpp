#include "pipeline/registration_map_file.hpp"

#include <hdf5.h>

#include "core/hdf5_io.hpp"
#include "data/types.hpp"

namespace roctomap::pipeline {
namespace {
constexpr const char* kGroup = "/registration_map";
}

void write_registration_map(const std::string& path, const odometry::RegistrationMap& map) {
  const core::QuietHdf5 quiet;
  core::Hdf5File f{path, core::Handle(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose)};
  if (!f.id.ok()) throw std::runtime_error(path + ": cannot open the map file to add its registration map");
  if (core::link_exists(f, kGroup)) f.check(H5Ldelete(f.get(), kGroup, H5P_DEFAULT), "remove the old registration map");
  core::create_group(f, kGroup);
  core::write_attr_i64(f, kGroup, "format_version", kRegistrationMapFormatVersion);
  core::write_attr_f64(f, kGroup, "voxel_size", map.voxel_size());
  core::write_attr_i64(f, kGroup, "max_points_per_voxel", map.max_points_per_voxel());
  std::vector<std::string> names;
  std::vector<int64_t> ends;
  std::vector<double> starts;
  for (const odometry::RegistrationDay& d : map.days()) {
    names.push_back(d.name);
    ends.push_back(static_cast<int64_t>(d.end));
    const Eigen::Matrix4d m = d.start.matrix().transpose();  // row-major
    starts.insert(starts.end(), m.data(), m.data() + 16);
  }
  core::write_attr_strings(f, kGroup, "day_names", names);
  core::write_attr_i64(f, kGroup, "num_points", static_cast<int64_t>(map.points().size()));
  const std::vector<Eigen::Vector3d>& pts = map.points();
  std::vector<double> flat(3 * pts.size());
  for (size_t i = 0; i < pts.size(); ++i)
    for (int k = 0; k < 3; ++k) flat[3 * i + static_cast<size_t>(k)] = pts[i][k];
  core::write_dataset(f, std::string(kGroup) + "/points", {pts.size(), 3}, flat.data());
  core::write_dataset(f, std::string(kGroup) + "/day_end", {ends.size()}, ends.data());
  core::write_dataset(f, std::string(kGroup) + "/day_start", {names.size(), 4, 4}, starts.data());
  f.check(f.id.close(), "close");
}

std::optional<odometry::RegistrationMap> read_registration_map(const std::string& path) {
  return core::rethrow_as<data::DataError>([&]() -> std::optional<odometry::RegistrationMap> {
    const core::QuietHdf5 quiet;
    const core::Hdf5File f = core::open_file(path);
    if (!core::link_exists(f, kGroup)) return std::nullopt;
    const int64_t version = core::read_attr_int(f, kGroup, "format_version");
    if (version != kRegistrationMapFormatVersion)
      f.fail("registration map format version " + std::to_string(version) + ", this build reads version " +
             std::to_string(kRegistrationMapFormatVersion));
    const double voxel = core::read_attr_f64(f, kGroup, "voxel_size");
    const int64_t per_voxel = core::read_attr_int(f, kGroup, "max_points_per_voxel");
    if (!(voxel > 0 && std::isfinite(voxel)) || per_voxel < 1) f.fail("registration map: bad voxel size or points per voxel");
    const std::vector<std::string> names = core::read_attr_strings(f, kGroup, "day_names");
    const int64_t count = core::read_attr_int(f, kGroup, "num_points");
    if (count < 0) f.fail("registration map: negative num_points");
    const auto n = static_cast<hsize_t>(count);
    std::vector<double> flat(3 * n), starts(16 * names.size());
    std::vector<int64_t> ends(names.size());
    core::read_dataset(f, std::string(kGroup) + "/points", {n, 3}, flat.data());
    core::read_dataset(f, std::string(kGroup) + "/day_end", {names.size()}, ends.data());
    core::read_dataset(f, std::string(kGroup) + "/day_start", {names.size(), 4, 4}, starts.data());
    odometry::RegistrationMap map(voxel, static_cast<int>(per_voxel));
    std::vector<Eigen::Vector3d> pts(n);
    for (size_t i = 0; i < n; ++i) pts[i] = {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]};
    int64_t begin = 0;
    for (size_t d = 0; d < names.size(); ++d) {
      if (ends[d] < begin || ends[d] > static_cast<int64_t>(n))
        f.fail("registration map: day_end is not a non-decreasing list of point counts up to " + std::to_string(n));
      Eigen::Matrix4d m = Eigen::Map<const Eigen::Matrix4d>(&starts[16 * d]).transpose();
      data::Pose start;
      start.matrix() = m;
      if (!m.allFinite()) f.fail("registration map: day_start of day " + names[d] + " is not finite");
      map.begin_day(names[d], start);
      map.add_world_points(std::span(pts).subspan(static_cast<size_t>(begin), static_cast<size_t>(ends[d] - begin)));
      begin = ends[d];
    }
    return map;
  });
}

}  // namespace roctomap::pipeline
