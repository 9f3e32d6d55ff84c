#pragma once
// The semantic payload of the Recurrent-OctoMap's cells (Sec. III-D), kept
// outside the octree: one slot per cell that was ever observed, found by the
// cell's packed OcTreeKey (OccupancyMap::pack). A slot holds
//   state  h [layers][hidden] then c [layers][hidden], one block per slot
//          (2 KiB in fp32 for 2 x 128, 1 KiB in fp16 or bf16), so gathering a
//          cell into the batched LSTM step is two contiguous rows per layer.
//          16-bit states (state_precision.hpp) are widened to fp32 when read
//          and rounded to nearest even when written (core/half.hpp; fp16
//          saturates at +-65504 rather than overflow to inf);
//   probs  [classes] the latest fused class probabilities;
//   last_time, last_frame, observations.
// Slots are handed out in order of first observation and never move or go
// away: a cell freed by later rays keeps its payload (occupancy is separate),
// and OctoMap's pruning, which merges eight equal leaves into their parent,
// cannot touch it. States live in chunks of kChunkSlots slots, so growing the
// store never copies the states already there.
//
// A store without state (Bayesian fusion) keeps only probs and the rest.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <unordered_map>
#include <vector>

#include "mapping/state_precision.hpp"

namespace roctomap::mapping {

class CellStore {
 public:
  static constexpr int64_t kChunkSlots = 1024;

  // layers, hidden: the LSTM state's shape per cell (ignored without state);
  // precision: how the state is kept.
  CellStore(int64_t layers, int64_t hidden, int64_t classes, bool with_state,
            StatePrecision precision = StatePrecision::kF32);

  int64_t layers() const { return layers_; }
  int64_t hidden() const { return hidden_; }
  int64_t classes() const { return classes_; }
  bool with_state() const { return with_state_; }
  StatePrecision precision() const { return precision_; }
  size_t size() const { return keys_.size(); }

  // The slot of a packed key, or -1.
  int64_t find(uint64_t key) const;
  // The slot of a packed key; a new slot (zero state and probs, no
  // observations) when the key has none.
  uint32_t find_or_add(uint64_t key);
  void reserve(size_t slots);

  uint64_t key(uint32_t slot) const { return keys_[slot]; }
  // The state, only with state. Row r of a slot's [2 * layers][hidden]: h of
  // layer r for r < layers, c of layer r - layers after; `hidden` values in
  // fp32 (widened from / rounded to the store's precision).
  void read_row(uint32_t slot, int64_t row, float* out) const;
  void write_row(uint32_t slot, int64_t row, const float* in);
  // h and c [layers][hidden] each, in fp32.
  void read_state(uint32_t slot, float* h, float* c) const;
  void zero_state(uint32_t slot);
  // The stored state as it is (fp32 floats or 16-bit patterns, [2][layers][hidden]
  // per slot): the slots of one chunk (slot / kChunkSlots) follow each other
  // without gaps, so a chunk is one block for the map file.
  int64_t state_values() const { return 2 * layers_ * hidden_; }  // per slot
  void* state_data(uint32_t slot) { return state(slot); }
  const void* state_data(uint32_t slot) const { return state(slot); }
  float* probs(uint32_t slot) { return probs_.data() + slot * classes_; }
  const float* probs(uint32_t slot) const { return probs_.data() + slot * classes_; }
  double& last_time(uint32_t slot) { return last_time_[slot]; }
  double last_time(uint32_t slot) const { return last_time_[slot]; }
  int64_t& last_frame(uint32_t slot) { return last_frame_[slot]; }
  int64_t last_frame(uint32_t slot) const { return last_frame_[slot]; }
  int64_t& observations(uint32_t slot) { return observations_[slot]; }
  int64_t observations(uint32_t slot) const { return observations_[slot]; }

  // Slots in ascending packed-key order.
  std::vector<uint32_t> slots_by_key() const;

  // Bytes of one cell's payload (state, probs, times, count, key) and of the
  // whole store including the key index and the unused tail of the last chunk.
  size_t payload_bytes_per_cell() const;
  size_t memory_bytes() const;

 private:
  struct FreeDeleter {
    void operator()(unsigned char* p) const;
  };
  size_t slot_bytes() const { return static_cast<size_t>(state_values()) * state_value_bytes(precision_); }
  size_t chunk_bytes() const;
  unsigned char* state(uint32_t slot) const {
    return chunks_[slot / kChunkSlots].get() + (slot % kChunkSlots) * slot_bytes();
  }

  int64_t layers_, hidden_, classes_;
  bool with_state_;
  StatePrecision precision_;
  std::unordered_map<uint64_t, uint32_t> index_;
  std::vector<std::unique_ptr<unsigned char, FreeDeleter>> chunks_;  // [kChunkSlots][2][layers][hidden], 64-byte aligned
  std::vector<uint64_t> keys_;                                // [slots]
  std::vector<float> probs_;                                  // [slots][classes]
  std::vector<double> last_time_;                             // [slots]
  std::vector<int64_t> last_frame_;                           // [slots]
  std::vector<int64_t> observations_;                         // [slots]
};

}  // namespace roctomap::mapping
