#pragma once
// Eq. 7 (Sec. III-D), average pooling: one observation per observed cell per
// scan, the mean of the detector features and class probabilities of the
// cell's points (each point observes its cluster's row, or the background
// row: ScanDetection::row).
#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "mapping/detector.hpp"
#include "mapping/occupancy.hpp"
#include "mapping/semantic_map.hpp"
#include "nn/tensor.hpp"

namespace roctomap::mapping {

// The pooling's buffers, reused by every scan (fresh memory is slow to touch
// first). M cells observed, n points.
struct CellPooling {
  std::unordered_map<uint64_t, int32_t> scan_cell;  // packed key -> observation row
  std::vector<int32_t> point_cell;                 // [n] observation row, -1 when not inserted
  std::vector<int32_t> offset, fill;               // [M + 1], [M]
  std::vector<int32_t> detection_rows;             // detector rows of the cells' points, grouped by cell
  nn::Tensor features_buf, probs_buf;              // flat, grown as needed

  size_t memory_bytes() const;
};

// The observations of the points the insertion kept (point_valid), in cells
// numbered in the order of their first point: obs.keys [M], obs.points [M],
// obs.features [M, F] and obs.probs [M, classes], views of the pooling's
// buffers (valid until its next call). obs.time and obs.frame are left as
// they are. A cell's points are summed grouped by detector row, in row
// order, so a cell inside one cluster costs one row of the feature table,
// not one per point. mixtures: also each cell's distinct detector rows and
// their weights (points / the cell's points) in obs.mix_* (else cleared);
// obs.row_gates and obs.input_gates_of are the caller's.
void pool_cells(const ScanInsertion& insertion, const ScanDetection& detection, CellPooling& pooling,
                ScanObservations& obs, bool mixtures = false);

}  // namespace roctomap::mapping
