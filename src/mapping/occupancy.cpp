// Occupancy of the Recurrent-OctoMap (Sec. III-C): OctoMap's log-odds update
// with ray casting. With retention 0 the tree is bit for bit the one
// OcTree::insertPointCloud(cloud, origin, max_range, false, false) gives; the
// work is organised differently (docs/DESIGN.md, "Occupancy"):
//   1. Rays: OctoMap's own DDA (computeRayKeys, one KeyRay per thread) runs
//      in parallel and marks cells in a dense bit grid of 16^3-cell blocks
//      instead of two unordered_sets; the grid removes the duplicates.
//   2. Occupied wins over free within a scan (insertPointCloud's rule);
//      retention clears the free bit of cells occupied less than retention_s
//      ago.
//   3. Updates: a block is a depth-12 subtree of the octree. The block nodes
//      and their ancestors are made serially, as updateNode would make them;
//      then the blocks are updated in parallel, one depth-first walk per
//      block doing what updateNode does per cell (4 levels, not 16, and each
//      node pruned or re-maxed once, not once per cell), each thread counting
//      nodes into its own Updater; then the ancestors are pruned or given
//      their children's maximum, bottom up.
#include "mapping/occupancy.hpp"
#include "core/timing.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <limits>
#include <cstring>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <string>

