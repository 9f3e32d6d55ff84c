#pragma once
// Private to OccupancyMap (occupancy*.cpp): the block layout that the
// insertion, the retention times and the file I/O share, what both insertion
// paths do per point, and the retention times.
//
// A block is a 16^3-cell cube of the tree, i.e. a depth-12 subtree. Its 4096
// cells are numbered in Morton order (x at bit 0, y at 1, z at 2: OctoMap's
// child index), so the bits of a block's 64 words are its cells in
// depth-first order.
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "mapping/occupancy.hpp"

namespace roctomap::mapping::detail {

constexpr int kTreeDepth = 16;
constexpr int kMaxVal = 32768;                        // OcTree's tree_max_val
constexpr int kBlockBits = 4;                         // a block is 16^3 cells
constexpr int kBlockDepth = kTreeDepth - kBlockBits;  // ... a depth-12 subtree
constexpr int kWords = 64;                            // 4096 cells / 64 bits
constexpr int kBlockWords = 2 * kWords;               // free bits, then occupied bits

inline uint32_t spread4(uint32_t v) { return (v & 1) | (v & 2) << 2 | (v & 4) << 4 | (v & 8) << 6; }
inline uint32_t compact4(uint32_t c) { return (c & 1) | (c >> 2 & 2) | (c >> 4 & 4) | (c >> 6 & 8); }
// A cell's index in its block.
inline uint32_t cell_index(const octomap::OcTreeKey& k) {
  return spread4(k[0] & 15) | spread4(k[1] & 15) << 1 | spread4(k[2] & 15) << 2;
}
// A block's id: the Morton code of its coordinates (key >> 4), so sorting ids
// sorts blocks depth first and shared ancestors come together.
inline uint64_t block_id(uint32_t bx, uint32_t by, uint32_t bz) {
  uint64_t m = 0;
  for (int b = 0; b < kTreeDepth - kBlockBits; ++b)
    m |= (uint64_t{bx} >> b & 1) << (3 * b) | (uint64_t{by} >> b & 1) << (3 * b + 1) |
         (uint64_t{bz} >> b & 1) << (3 * b + 2);
  return m;
}
inline uint64_t block_id(const octomap::OcTreeKey& k) {
  return block_id(k[0] >> kBlockBits, k[1] >> kBlockBits, k[2] >> kBlockBits);
}
// The key of a block's first cell.
inline octomap::OcTreeKey block_base(uint64_t id) {
  uint32_t c[3] = {0, 0, 0};
  for (int b = 0; b < kTreeDepth - kBlockBits; ++b)
    for (int i = 0; i < 3; ++i) c[i] |= uint32_t(id >> (3 * b + i) & 1) << b;
  return octomap::OcTreeKey(uint16_t(c[0] << kBlockBits), uint16_t(c[1] << kBlockBits),
                            uint16_t(c[2] << kBlockBits));
}
inline octomap::OcTreeKey cell_key(const octomap::OcTreeKey& base, uint32_t c) {
  return octomap::OcTreeKey(uint16_t(base[0] | compact4(c)), uint16_t(base[1] | compact4(c >> 1)),
                            uint16_t(base[2] | compact4(c >> 2)));
}

// The map's probabilities and clamping on a tree (the .ot stream holds the
// resolution and the nodes only).
inline void set_parameters(octomap::OcTree& t, const OccupancyConfig& c) {
  t.setProbHit(c.prob_hit);
  t.setProbMiss(c.prob_miss);
  t.setClampingThresMin(c.clamp_min);
  t.setClampingThresMax(c.clamp_max);
}

// One point under OccupancyOcTreeBase::computeUpdate's rule (no bounding
// box), with OctoMap's own vector arithmetic: within max_range the ray ends
// at the point, which is occupied; beyond, the ray is cut at max_range and
// marks nothing. kind: 0 no ray (non-finite), 1 ray only, 2 ray and occupied
// endpoint.
inline uint8_t classify(const octomap::OcTree& tree, const octomap::point3d& origin, double max_range, const float* q,
                        octomap::point3d& end, octomap::OcTreeKey& key, uint8_t& valid) {
  valid = 0;
  if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) return 0;
  const octomap::point3d p(q[0], q[1], q[2]);
  const bool key_ok = key_checked(tree, p, key);
  if (max_range < 0.0 || (p - origin).norm() <= max_range) {
    end = p;
    valid = key_ok;
    // A ray to a point outside the tree is none: computeRayKeys refuses it
    // (and its key computation is undefined for coordinates far outside).
    return key_ok ? 2 : 0;
  }
  const octomap::point3d direction = (p - origin).normalized();
  end = origin + direction * float(max_range);
  return 1;
}

// The result of one scan, cleared, with room for n points (in *out, or in
// local when the caller wants none).
inline ScanInsertion& start_insertion(ScanInsertion* out, ScanInsertion& local, size_t n) {
  ScanInsertion& ins = out ? *out : local;
  ins = ScanInsertion{};
  ins.point_key.assign(n, octomap::OcTreeKey(0, 0, 0));
  ins.point_valid.assign(n, 0);
  return ins;
}

// Last-occupied times, per block: which cells have one (has) and the times in
// the order of the cells (rank = set bits before the cell).
struct Retention {
  struct Block {
    std::array<uint64_t, kWords> has{};
    std::vector<double> times;
    const double* find(uint32_t c) const {
      const uint64_t bit = uint64_t{1} << (c & 63);
      if (!(has[c >> 6] & bit)) return nullptr;
      size_t r = std::popcount(has[c >> 6] & (bit - 1));
      for (uint32_t w = 0; w < (c >> 6); ++w) r += std::popcount(has[w]);
      return &times[r];
    }
    // Sets the cells of occ (a block's 64 words) to time t, merging from the back.
    void merge(const uint64_t* occ, double t) {
      size_t count = 0;
      for (int w = 0; w < kWords; ++w) count += std::popcount(has[w] | occ[w]);
      size_t i = times.size(), j = count;
      times.resize(count);
      for (int w = kWords - 1; w >= 0; --w) {
        const uint64_t h = has[w], o = occ[w];
        for (uint64_t m = h | o; m;) {
          const uint64_t bit = uint64_t{1} << (63 - std::countl_zero(m));
          m ^= bit;
          --j;
          if (o & bit) {
            times[j] = t;
            if (h & bit) --i;
          } else {
            times[j] = times[--i];
          }
        }
        has[w] = h | o;
      }
    }
  };
  std::unordered_map<uint64_t, Block> blocks;  // by block_id
  size_t cells = 0;

  const double* find(const octomap::OcTreeKey& k) const {
    auto it = blocks.find(block_id(k));
    return it == blocks.end() ? nullptr : it->second.find(cell_index(k));
  }
  void set(const octomap::OcTreeKey& k, double t) {
    std::array<uint64_t, kWords> occ{};
    const uint32_t c = cell_index(k);
    occ[c >> 6] = uint64_t{1} << (c & 63);
    merge(blocks[block_id(k)], occ.data(), t);
  }
  void merge(Block& b, const uint64_t* occ, double t) {
    const size_t before = b.times.size();
    b.merge(occ, t);
    cells += b.times.size() - before;
  }
};

}  // namespace roctomap::mapping::detail
