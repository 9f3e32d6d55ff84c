#include "mapping/cell_store.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>

namespace roctomap::mapping {

void CellStore::FreeDeleter::operator()(float* p) const { std::free(p); }

CellStore::CellStore(int64_t layers, int64_t hidden, int64_t classes, bool with_state)
    : layers_(layers), hidden_(hidden), classes_(classes), with_state_(with_state) {
  if (classes <= 0 || (with_state && (layers <= 0 || hidden <= 0)))
    throw std::invalid_argument("CellStore: layers, hidden and classes must be positive");
}

int64_t CellStore::find(uint64_t key) const {
  const auto it = index_.find(key);
  return it == index_.end() ? -1 : static_cast<int64_t>(it->second);
}

void CellStore::reserve(size_t slots) {
  index_.reserve(slots);
  keys_.reserve(slots);
  probs_.reserve(slots * classes_);
  last_time_.reserve(slots);
  last_frame_.reserve(slots);
  observations_.reserve(slots);
}

uint32_t CellStore::find_or_add(uint64_t key) {
  if (const auto it = index_.find(key); it != index_.end()) return it->second;
  if (keys_.size() >= UINT32_MAX) throw std::length_error("CellStore: more than 2^32 - 1 cells");
  const auto slot = static_cast<uint32_t>(keys_.size());
  if (with_state_ && slot % kChunkSlots == 0) {
    const size_t bytes = static_cast<size_t>(kChunkSlots * state_floats()) * sizeof(float);
    auto* p = static_cast<float*>(std::aligned_alloc(64, bytes));
    if (!p) throw std::bad_alloc();
    chunks_.emplace_back(p);
  }
  keys_.push_back(key);
  probs_.resize(probs_.size() + classes_, 0.0f);
  last_time_.push_back(0.0);
  last_frame_.push_back(0);
  observations_.push_back(0);
  index_.emplace(key, slot);
  if (with_state_) zero_state(slot);
  return slot;
}

void CellStore::zero_state(uint32_t slot) {
  std::memset(state(slot), 0, static_cast<size_t>(state_floats()) * sizeof(float));
}

std::vector<uint32_t> CellStore::slots_by_key() const {
  std::vector<uint32_t> s(keys_.size());
  for (uint32_t i = 0; i < s.size(); ++i) s[i] = i;
  std::sort(s.begin(), s.end(), [&](uint32_t a, uint32_t b) { return keys_[a] < keys_[b]; });
  return s;
}

size_t CellStore::payload_bytes_per_cell() const {
  return (with_state_ ? state_floats() * sizeof(float) : 0) + classes_ * sizeof(float) + sizeof(uint64_t) +
         sizeof(double) + 2 * sizeof(int64_t);
}

size_t CellStore::memory_bytes() const {
  // std::unordered_map: one node (next pointer, key, value, padded) per entry
  // plus one bucket pointer per bucket.
  const size_t index = index_.size() * (sizeof(void*) + sizeof(uint64_t) + sizeof(uint64_t)) +
                       index_.bucket_count() * sizeof(void*);
  const size_t state = chunks_.size() * static_cast<size_t>(kChunkSlots * state_floats()) * sizeof(float);
  return index + state + keys_.capacity() * sizeof(uint64_t) + probs_.capacity() * sizeof(float) +
         last_time_.capacity() * sizeof(double) + last_frame_.capacity() * sizeof(int64_t) +
         observations_.capacity() * sizeof(int64_t);
}

}  // namespace roctomap::mapping
