// KITTI text files: calibration (object and raw), label_2, and the
// SemanticKITTI poses.txt / times.txt, all from the same input.
#include "data/kitti_calib.hpp"
#include "data/kitti_object.hpp"
#include "data/semantickitti.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace roctomap;
  const std::string& path = fuzz::write_input(data, size, ".txt");
  fuzz::expect_refusal_only<>([&] { (void)data::read_kitti_calib(path, true); });
  fuzz::expect_refusal_only<>([&] { (void)data::read_kitti_calib(path, false); });
  fuzz::expect_refusal_only<>([&] { (void)data::read_kitti_object_calib(path); });
  fuzz::expect_refusal_only<>([&] { (void)data::read_kitti_labels(path); });
  fuzz::expect_refusal_only<>([&] { (void)data::read_poses(path); });
  fuzz::expect_refusal_only<>([&] { (void)data::read_times(path); });
  return 0;
}
