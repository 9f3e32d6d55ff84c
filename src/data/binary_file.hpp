#pragma once
// Raw binary files of the datasets (scans, labels): the bytes as they are in
// memory, written atomically.
#include <cstddef>
#include <string>

namespace roctomap::data {

// DataError naming the file ("cannot write WHAT", "write failed").
void write_binary_atomic(const std::string& path, const void* bytes, size_t size, const std::string& what);

}  // namespace roctomap::data
