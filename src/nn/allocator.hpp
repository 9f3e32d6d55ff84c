#pragma once
// Caching allocator for tensor storage.
//
// First touch of fresh memory is expensive (page faults), and training loops
// allocate the same sizes every step. Freed blocks are kept in a free list keyed
// by size and handed out again, so the steady state of a training or inference
// loop touches no fresh pages. Blocks are 64-byte aligned.
#include <cstddef>

namespace roctomap::nn {

void* pool_alloc(std::size_t bytes, std::size_t* granted);
void pool_free(void* ptr, std::size_t granted);

struct PoolStats {
  std::size_t live_bytes = 0;    // handed out and not yet freed
  std::size_t cached_bytes = 0;  // in the free list
  std::size_t peak_bytes = 0;    // peak of live + cached
  std::size_t fresh_allocs = 0;  // blocks obtained from the system
  std::size_t reused_allocs = 0; // blocks served from the free list
};
PoolStats pool_stats();
// Returns every cached block to the system.
void pool_release_cached();

}  // namespace roctomap::nn
