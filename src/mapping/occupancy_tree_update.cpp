// Step 3 of the fast insertion (occupancy_insert.cpp): the scan's blocks
// into the tree. A block is a depth-12 subtree of the octree. The block
// nodes and their ancestors are made serially, as updateNode would make
// them; then the blocks are updated in parallel, one depth-first walk per
// block doing what updateNode does per cell (4 levels, not 16, and each node
// pruned or re-maxed once, not once per cell), each thread counting nodes
// into its own Updater; then the ancestors are pruned or given their
// children's maximum, bottom up.
#include <omp.h>

#include <array>
#include <cstdint>
#include <memory>

#include "mapping/occupancy_detail.hpp"
#include "mapping/occupancy_workspace.hpp"

namespace roctomap::mapping::detail {
namespace {

using octomap::OcTreeKey;
using octomap::OcTreeNode;

// Protected members of an OcTree, through pointers to members formed in a
// derived class (the map's tree is a plain OcTree, as read() must allow).
struct TreeAccess : octomap::OcTree {
  static OcTreeNode*& root_of(octomap::OcTree& t) { return t.*(&TreeAccess::root); }
  static size_t& size_of(octomap::OcTree& t) { return t.*(&TreeAccess::tree_size); }
  static bool& size_changed_of(octomap::OcTree& t) { return t.*(&TreeAccess::size_changed); }
};

}  // namespace

// 3a. The block nodes and their ancestors, serially and as updateNode would
// make them (depth first, so each ancestor is listed once, in w.ancestors).
// A block whose every update stops at updateNode's early abort in a pruned
// node is skipped.
void make_block_nodes(octomap::OcTree& tree, Workspace& w) {
  const uint64_t* grid = w.grid.data();
  const float hit = tree.getProbHitLog(), miss = tree.getProbMissLog();
  const float cmin = tree.getClampingThresMinLog(), cmax = tree.getClampingThresMaxLog();
  for (auto& a : w.ancestors) a.clear();
  std::array<OcTreeNode*, kBlockDepth> last{};
  OcTreeNode*& root = TreeAccess::root_of(tree);
  bool root_just_created = false;
  if (!w.touched.empty() && !root) {
    root = new OcTreeNode();
    ++TreeAccess::size_of(tree);
    TreeAccess::size_changed_of(tree) = true;
    root_just_created = true;
  }
  for (auto& t : w.touched) {
    const OcTreeKey base = block_base(t.id);
    const uint64_t* fw = grid + size_t(t.index) * kBlockWords;
    bool any_free = false, any_occ = false;
    for (int i = 0; i < kWords; ++i) {
      any_free |= fw[i] != 0;
      any_occ |= fw[kWords + i] != 0;
    }
    OcTreeNode* node = root;
    bool just = root_just_created;
    root_just_created = false;
    for (int d = 0; d < kBlockDepth && !t.skip; ++d) {
      const unsigned pos = octomap::computeChildIdx(base, kTreeDepth - 1 - d);
      bool child_just = false;
      if (!tree.nodeChildExists(node, pos)) {
        if (!tree.nodeHasChildren(node) && !just) {  // a pruned node
          const float v = node->getLogOdds();
          if (!(any_free && !no_change(v, miss, cmin, cmax)) &&
              !(any_occ && !no_change(v, hit, cmin, cmax))) {
            t.skip = true;
            break;
          }
          tree.expandNode(node);
        } else {
          tree.createNodeChild(node, pos);
          child_just = true;
        }
      }
      if (last[d] != node) w.ancestors[d].push_back(last[d] = node);
      node = tree.getNodeChild(node, pos);
      just = child_just;
    }
    t.node = node;
    t.just_created = just;
  }
}

// 3b. The blocks, in parallel: each a disjoint subtree, each thread with its
// own Updater counting the nodes it adds and removes.
void update_blocks(octomap::OcTree& tree, const OccupancyConfig& config, int threads, Workspace& w) {
  const uint64_t* grid = w.grid.data();
  const auto& touched = w.touched;
  while (int(w.updaters.size()) < threads) w.updaters.push_back(std::make_unique<Updater>(config));
  size_t size_change = 0;
#pragma omp parallel num_threads(threads) reduction(+ : size_change)
  {
    Updater& up = *w.updaters[omp_get_thread_num()];
#pragma omp for schedule(dynamic, 4)
    for (size_t i = 0; i < touched.size(); ++i) {
      const auto& t = touched[i];
      if (t.skip) continue;
      const uint64_t* fw = grid + size_t(t.index) * kBlockWords;
      up.apply(t.node, kBlockDepth, t.just_created, 0, fw, fw + kWords);
    }
    size_change += up.take_size_change();
  }
  TreeAccess::size_of(tree) += size_change;
  if (!touched.empty()) TreeAccess::size_changed_of(tree) = true;
}

// 3c. The ancestors, bottom up: pruned if their children are equal leaves,
// else given their children's maximum (updateNodeRecurs on the way back).
void prune_ancestors(octomap::OcTree& tree, const Workspace& w) {
  for (int d = kBlockDepth - 1; d >= 0; --d)
    for (OcTreeNode* node : w.ancestors[d])
      if (tree.nodeHasChildren(node) && !tree.pruneNode(node)) node->updateOccupancyChildren();
}

}  // namespace roctomap::mapping::detail
