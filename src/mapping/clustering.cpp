#include "mapping/clustering.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <algorithm>
#include <limits>
#include <cmath>
#include <numeric>

namespace roctomap::mapping {

namespace {

// Union-find with path halving and union by size.
struct DisjointSets {
  std::vector<int32_t> parent, size;
  explicit DisjointSets(size_t n) : parent(n), size(n, 1) { std::iota(parent.begin(), parent.end(), 0); }
  int32_t find(int32_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void unite(int32_t a, int32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (size[a] < size[b]) std::swap(a, b);
    parent[b] = a;
    size[a] += size[b];
  }
};

Cluster make_cluster(const data::Scan& scan, std::vector<int32_t> indices) {
  std::sort(indices.begin(), indices.end());
  Cluster c;
  c.min = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  c.max = Eigen::Vector3f::Constant(std::numeric_limits<float>::lowest());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int32_t i : indices) {
    const Eigen::Vector3f p = scan.point(i);
    c.min = c.min.cwiseMin(p);
    c.max = c.max.cwiseMax(p);
    sum += p.cast<double>();
  }
  c.centroid = (sum / static_cast<double>(indices.size())).cast<float>();
  c.indices = std::move(indices);
  return c;
}

// Points of each band: [bands][points], ascending.
std::vector<std::vector<int32_t>> points_per_band(const data::Scan& scan, const std::vector<uint8_t>& skip,
                                                  const ClusterConfig& config) {
  std::vector<std::vector<int32_t>> bands(config.band_widths.size());
  const std::vector<int32_t> band = range_bands(scan, skip, config);
  for (size_t i = 0; i < band.size(); ++i)
    if (band[i] >= 0) bands[band[i]].push_back(static_cast<int32_t>(i));
  return bands;
}

// Links the points `idx` (scan indices; `pos[k]` is idx[k]'s element of
// `sets`) whose distance is below `tol`. The grid's cells are tol wide, so
// connected points lie in the same or neighbouring cells; each pair of
// neighbouring cells is visited once (the cell itself and 13 of its 26
// neighbours).
void link_points(const data::Scan& scan, const std::vector<int32_t>& idx, const std::vector<int32_t>& pos,
                 double tol, DisjointSets& sets, int32_t split = -1) {
  const size_t m = idx.size();
  if (m == 0) return;
  const float r2 = static_cast<float>(tol * tol);  // as pcl::KdTreeFLANN::radiusSearch
  const double inv = 1.0 / tol;

  // Cell key: 21 bits per axis (+- 2^20 cells of >= 0.1 m cover any lidar range)
  auto key_of = [](int64_t x, int64_t y, int64_t z) {
    constexpr int64_t off = int64_t{1} << 20, mask = (int64_t{1} << 21) - 1;
    return static_cast<uint64_t>(((x + off) & mask) << 42 | ((y + off) & mask) << 21 | ((z + off) & mask));
  };
  std::vector<int64_t> coords(3 * m);
  std::vector<std::pair<uint64_t, int32_t>> keyed(m);  // (cell key, position in idx)
  for (size_t k = 0; k < m; ++k) {
    for (int a = 0; a < 3; ++a)
      coords[3 * k + a] = static_cast<int64_t>(std::floor(scan.xyz[3 * idx[k] + a] * inv));
    keyed[k] = {key_of(coords[3 * k], coords[3 * k + 1], coords[3 * k + 2]), static_cast<int32_t>(k)};
  }
  std::sort(keyed.begin(), keyed.end());
  // Cells as ranges [begin, end) of `keyed`
  std::vector<uint64_t> cell_key;
  std::vector<int32_t> cell_begin;
  for (size_t k = 0; k < m; ++k)
    if (k == 0 || keyed[k].first != keyed[k - 1].first) {
      cell_key.push_back(keyed[k].first);
      cell_begin.push_back(static_cast<int32_t>(k));
    }
  cell_begin.push_back(static_cast<int32_t>(m));
  std::vector<float> pts(3 * m);  // points in cell order
  for (size_t k = 0; k < m; ++k)
    for (int a = 0; a < 3; ++a) pts[3 * k + a] = scan.xyz[3 * idx[keyed[k].second] + a];

  // split >= 0: only pairs with one element of `sets` below split and one at or above it.
  std::vector<int32_t> cell_pos(m);  // element of `sets` of each point in cell order
  std::vector<uint8_t> side(split >= 0 ? m : 0);
  for (size_t k = 0; k < m; ++k) {
    cell_pos[k] = pos[keyed[k].second];
    if (split >= 0) side[k] = cell_pos[k] >= split;
  }
  auto link = [&](int32_t b0, int32_t e0, int32_t b1, int32_t e1, bool same) {
    for (int32_t i = b0; i < e0; ++i) {
      const float xi = pts[3 * i], yi = pts[3 * i + 1], zi = pts[3 * i + 2];
      for (int32_t j = same ? i + 1 : b1; j < e1; ++j) {
        if (split >= 0 && side[i] == side[j]) continue;
        const float dx = xi - pts[3 * j], dy = yi - pts[3 * j + 1], dz = zi - pts[3 * j + 2];
        if (dx * dx + dy * dy + dz * dz < r2) sets.unite(cell_pos[i], cell_pos[j]);
      }
    }
  };
  for (size_t c = 0; c < cell_key.size(); ++c) {
    const int32_t b0 = cell_begin[c], e0 = cell_begin[c + 1];
    link(b0, e0, b0, e0, true);
    const int32_t p = keyed[b0].second;
    const int64_t cx = coords[3 * p], cy = coords[3 * p + 1], cz = coords[3 * p + 2];
    // The 13 neighbours with a larger (dx, dy, dz) in lexicographic order
    for (int dx = 0; dx <= 1; ++dx)
      for (int dy = (dx == 0 ? 0 : -1); dy <= 1; ++dy)
        for (int dz = (dx == 0 && dy == 0 ? 1 : -1); dz <= 1; ++dz) {
          const uint64_t key = key_of(cx + dx, cy + dy, cz + dz);
          const auto it = std::lower_bound(cell_key.begin(), cell_key.end(), key);
          if (it == cell_key.end() || *it != key) continue;
          const size_t nc = static_cast<size_t>(it - cell_key.begin());
          link(b0, e0, cell_begin[nc], cell_begin[nc + 1], false);
        }
  }
}

// The components of `sets` over the points `idx` (element k of `sets` is
// idx[k]) of a valid size, in order of their first point in `idx`.
void add_components(const data::Scan& scan, const std::vector<int32_t>& idx, DisjointSets& sets,
                    const ClusterConfig& config, std::vector<Cluster>& out) {
  const size_t m = idx.size();
  std::vector<int32_t> slot(m, -1);
  std::vector<std::vector<int32_t>> comps;
  for (size_t k = 0; k < m; ++k) {
    const int32_t root = sets.find(static_cast<int32_t>(k));
    const int32_t size = sets.size[root];
    if (size < config.min_cluster_size || size > config.max_cluster_size) continue;
    if (slot[root] < 0) {
      slot[root] = static_cast<int32_t>(comps.size());
      comps.emplace_back();
    }
    comps[slot[root]].push_back(idx[k]);
  }
  for (auto& comp : comps) out.push_back(make_cluster(scan, std::move(comp)));
}

}  // namespace

double band_tolerance(const ClusterConfig& config, int band) {
  return static_cast<double>(config.base_tolerance) + static_cast<double>(config.tolerance_step) * band;
}

std::vector<int32_t> range_bands(const data::Scan& scan, const std::vector<uint8_t>& skip,
                                 const ClusterConfig& config) {
  std::vector<float> outer(config.band_widths.size());  // outer radius of each band
  std::partial_sum(config.band_widths.begin(), config.band_widths.end(), outer.begin());
  std::vector<int32_t> band(scan.size(), -1);
  for (size_t i = 0; i < scan.size(); ++i) {
    if (!skip.empty() && skip[i]) continue;
    const float r = scan.point(i).norm();
    const auto it = std::lower_bound(outer.begin(), outer.end(), r);  // first band with r <= outer
    if (it != outer.end()) band[i] = static_cast<int32_t>(it - outer.begin());
  }
  return band;
}

std::vector<Cluster> cluster_scan(const data::Scan& scan, const std::vector<uint8_t>& skip,
                                  const ClusterConfig& config) {
  const auto bands = points_per_band(scan, skip, config);
  // One set over every band's points, band after band; each band linked at
  // its own tolerance, then (merge_across_bands) each boundary's shell (the
  // points within the inner band's tolerance of the boundary on either
  // side) at the inner band's. Without the merge no set spans two bands, and
  // the clusters come band by band as the published scheme's.
  std::vector<int32_t> all, first(bands.size() + 1, 0);
  for (size_t k = 0; k < bands.size(); ++k) {
    first[k] = static_cast<int32_t>(all.size());
    all.insert(all.end(), bands[k].begin(), bands[k].end());
  }
  first[bands.size()] = static_cast<int32_t>(all.size());
  std::vector<float> range;
  if (config.merge_across_bands) {
    range.resize(all.size());
    for (size_t k = 0; k < all.size(); ++k) range[k] = scan.point(all[k]).norm();
  }
  DisjointSets sets(all.size());
  std::vector<int32_t> pos, shell, shell_pos;
  float outer = 0.0f;
  for (size_t k = 0; k < bands.size(); ++k) {
    const double tol = band_tolerance(config, static_cast<int>(k));
    pos.resize(bands[k].size());
    std::iota(pos.begin(), pos.end(), first[k]);
    link_points(scan, bands[k], pos, tol, sets);
    outer += config.band_widths[k];
    if (!config.merge_across_bands || k + 1 == bands.size()) continue;
    shell.clear();
    shell_pos.clear();
    for (int32_t p = first[k]; p < first[k + 2]; ++p)
      if (std::abs(range[p] - outer) < tol + 1e-3) {  // float margin: candidates only
        shell.push_back(all[p]);
        shell_pos.push_back(p);
      }
    link_points(scan, shell, shell_pos, tol, sets, first[k + 1]);  // pairs across the boundary only
  }
  std::vector<Cluster> clusters;
  add_components(scan, all, sets, config, clusters);
  return clusters;
}

// The published implementation: one kd-tree and pcl::EuclideanClusterExtraction
// per band; with merge_across_bands the components of neighbouring bands are
// then joined wherever a kd-tree radius search finds a point of the outer
// band within the inner band's tolerance of a point of the inner band.
std::vector<Cluster> cluster_reference(const data::Scan& scan, const std::vector<uint8_t>& skip,
                                       const ClusterConfig& config) {
  const std::vector<int32_t> band = range_bands(scan, skip, config);
  const size_t nb = config.band_widths.size();
  std::vector<pcl::PointCloud<pcl::PointXYZ>::Ptr> clouds(nb);
  std::vector<std::vector<int32_t>> index(nb);  // cloud point -> scan point
  std::vector<std::vector<pcl::PointIndices>> found(nb);
  for (size_t k = 0; k < nb; ++k) {
    clouds[k].reset(new pcl::PointCloud<pcl::PointXYZ>);
    for (size_t i = 0; i < band.size(); ++i)
      if (band[i] == static_cast<int32_t>(k)) {
        clouds[k]->push_back(pcl::PointXYZ(scan.xyz[3 * i], scan.xyz[3 * i + 1], scan.xyz[3 * i + 2]));
        index[k].push_back(static_cast<int32_t>(i));
      }
    if (clouds[k]->empty()) continue;
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(clouds[k]);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
    ec.setClusterTolerance(band_tolerance(config, static_cast<int>(k)));
    // Every component: sizes are checked after any joining.
    ec.setMinClusterSize(1);
    ec.setMaxClusterSize(std::numeric_limits<int>::max());
    ec.setSearchMethod(tree);
    ec.setInputCloud(clouds[k]);
    ec.extract(found[k]);
  }
  // Components numbered over all bands; comp_of[k][j]: component of cloud k's point j.
  std::vector<std::vector<int32_t>> comp_of(nb);
  int32_t ncomp = 0;
  for (size_t k = 0; k < nb; ++k) {
    comp_of[k].assign(index[k].size(), -1);
    for (const auto& f : found[k]) {
      for (int j : f.indices) comp_of[k][j] = ncomp;
      ++ncomp;
    }
  }
  DisjointSets sets(static_cast<size_t>(ncomp));
  for (size_t k = 0; config.merge_across_bands && k + 1 < nb; ++k) {
    if (clouds[k]->empty() || clouds[k + 1]->empty()) continue;
    pcl::search::KdTree<pcl::PointXYZ> outer_tree;
    outer_tree.setInputCloud(clouds[k + 1]);
    const double tol = band_tolerance(config, static_cast<int>(k));
    std::vector<int> hits;
    std::vector<float> d2;
    for (size_t j = 0; j < clouds[k]->size(); ++j) {
      outer_tree.radiusSearch((*clouds[k])[j], tol, hits, d2);
      for (size_t h = 0; h < hits.size(); ++h)
        if (d2[h] < static_cast<float>(tol * tol)) sets.unite(comp_of[k][j], comp_of[k + 1][hits[h]]);
    }
  }
  std::vector<Cluster> clusters;
  std::vector<std::vector<int32_t>> members(static_cast<size_t>(ncomp));
  for (size_t k = 0; k < nb; ++k)
    for (size_t j = 0; j < index[k].size(); ++j) members[sets.find(comp_of[k][j])].push_back(index[k][j]);
  for (auto& m : members) {
    const int size = static_cast<int>(m.size());
    if (size == 0 || size < config.min_cluster_size || size > config.max_cluster_size) continue;
    clusters.push_back(make_cluster(scan, std::move(m)));
  }
  return clusters;
}

std::vector<int32_t> cluster_ids(const std::vector<Cluster>& clusters, size_t n_points) {
  std::vector<int32_t> ids(n_points, -1);
  for (size_t c = 0; c < clusters.size(); ++c)
    for (int32_t i : clusters[c].indices) ids[i] = static_cast<int32_t>(c);
  return ids;
}

}  // namespace roctomap::mapping
