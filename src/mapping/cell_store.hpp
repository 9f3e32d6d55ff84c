#pragma once
// The semantic payload of the Recurrent-OctoMap's cells (Sec. III-D), kept
// outside the octree: one slot per cell that was ever observed, found by the
// cell's packed OcTreeKey (OccupancyMap::pack). A slot holds
//   state  h [layers][hidden] then c [layers][hidden], one 64-byte aligned
//          block per slot (2 KiB for 2 x 128), so gathering a cell into the
//          batched LSTM step is two contiguous copies per layer;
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

namespace roctomap::mapping {

class CellStore {
 public:
  static constexpr int64_t kChunkSlots = 1024;

  // layers, hidden: the LSTM state's shape per cell (ignored without state).
  CellStore(int64_t layers, int64_t hidden, int64_t classes, bool with_state);

  int64_t layers() const { return layers_; }
  int64_t hidden() const { return hidden_; }
  int64_t classes() const { return classes_; }
  bool with_state() const { return with_state_; }
  size_t size() const { return keys_.size(); }

  // The slot of a packed key, or -1.
  int64_t find(uint64_t key) const;
  // The slot of a packed key; a new slot (zero state and probs, no
  // observations) when the key has none.
  uint32_t find_or_add(uint64_t key);
  void reserve(size_t slots);

  uint64_t key(uint32_t slot) const { return keys_[slot]; }
  // [layers][hidden] each; only with state.
  float* h(uint32_t slot) { return state(slot); }
  float* c(uint32_t slot) { return state(slot) + layers_ * hidden_; }
  const float* h(uint32_t slot) const { return state(slot); }
  const float* c(uint32_t slot) const { return state(slot) + layers_ * hidden_; }
  void zero_state(uint32_t slot);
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
    void operator()(float* p) const;
  };
  int64_t state_floats() const { return 2 * layers_ * hidden_; }
  float* state(uint32_t slot) const {
    return chunks_[slot / kChunkSlots].get() + (slot % kChunkSlots) * state_floats();
  }

  int64_t layers_, hidden_, classes_;
  bool with_state_;
  std::unordered_map<uint64_t, uint32_t> index_;
  std::vector<std::unique_ptr<float, FreeDeleter>> chunks_;  // [kChunkSlots][2][layers][hidden]
  std::vector<uint64_t> keys_;                                // [slots]
  std::vector<float> probs_;                                  // [slots][classes]
  std::vector<double> last_time_;                             // [slots]
  std::vector<int64_t> last_frame_;                           // [slots]
  std::vector<int64_t> observations_;                         // [slots]
};

}  // namespace roctomap::mapping
