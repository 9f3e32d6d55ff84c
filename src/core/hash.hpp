#pragma once
// The project's one hash: 64-bit FNV-1a. It names inputs (stage
// fingerprints, cache keys) and checks file contents (the checksums of the
// weight, bundle and observation files), so its values are part of those file
// formats and never change.
#include <cstddef>
#include <cstdint>
#include <string>

namespace roctomap::core {

inline constexpr uint64_t kFnvOffset = 0xcbf29ce484222325ull;  // FNV-1a offset basis
inline constexpr uint64_t kFnvPrime = 0x100000001b3ull;

// Continues the hash h over `bytes` bytes at data.
inline uint64_t fnv1a(const void* data, size_t bytes, uint64_t h = kFnvOffset) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * kFnvPrime;
  return h;
}

// 16 lower-case hex digits, no prefix.
std::string hex16(uint64_t h);

// fnv1a of a text, as hex16.
std::string fingerprint(const std::string& text);

// fnv1a of a file's bytes, as hex16; throws std::runtime_error naming the
// file when it cannot be read.
std::string file_fingerprint(const std::string& path);

}  // namespace roctomap::core
