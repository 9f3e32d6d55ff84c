#pragma once
// Private to OccupancyMap: what the fast insertion (occupancy_insert.cpp)
// reuses between scans: the scan's bit grid and block list, one Updater per
// thread; and the steps that update the tree from them.
#include <octomap/OcTree.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "mapping/occupancy_detail.hpp"

namespace roctomap::mapping::detail {

// updateNode's early abort: no change once a node is at the clamp in the
// update's direction.
inline bool no_change(float value, float update, float clamp_min, float clamp_max) {
  return (update >= 0 && value >= clamp_max) || (update <= 0 && value <= clamp_min);
}

// Any bit of words w in cells [c0, c0 + len), len a power of 8.
inline bool any_bit(const uint64_t* w, uint32_t c0, uint32_t len) {
  if (len >= 64) {
    uint64_t a = 0;
    for (uint32_t i = c0 >> 6; i < (c0 + len) >> 6; ++i) a |= w[i];
    return a != 0;
  }
  return (w[c0 >> 6] >> (c0 & 63) & ((uint64_t{1} << len) - 1)) != 0;
}

// Applies a block's updates to nodes of the map's tree, one depth-first walk
// per block (the block's cells are in depth-first order in its words). It
// does what updateNode (non-lazy) per cell does, once per node instead of
// once per cell and level: create a missing child, expand a pruned node
// unless every update below it stops at updateNode's early abort, update
// the leaf (updateNodeLogOdds), then prune the nodes on the way back or give
// them their children's maximum. The order of the updates within a scan
// does not change the result (distinct cells; expansion copies a pruned
// node's value), so this equals updateNode cell by cell.
//
// It is an OcTree of its own only for the bookkeeping: the nodes that
// createNodeChild / expandNode / pruneNode add and remove are counted in this
// object's tree_size, so threads never write the map's counter. Its clamping
// is the map's; its root stays null.
class Updater : public octomap::OcTree {
 public:
  explicit Updater(const OccupancyConfig& c) : OcTree(c.resolution) { set_parameters(*this, c); }

  // fw, ow: the block's free and occupied words. Returns whether anything
  // under `node` (depth `depth`, cells [c0, c0 + 8^(16 - depth))) changed.
  bool apply(octomap::OcTreeNode* node, int depth, bool just_created, uint32_t c0, const uint64_t* fw, const uint64_t* ow) {
    const float hit = prob_hit_log, miss = prob_miss_log;
    const uint32_t len = 1u << (3 * (kTreeDepth - 1 - depth));  // cells per child
    bool changed = false;
    for (unsigned pos = 0; pos < 8; ++pos) {
      const uint32_t cc = c0 + pos * len;
      const bool f = any_bit(fw, cc, len), o = any_bit(ow, cc, len);
      if (!f && !o) continue;
      bool child_just = false;
      if (!nodeChildExists(node, pos)) {
        if (!nodeHasChildren(node) && !just_created) {  // a pruned node stands for these cells
          const float v = node->getLogOdds();
          if (!(f && !no_change(v, miss, clamping_thres_min, clamping_thres_max)) &&
              !(o && !no_change(v, hit, clamping_thres_min, clamping_thres_max)))
            continue;
          expandNode(node);
        } else {
          createNodeChild(node, pos);
          child_just = true;
        }
      }
      octomap::OcTreeNode* child = getNodeChild(node, pos);
      if (depth + 1 == kTreeDepth) {
        const float u = o ? hit : miss;  // one cell: occupied or free
        if (!child_just && no_change(child->getLogOdds(), u, clamping_thres_min, clamping_thres_max)) continue;
        updateNodeLogOdds(child, u);
        changed = true;
      } else {
        changed |= apply(child, depth + 1, child_just, cc, fw, ow);
      }
    }
    if (changed && !pruneNode(node)) node->updateOccupancyChildren();
    return changed;
  }
  size_t take_size_change() {  // modulo 2^64, like the counter itself
    const size_t d = tree_size;
    tree_size = 0;
    return d;
  }
};

// Reused between scans: the grid of the current scan and the updaters.
struct Workspace {
  std::vector<octomap::point3d> ends;  // [n] where each ray ends
  std::vector<uint8_t> kind;           // [n] classify()
  std::vector<uint64_t> grid;          // [blocks, 128] free words, then occupied words (may be longer)
  size_t blocks = 0;                   // the current scan's blocks at the grid's front
  bool grid_zero = true;               // every word is 0: the last scan cleared the blocks it marked
  std::array<int, 3> b0{}, nb{};       // first block and blocks per axis
  std::vector<std::unique_ptr<Updater>> updaters;  // one per thread
  struct Touched {
    uint64_t id;        // block_id
    uint32_t index;     // in the grid
    bool skip = false;  // every update of the block stops at updateNode's early abort
    bool just_created = false;
    octomap::OcTreeNode* node = nullptr;
  };
  std::vector<Touched> touched;                     // the blocks with updates, by id
  std::vector<std::vector<Touched>> touched_by;     // [threads] ... as each thread finds them
  std::array<std::vector<octomap::OcTreeNode*>, kBlockDepth> ancestors;  // [depth] the blocks' ancestors
  std::vector<Retention::Block*> retention_blocks;  // [touched] the blocks with occupied cells
};

// 3. The fast insertion's tree update (occupancy_tree_update.cpp), after
// w.touched lists the blocks with updates, by id:
// 3a. The block nodes and their ancestors (in w.ancestors), serially.
void make_block_nodes(octomap::OcTree& tree, Workspace& w);
// 3b. The blocks, in parallel, one Updater per thread.
void update_blocks(octomap::OcTree& tree, const OccupancyConfig& config, int threads, Workspace& w);
// 3c. The ancestors, bottom up.
void prune_ancestors(octomap::OcTree& tree, const Workspace& w);

}  // namespace roctomap::mapping::detail
