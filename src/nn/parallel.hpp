#pragma once
// Row-parallel helpers shared by the ops.
#include <omp.h>

#include <algorithm>
#include <cstdint>

namespace roctomap::nn {

// Elementwise loops run in parallel from this many elements on.
inline constexpr int64_t kParallelElems = 1 << 15;

inline int num_threads() { return omp_in_parallel() ? 1 : omp_get_max_threads(); }

// Calls f(begin, end) on blocks of about `block` rows, in parallel when there is
// more than one block. Blocks are fixed by the row count alone, so results do
// not depend on the thread count.
template <class F>
void for_row_blocks(int64_t rows, int64_t block, F&& f) {
  if (rows <= 0) return;
  const int64_t nblocks = (rows + block - 1) / block;
  if (nblocks == 1 || num_threads() == 1) {
    for (int64_t b = 0; b < nblocks; ++b) f(b * block, std::min(rows, (b + 1) * block));
    return;
  }
#pragma omp parallel for schedule(static)
  for (int64_t b = 0; b < nblocks; ++b) f(b * block, std::min(rows, (b + 1) * block));
}

}  // namespace roctomap::nn
