#pragma once
// Raw kernels of the segment pools, shared by the ops and by the chunked
// inference paths (which pool a scan's points block by block).
#include <cstdint>

namespace roctomap::nn {

// Running max over segments: for each row r with 0 <= seg[r] < S,
//   y[seg[r], c] = max(y[seg[r], c], x[r, c]),
// recording argmax[seg[r], c] = row_offset + r when argmax is not null. A strict
// comparison keeps the lowest row on ties. y must start at -infinity (argmax -1).
// Throws std::invalid_argument for a segment id >= S.
void segment_max_update(float* y, int32_t* argmax, const float* x, const int32_t* seg, int64_t N,
                        int64_t C, int64_t S, int64_t row_offset);

}  // namespace roctomap::nn
