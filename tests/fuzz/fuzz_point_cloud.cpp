// PCD and PLY clouds (data/point_cloud_parse.hpp): the first byte picks the format.
#include "data/point_cloud_io.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace roctomap;
  if (size == 0) return 0;
  const bool ply = data[0] & 1;
  static const std::string pcd_path = fuzz::temp_file(".pcd");
  const std::string& path = ply ? fuzz::write_input(data + 1, size - 1, ".ply") : [&]() -> const std::string& {
    std::FILE* f = std::fopen(pcd_path.c_str(), "wb");
    if (f == nullptr) std::abort();
    if (size > 1) std::fwrite(data + 1, 1, size - 1, f);
    std::fclose(f);
    return pcd_path;
  }();
  data::PointCloudReadOptions options;
  options.drop_nan_points = data[0] & 2;
  fuzz::expect_refusal_only<>([&] { (void)data::read_point_cloud(path, options); });
  return 0;
}
