#pragma once
// LZF decompression: the format of PCD's binary_compressed data (liblzf's
// lzf_decompress), bounds-checked.
#include <cstddef>
#include <cstdint>

namespace roctomap::data {

// false when the input is corrupt or does not decompress to exactly out_size
// bytes.
bool lzf_decompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size);

}  // namespace roctomap::data
