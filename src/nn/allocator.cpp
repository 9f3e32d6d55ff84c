#include "nn/allocator.hpp"

#include <cstdlib>
#include <map>
#include <mutex>
#include <new>

namespace roctomap::nn {
namespace {

constexpr std::size_t kAlign = 64;

// Size classes: small blocks in 64-byte steps, medium ones in 4 KiB pages,
// blocks from 1 MiB on in eighths of their power of two, so that batches of
// slightly different sizes (clusters of varying point counts) share blocks.
std::size_t round_size(std::size_t bytes) {
  if (bytes == 0) bytes = 1;
  std::size_t step = bytes < 4096 ? kAlign : 4096;
  if (bytes >= (std::size_t{1} << 20)) {
    std::size_t octave = std::size_t{1} << 20;
    while (octave * 2 <= bytes) octave *= 2;
    step = octave / 8;
  }
  return (bytes + step - 1) / step * step;
}

struct Pool {
  std::mutex mu;
  std::multimap<std::size_t, void*> free_blocks;
  PoolStats stats;
  ~Pool() {
    for (auto& [size, p] : free_blocks) std::free(p);
  }
};

Pool& pool() {
  static Pool* p = new Pool();  // never destroyed: tensors may outlive statics
  return *p;
}

}  // namespace

void* pool_alloc(std::size_t bytes, std::size_t* granted) {
  const std::size_t want = round_size(bytes);
  Pool& P = pool();
  {
    std::lock_guard<std::mutex> lock(P.mu);
    // Best fit among the cached blocks, accepting up to twice the size asked
    // for: a reused block costs no page faults, a fresh one costs one per page.
    auto it = P.free_blocks.lower_bound(want);
    if (it != P.free_blocks.end() && it->first <= 2 * want + 4096) {
      void* p = it->second;
      *granted = it->first;
      P.free_blocks.erase(it);
      P.stats.cached_bytes -= *granted;
      P.stats.live_bytes += *granted;
      ++P.stats.reused_allocs;
      return p;
    }
  }
  void* p = std::aligned_alloc(kAlign, want);
  if (p == nullptr) {
    // Give the cache back and try once more before failing.
    pool_release_cached();
    p = std::aligned_alloc(kAlign, want);
    if (p == nullptr) throw std::bad_alloc();
  }
  *granted = want;
  std::lock_guard<std::mutex> lock(P.mu);
  P.stats.live_bytes += want;
  ++P.stats.fresh_allocs;
  const std::size_t total = P.stats.live_bytes + P.stats.cached_bytes;
  if (total > P.stats.peak_bytes) P.stats.peak_bytes = total;
  return p;
}

void pool_free(void* ptr, std::size_t granted) {
  if (ptr == nullptr) return;
  Pool& P = pool();
  std::lock_guard<std::mutex> lock(P.mu);
  P.free_blocks.emplace(granted, ptr);
  P.stats.live_bytes -= granted;
  P.stats.cached_bytes += granted;
}

PoolStats pool_stats() {
  Pool& P = pool();
  std::lock_guard<std::mutex> lock(P.mu);
  return P.stats;
}

void pool_release_cached() {
  Pool& P = pool();
  std::lock_guard<std::mutex> lock(P.mu);
  for (auto& [size, p] : P.free_blocks) std::free(p);
  P.free_blocks.clear();
  P.stats.cached_bytes = 0;
}

}  // namespace roctomap::nn
