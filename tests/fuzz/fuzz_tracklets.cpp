// KITTI raw tracklet_labels.xml (data/tracklets.hpp) and the boxes of its frames.
#include "data/tracklets.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace roctomap;
  const std::string& path = fuzz::write_input(data, size, ".xml");
  fuzz::expect_refusal_only<>([&] {
    const std::vector<data::Tracklet> t = data::read_tracklets(path);
    for (int frame = 0; frame < 3; ++frame)
      for (const data::TrackletBox& b : data::boxes_at_frame(t, frame)) (void)b.contains(Eigen::Vector3d::Zero());
  });
  return 0;
}