namespace roctomap::mapping {
namespace {

using octomap::OcTreeKey;
using octomap::OcTreeNode;
using octomap::point3d;

constexpr int kTreeDepth = 16;
constexpr int kMaxVal = 32768;                      // OcTree's tree_max_val
constexpr int kBlockBits = 4;                       // a block is 16^3 cells
constexpr int kBlockDepth = kTreeDepth - kBlockBits;  // ... a depth-12 subtree
constexpr int kWords = 64;                          // 4096 cells / 64 bits
constexpr int kBlockWords = 2 * kWords;             // free bits, then occupied bits

using core::ms_since;

// Morton order inside a block: x at bit 0, y at 1, z at 2 (OctoMap's child
// index), so the bits of a block's words are its cells in depth-first order.
inline uint32_t spread4(uint32_t v) { return (v & 1) | (v & 2) << 2 | (v & 4) << 4 | (v & 8) << 6; }
inline uint32_t compact4(uint32_t c) { return (c & 1) | (c >> 2 & 2) | (c >> 4 & 4) | (c >> 6 & 8); }
inline uint32_t cell_index(const OcTreeKey& k) {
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
inline uint64_t block_id(const OcTreeKey& k) { return block_id(k[0] >> kBlockBits, k[1] >> kBlockBits, k[2] >> kBlockBits); }
inline OcTreeKey block_base(uint64_t id) {
  uint32_t c[3] = {0, 0, 0};
  for (int b = 0; b < kTreeDepth - kBlockBits; ++b)
    for (int i = 0; i < 3; ++i) c[i] |= uint32_t(id >> (3 * b + i) & 1) << b;
  return OcTreeKey(uint16_t(c[0] << kBlockBits), uint16_t(c[1] << kBlockBits), uint16_t(c[2] << kBlockBits));
}
inline OcTreeKey cell_key(const OcTreeKey& base, uint32_t c) {
  return OcTreeKey(uint16_t(base[0] | compact4(c)), uint16_t(base[1] | compact4(c >> 1)),
                   uint16_t(base[2] | compact4(c >> 2)));
}

// One point under OccupancyOcTreeBase::computeUpdate's rule (no bounding
// box), with OctoMap's own vector arithmetic: within max_range the ray ends
// at the point, which is occupied; beyond, the ray is cut at max_range and
// marks nothing. kind: 0 no ray (non-finite), 1 ray only, 2 ray and occupied
// endpoint.
inline uint8_t classify(const octomap::OcTree& tree, const point3d& origin, double max_range, const float* q,
                        point3d& end, OcTreeKey& key, uint8_t& valid) {
  valid = 0;
  if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) return 0;
  const point3d p(q[0], q[1], q[2]);
  const bool key_ok = key_checked(tree, p, key);
  if (max_range < 0.0 || (p - origin).norm() <= max_range) {
    end = p;
    valid = key_ok;
    // A ray to a point outside the tree is none: computeRayKeys refuses it
    // (and its key computation is undefined for coordinates far outside).
    return key_ok ? 2 : 0;
  }
  const point3d direction = (p - origin).normalized();
  end = origin + direction * float(max_range);
  return 1;
}

// updateNode's early abort: no change once a node is at the clamp in the
// update's direction.
inline bool no_change(float value, float update, float clamp_min, float clamp_max) {
  return (update >= 0 && value >= clamp_max) || (update <= 0 && value <= clamp_min);
}

// Protected members of an OcTree, through pointers to members formed in a
// derived class (the map's tree is a plain OcTree, as read() must allow).
struct TreeAccess : octomap::OcTree {
  static OcTreeNode*& root_of(octomap::OcTree& t) { return t.*(&TreeAccess::root); }
  static size_t& size_of(octomap::OcTree& t) { return t.*(&TreeAccess::tree_size); }
  static bool& size_changed_of(octomap::OcTree& t) { return t.*(&TreeAccess::size_changed); }
};

void set_parameters(octomap::OcTree& t, const OccupancyConfig& c) {
  t.setProbHit(c.prob_hit);
  t.setProbMiss(c.prob_miss);
  t.setClampingThresMin(c.clamp_min);
  t.setClampingThresMax(c.clamp_max);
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
  bool apply(OcTreeNode* node, int depth, bool just_created, uint32_t c0, const uint64_t* fw, const uint64_t* ow) {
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
      OcTreeNode* child = getNodeChild(node, pos);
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

}  // namespace

// Last-occupied times, per block: which cells have one (has) and the times in
// the order of the cells (rank = set bits before the cell).
struct OccupancyMap::Retention {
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

  const double* find(const OcTreeKey& k) const {
    auto it = blocks.find(block_id(k));
    return it == blocks.end() ? nullptr : it->second.find(cell_index(k));
  }
  void set(const OcTreeKey& k, double t) {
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

// Reused between scans: the grid of the current scan and the updaters.
struct OccupancyMap::Workspace {
  std::vector<point3d> ends;    // [n] where each ray ends
  std::vector<uint8_t> kind;    // [n] classify()
  std::vector<octomap::KeyRay> rays;  // one per thread
  std::vector<uint64_t> grid;   // [blocks, 128] free words, then occupied words
  std::array<int, 3> b0{}, nb{};  // first block and blocks per axis
  std::vector<std::unique_ptr<Updater>> updaters;
  struct Touched {
    uint64_t id;       // block_id
    uint32_t index;    // in the grid
    bool skip = false; // every update of the block stops at updateNode's early abort
    bool just_created = false;
    OcTreeNode* node = nullptr;
  };
  std::vector<Touched> touched;
};

OccupancyMap::OccupancyMap(const OccupancyConfig& config)
    : config_(config),
      tree_(std::make_unique<octomap::OcTree>(config.resolution)),
      retention_(std::make_unique<Retention>()),
      work_(std::make_unique<Workspace>()) {
  set_parameters(*tree_, config_);
}

OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

void OccupancyMap::insert(const float* points_world, size_t n, const Eigen::Vector3d& origin_d, double time,
                          ScanInsertion* out) {
  ScanInsertion local;
  ScanInsertion& ins = out ? *out : local;
  ins = ScanInsertion{};
  ins.point_key.assign(n, OcTreeKey(0, 0, 0));
  ins.point_valid.assign(n, 0);
  const auto t_start = std::chrono::steady_clock::now();

  Workspace& w = *work_;
  const point3d origin(float(origin_d.x()), float(origin_d.y()), float(origin_d.z()));
  OcTreeKey key_origin;
  if (!key_checked(*tree_, origin, key_origin)) return insert_general(points_world, n, origin_d, time, out);
  const int threads = omp_in_parallel() ? 1 : std::max(1, omp_get_max_threads());

  // Each point's ray end and the extent of all rays, in cells.
  w.ends.resize(n);
  w.kind.resize(n);
  int lo[3] = {key_origin[0], key_origin[1], key_origin[2]}, hi[3] = {lo[0], lo[1], lo[2]};
#pragma omp parallel for num_threads(threads) schedule(static) reduction(min : lo[:3]) reduction(max : hi[:3])
  for (size_t i = 0; i < n; ++i) {
    w.kind[i] = classify(*tree_, origin, config_.max_range, points_world + 3 * i, w.ends[i], ins.point_key[i],
                         ins.point_valid[i]);
    OcTreeKey k;
    if (w.kind[i] && key_checked(*tree_, w.ends[i], k))
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min<int>(lo[a], k[a]);
        hi[a] = std::max<int>(hi[a], k[a]);
      }
  }
  // The grid, two cells wider than the rays' end cells on every side (the DDA
  // may step past an end cell by rounding; a cell outside sends the scan to
  // the general path).
  size_t blocks = 1;
  for (int a = 0; a < 3; ++a) {
    w.b0[a] = std::max(0, lo[a] - 2) >> kBlockBits;
    w.nb[a] = (std::min(2 * kMaxVal - 1, hi[a] + 2) >> kBlockBits) - w.b0[a] + 1;
    blocks *= size_t(w.nb[a]);
  }
  if (blocks > config_.max_grid_blocks) return insert_general(points_world, n, origin_d, time, out);
  w.grid.assign(blocks * kBlockWords, 0);

  // 1. Rays: mark free cells (every ray) and occupied endpoints in the grid.
  std::atomic<bool> outside{false};
  uint64_t* grid = w.grid.data();
  const auto b0 = w.b0, nb = w.nb;
  const bool shared = threads > 1;
  auto mark = [&](const OcTreeKey& k, int occupied) {
    const unsigned bx = (k[0] >> kBlockBits) - b0[0], by = (k[1] >> kBlockBits) - b0[1],
                   bz = (k[2] >> kBlockBits) - b0[2];
    if (bx >= unsigned(nb[0]) || by >= unsigned(nb[1]) || bz >= unsigned(nb[2])) {
      outside.store(true, std::memory_order_relaxed);
      return;
    }
    const uint32_t c = cell_index(k);
    uint64_t& word = grid[((size_t(bz) * nb[1] + by) * nb[0] + bx) * kBlockWords + occupied * kWords + (c >> 6)];
    const uint64_t bit = uint64_t{1} << (c & 63);
    std::atomic_ref<uint64_t> a(word);
    if (a.load(std::memory_order_relaxed) & bit) return;  // most cells near the sensor: already marked
    if (shared)
      a.fetch_or(bit, std::memory_order_relaxed);
    else
      a.store(a.load(std::memory_order_relaxed) | bit, std::memory_order_relaxed);
  };
  while (w.rays.size() < size_t(threads)) w.rays.emplace_back();
#pragma omp parallel num_threads(threads)
  {
    octomap::KeyRay& ray = w.rays[omp_get_thread_num()];
#pragma omp for schedule(dynamic, 512)
    for (size_t i = 0; i < n; ++i) {
      if (!w.kind[i]) continue;
      // OctoMap's own DDA: its rounding (and g++'s FMA contractions in it)
      // decide which cell a ray through a corner visits.
      if (tree_->computeRayKeys(origin, w.ends[i], ray))
        for (const OcTreeKey& k : ray) mark(k, 0);
      if (w.kind[i] == 2) mark(ins.point_key[i], 1);
    }
  }
  if (outside.load()) return insert_general(points_world, n, origin_d, time, out);
  ins.raycast_ms = ms_since(t_start);
  const auto t_update = std::chrono::steady_clock::now();

  // 2. Occupied wins over free; retention keeps recently occupied cells from
  // being updated as free.
  const double retention = config_.retention_s;
  std::vector<std::vector<Workspace::Touched>> touched_by(threads);
  int64_t occupied_count = 0, free_count = 0, retained = 0;
#pragma omp parallel num_threads(threads) reduction(+ : occupied_count, free_count, retained)
  {
    auto& mine = touched_by[omp_get_thread_num()];
#pragma omp for schedule(static)
    for (size_t b = 0; b < blocks; ++b) {
      uint64_t* fw = grid + b * kBlockWords;
      const uint64_t* ow = fw + kWords;
      uint64_t any = 0;
      for (int i = 0; i < kBlockWords; ++i) any |= fw[i];
      if (!any) continue;
      const uint32_t bx = uint32_t(b % nb[0]) + b0[0], by = uint32_t(b / nb[0] % nb[1]) + b0[1],
                     bz = uint32_t(b / nb[0] / nb[1]) + b0[2];
      const uint64_t id = block_id(bx, by, bz);
      const Retention::Block* rb = nullptr;
      if (retention > 0) {
        auto it = retention_->blocks.find(id);
        if (it != retention_->blocks.end()) rb = &it->second;
      }
      size_t rank = 0;
      for (int i = 0; i < kWords; ++i) {
        fw[i] &= ~ow[i];
        if (rb) {
          for (uint64_t m = fw[i] & rb->has[i]; m; m &= m - 1) {
            const uint64_t bit = m & (~m + 1);
            const double t_occ = rb->times[rank + std::popcount(rb->has[i] & (bit - 1))];
            if (time < t_occ + retention) {
              fw[i] &= ~bit;
              ++retained;
            }
          }
          rank += std::popcount(rb->has[i]);
        }
        occupied_count += std::popcount(ow[i]);
        free_count += std::popcount(fw[i]);
      }
      mine.push_back({id, uint32_t(b)});
    }
  }
  ins.occupied_updates = occupied_count;
  ins.free_updates = free_count;
  ins.retained = retained;
  auto& touched = w.touched;
  touched.clear();
  for (auto& v : touched_by) touched.insert(touched.end(), v.begin(), v.end());
  std::sort(touched.begin(), touched.end(), [](const auto& a, const auto& b) { return a.id < b.id; });

  // 3a. The block nodes and their ancestors, serially and as updateNode
  // would make them (depth first, so each ancestor is listed once).
  octomap::OcTree& tree = *tree_;
  const float hit = tree.getProbHitLog(), miss = tree.getProbMissLog();
  const float cmin = tree.getClampingThresMinLog(), cmax = tree.getClampingThresMaxLog();
  std::array<std::vector<OcTreeNode*>, kBlockDepth> ancestors;
  std::array<OcTreeNode*, kBlockDepth> last{};
  OcTreeNode*& root = TreeAccess::root_of(tree);
  bool root_just_created = false;
  if (!touched.empty() && !root) {
    root = new OcTreeNode();
    ++TreeAccess::size_of(tree);
    TreeAccess::size_changed_of(tree) = true;
    root_just_created = true;
  }
  for (auto& t : touched) {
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
          if (!(any_free && !no_change(v, miss, cmin, cmax)) && !(any_occ && !no_change(v, hit, cmin, cmax))) {
            t.skip = true;
            break;
          }
          tree.expandNode(node);
        } else {
          tree.createNodeChild(node, pos);
          child_just = true;
        }
      }
      if (last[d] != node) ancestors[d].push_back(last[d] = node);
      node = tree.getNodeChild(node, pos);
      just = child_just;
    }
    t.node = node;
    t.just_created = just;
  }

