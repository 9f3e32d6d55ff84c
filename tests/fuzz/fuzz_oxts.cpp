// One KITTI raw oxts record (data/oxts.hpp), its conversion to poses, and the
// world-frame file that stores the first record (data/world_frame.hpp).
#include "data/oxts.hpp"
#include "data/world_frame.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace roctomap;
  const std::string& path = fuzz::write_input(data, size, ".txt");
  fuzz::expect_refusal_only<>([&] {
    const data::OxtsRecord r = data::read_oxts_record(path);
    (void)data::oxts_to_velo_poses({r, r}, data::Pose::Identity());
  });
  fuzz::expect_refusal_only<>([&] { (void)data::read_world_frame(path); });
  return 0;
}
