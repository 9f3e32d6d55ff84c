#include "data/binary_file.hpp"

#include <fstream>

#include "core/atomic_file.hpp"
#include "data/types.hpp"

namespace roctomap::data {

void write_binary_atomic(const std::string& path, const void* bytes, size_t size, const std::string& what) {
  core::AtomicWrite out(path);
  {
    std::ofstream f(out.temp(), std::ios::binary);
    if (!f) throw DataError(path, "cannot write " + what);
    f.write(static_cast<const char*>(bytes), static_cast<std::streamsize>(size));
    if (!f) throw DataError(path, "write failed");
  }
  out.commit();
}

}  // namespace roctomap::data