  // 3b. The blocks, in parallel: each a disjoint subtree, each thread with
  // its own node counter.
  while (int(w.updaters.size()) < threads) w.updaters.push_back(std::make_unique<Updater>(config_));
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

  // 3c. The ancestors, bottom up: pruned if their children are equal leaves,
  // else given their children's maximum (updateNodeRecurs on the way back).
  for (int d = kBlockDepth - 1; d >= 0; --d)
    for (OcTreeNode* node : ancestors[d])
      if (tree.nodeHasChildren(node) && !tree.pruneNode(node)) node->updateOccupancyChildren();

  // 4. The time of this scan for every cell updated as occupied.
  std::vector<Retention::Block*> rblocks(touched.size(), nullptr);
  for (size_t i = 0; i < touched.size(); ++i) {
    const uint64_t* ow = grid + size_t(touched[i].index) * kBlockWords + kWords;
    if (std::any_of(ow, ow + kWords, [](uint64_t x) { return x != 0; })) rblocks[i] = &retention_->blocks[touched[i].id];
  }
  size_t added = 0;
#pragma omp parallel for num_threads(threads) schedule(dynamic, 8) reduction(+ : added)
  for (size_t i = 0; i < touched.size(); ++i) {
    if (!rblocks[i]) continue;
    const size_t before = rblocks[i]->times.size();
    rblocks[i]->merge(grid + size_t(touched[i].index) * kBlockWords + kWords, time);
    added += rblocks[i]->times.size() - before;
  }
  retention_->cells += added;
  ins.update_ms = ms_since(t_update);
}

// The same result without the grid (a scan too large for it, or an origin
// outside the tree): computeUpdate's key sets, then updateNode per key.
void OccupancyMap::insert_general(const float* points_world, size_t n, const Eigen::Vector3d& origin_d, double time,
                                  ScanInsertion* out) {
  ScanInsertion local;
  ScanInsertion& ins = out ? *out : local;
  ins = ScanInsertion{};
  ins.point_key.assign(n, OcTreeKey(0, 0, 0));
  ins.point_valid.assign(n, 0);
  auto t0 = std::chrono::steady_clock::now();
  const point3d origin(float(origin_d.x()), float(origin_d.y()), float(origin_d.z()));
  octomap::KeySet free_cells, occupied_cells;
  octomap::KeyRay ray;
  OcTreeKey origin_key;
  const bool rays = key_checked(*tree_, origin, origin_key);  // else computeRayKeys refuses every ray
  for (size_t i = 0; i < n; ++i) {
    point3d end;
    const uint8_t kind = classify(*tree_, origin, config_.max_range, points_world + 3 * i, end, ins.point_key[i],
                                  ins.point_valid[i]);
    if (kind && rays && tree_->computeRayKeys(origin, end, ray)) free_cells.insert(ray.begin(), ray.end());
    if (kind == 2) occupied_cells.insert(ins.point_key[i]);
  }
  ins.raycast_ms = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  for (const auto& k : free_cells) {
    if (occupied_cells.count(k)) continue;
    if (config_.retention_s > 0) {
      const double* t_occ = retention_->find(k);
      if (t_occ && time < *t_occ + config_.retention_s) {
        ++ins.retained;
        continue;
      }
    }
    tree_->updateNode(k, false, false);
    ++ins.free_updates;
  }
  for (const auto& k : occupied_cells) {
    tree_->updateNode(k, true, false);
    retention_->set(k, time);
    ++ins.occupied_updates;
  }
  ins.update_ms = ms_since(t0);
}

bool OccupancyMap::occupied(const octomap::OcTreeKey& key) const {
  const octomap::OcTreeNode* node = tree_->search(key);
  return node && tree_->isNodeOccupied(node);
}

double OccupancyMap::last_occupied(const octomap::OcTreeKey& key) const {
  const double* t = retention_->find(key);
  return t ? *t : -std::numeric_limits<double>::infinity();
}

size_t OccupancyMap::memory_bytes() const {
  size_t bytes = tree_->memoryUsage() + retention_->blocks.bucket_count() * sizeof(void*);
  for (const auto& [id, b] : retention_->blocks)
    bytes += sizeof(id) + sizeof(b) + 2 * sizeof(void*) + b.times.capacity() * sizeof(double);
  return bytes;
}

void OccupancyMap::write(std::ostream& tree_stream, std::vector<uint64_t>* keys, std::vector<double>* times) const {
  if (!tree_->write(tree_stream)) throw std::runtime_error("OccupancyMap::write: writing the tree failed");
  std::vector<uint64_t> ids;
  ids.reserve(retention_->blocks.size());
  for (const auto& [id, b] : retention_->blocks) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  keys->clear();
  times->clear();
  keys->reserve(retention_->cells);
  times->reserve(retention_->cells);
  for (uint64_t id : ids) {
    const auto& b = retention_->blocks.at(id);
    const OcTreeKey base = block_base(id);
    size_t r = 0;
    for (int w = 0; w < kWords; ++w)
      for (uint64_t m = b.has[w]; m; m &= m - 1) {
        keys->push_back(pack(cell_key(base, uint32_t(w * 64 + std::countr_zero(m)))));
        times->push_back(b.times[r++]);
      }
  }
}

void check_tree_stream(const std::string& bytes) {
  auto bad = [](const std::string& what) { throw std::runtime_error("not an OcTree stream: " + what); };
  // The header, as AbstractOcTree::readHeader reads it.
  static const std::string kFirst = "# Octomap OcTree file";
  if (bytes.compare(0, kFirst.size(), kFirst) != 0) bad("no '" + kFirst + "' line");
  size_t pos = bytes.find('\n');
  std::string id;
  long long size = -1;
  double res = 0;
  bool data = false;
  while (!data) {
    if (pos == std::string::npos) bad("the header has no 'data' line");
    const size_t end = bytes.find('\n', pos + 1);
    if (end == std::string::npos) bad("the header has no 'data' line");
    std::istringstream line(bytes.substr(pos + 1, end - pos - 1));
    pos = end;
    std::string token;
    if (!(line >> token) || token[0] == '#') continue;
    if (token == "data") data = true;
    else if (token == "id") line >> id;
    else if (token == "size") line >> size;
    else if (token == "res") line >> res;
    else bad("unknown header token '" + token.substr(0, 20) + "'");
    if (!line && !data) bad("the header's '" + token + "' line has no value");
  }
  if (id != "OcTree") bad("tree type '" + id.substr(0, 20) + "', not OcTree");
  if (size < 0) bad("the header has no node count");
  if (!(res > 0) || !std::isfinite(res)) bad("the resolution is not a positive number");
  // The nodes, depth first, as OcTreeBaseImpl::readNodesRecurs reads them: a
  // float log-odds and a byte of child flags each. libOctomap reads past the
  // end (an uninitialised flag byte) and below the leaf depth without a check.
  size_t p = pos + 1;
  long long nodes = 0;
  if (size > 0) {
    std::vector<int> stack{0};  // depths of nodes still to read
    while (!stack.empty()) {
      const int depth = stack.back();
      stack.pop_back();
      if (bytes.size() - p < sizeof(float) + 1) bad("the node data end early");
      float value;
      std::memcpy(&value, bytes.data() + p, sizeof(float));
      if (!std::isfinite(value)) bad("a node's log-odds are not finite");
      const auto children = static_cast<unsigned char>(bytes[p + sizeof(float)]);
      p += sizeof(float) + 1;
      if (++nodes > size) bad("more nodes than the header's " + std::to_string(size));
      if (children != 0 && depth == kTreeDepth) bad("a leaf at depth 16 has children");
      for (int c = 0; c < 8; ++c)
        if (children & (1u << c)) stack.push_back(depth + 1);
    }
  }
  if (nodes != size) bad(std::to_string(nodes) + " nodes, the header says " + std::to_string(size));
  if (p != bytes.size()) bad(std::to_string(bytes.size() - p) + " bytes after the last node");
}

void OccupancyMap::read(std::istream& tree_stream, const std::vector<uint64_t>& keys,
                        const std::vector<double>& times) {
  if (keys.size() != times.size()) throw std::invalid_argument("OccupancyMap::read: keys and times differ in size");
  const std::string bytes{std::istreambuf_iterator<char>(tree_stream), std::istreambuf_iterator<char>()};
  check_tree_stream(bytes);
  std::istringstream in(bytes);
  std::unique_ptr<octomap::AbstractOcTree> t(octomap::AbstractOcTree::read(in));
  auto* tree = dynamic_cast<octomap::OcTree*>(t.get());
  if (!tree) throw std::runtime_error("OccupancyMap::read: the stream holds no OcTree");
  t.release();
  tree_.reset(tree);
  config_.resolution = tree_->getResolution();
  set_parameters(*tree_, config_);  // the .ot stream holds the resolution and the nodes only
  work_ = std::make_unique<Workspace>();
  retention_ = std::make_unique<Retention>();
  // Block by block, each block's cells in order, so times append in rank order.
  std::vector<std::pair<uint64_t, size_t>> order(keys.size());  // (block id << 12 | cell, index)
  for (size_t i = 0; i < keys.size(); ++i) {
    const OcTreeKey k = unpack(keys[i]);
    order[i] = {block_id(k) << 12 | cell_index(k), i};
  }
  std::sort(order.begin(), order.end());
  Retention::Block* b = nullptr;
  uint64_t current = ~uint64_t{0};
  for (size_t j = 0; j < order.size(); ++j) {
    const auto [code, i] = order[j];
    if (j > 0 && order[j - 1].first == code) {  // a repeated key: the later time wins
      b->times.back() = times[i];
      continue;
    }
    if ((code >> 12) != current) b = &retention_->blocks[current = code >> 12];
    const uint32_t c = uint32_t(code & 4095);
    b->has[c >> 6] |= uint64_t{1} << (c & 63);
    b->times.push_back(times[i]);
    ++retention_->cells;
  }
}

}  // namespace roctomap::mapping
