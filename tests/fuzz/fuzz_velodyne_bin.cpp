// KITTI / SemanticKITTI .bin scans.
#include "data/velodyne_bin.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string& path = roctomap::fuzz::write_input(data, size, ".bin");
  roctomap::fuzz::expect_refusal_only<>([&] { (void)roctomap::data::read_velodyne_bin(path); });
  return 0;
}
