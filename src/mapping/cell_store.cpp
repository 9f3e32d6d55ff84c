#include "mapping/cell_store.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <new>
#include <stdexcept>

#include "core/half.hpp"

namespace roctomap::mapping {

void CellStore::FreeDeleter::operator()(unsigned char* p) const { std::free(p); }

CellStore::CellStore(int64_t layers, int64_t hidden, int64_t classes, bool with_state, StatePrecision precision)
    : layers_(layers), hidden_(hidden), classes_(classes), with_state_(with_state), precision_(precision) {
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
    auto* p = static_cast<unsigned char*>(std::aligned_alloc(64, chunk_bytes()));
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

size_t CellStore::chunk_bytes() const {
  // aligned_alloc wants a multiple of the alignment.
  return (kChunkSlots * slot_bytes() + 63) / 64 * 64;
}

void CellStore::zero_state(uint32_t slot) { std::memset(state(slot), 0, slot_bytes()); }

void CellStore::read_row(uint32_t slot, int64_t row, float* out) const {
  const auto H = static_cast<size_t>(hidden_);
  const unsigned char* p = state(slot) + static_cast<size_t>(row) * H * state_value_bytes(precision_);
  switch (precision_) {
    case StatePrecision::kF32: std::memcpy(out, p, H * sizeof(float)); break;
    case StatePrecision::kF16: core::half_to_floats(reinterpret_cast<const uint16_t*>(p), out, H); break;
    case StatePrecision::kBF16: core::bf16_to_floats(reinterpret_cast<const uint16_t*>(p), out, H); break;
  }
}

void CellStore::write_row(uint32_t slot, int64_t row, const float* in) {
  const auto H = static_cast<size_t>(hidden_);
  unsigned char* p = state(slot) + static_cast<size_t>(row) * H * state_value_bytes(precision_);
  switch (precision_) {
    case StatePrecision::kF32: std::memcpy(p, in, H * sizeof(float)); break;
    case StatePrecision::kF16: core::floats_to_half_saturated(in, reinterpret_cast<uint16_t*>(p), H); break;
    case StatePrecision::kBF16: core::floats_to_bf16(in, reinterpret_cast<uint16_t*>(p), H); break;
  }
}

void CellStore::read_state(uint32_t slot, float* h, float* c) const {
  for (int64_t l = 0; l < layers_; ++l) {
    read_row(slot, l, h + l * hidden_);
    read_row(slot, layers_ + l, c + l * hidden_);
  }
}

std::vector<uint32_t> CellStore::slots_by_key() const {
  std::vector<uint32_t> s(keys_.size());
  for (uint32_t i = 0; i < s.size(); ++i) s[i] = i;
  std::sort(s.begin(), s.end(), [&](uint32_t a, uint32_t b) { return keys_[a] < keys_[b]; });
  return s;
}

size_t CellStore::payload_bytes_per_cell() const {
  return (with_state_ ? slot_bytes() : 0) + classes_ * sizeof(float) + sizeof(uint64_t) +
         sizeof(double) + 2 * sizeof(int64_t);
}

size_t CellStore::memory_bytes() const {
  // std::unordered_map: one node (next pointer, key, value, padded) per entry
  // plus one bucket pointer per bucket.
  const size_t index = index_.size() * (sizeof(void*) + sizeof(uint64_t) + sizeof(uint64_t)) +
                       index_.bucket_count() * sizeof(void*);
  const size_t state = chunks_.size() * chunk_bytes();
  return index + state + keys_.capacity() * sizeof(uint64_t) + probs_.capacity() * sizeof(float) +
         last_time_.capacity() * sizeof(double) + last_frame_.capacity() * sizeof(int64_t) +
         observations_.capacity() * sizeof(int64_t);
}

}  // namespace roctomap::mapping
