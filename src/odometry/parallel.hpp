#pragma once
// When the odometry's loops over points run in parallel. A scan's
// registration source is a few thousand points (1,000-2,600 after the
// 1.5-voxel downsampling): a nearest-neighbour pass over it takes well under
// a millisecond, less than waking and joining a thread team costs on a busy
// machine (on two loaded cores the odometry spent 90 % of its time in the
// OpenMP runtime, 11x the CPU of one thread). Loops this short run on the
// calling thread; longer ones (dense maps, the KITTI scans' fits) in parallel.
#include <cstdint>

namespace roctomap::odometry {

inline constexpr int64_t kParallelMinPoints = 16384;

}  // namespace roctomap::odometry
