#include "core/hash.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>

namespace roctomap::core {

std::string hex16(uint64_t h) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

std::string fingerprint(const std::string& text) { return hex16(fnv1a(text.data(), text.size())); }

std::string file_fingerprint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot read");
  uint64_t h = kFnvOffset;
  char buf[1 << 16];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) h = fnv1a(buf, static_cast<size_t>(in.gcount()), h);
  if (in.bad()) throw std::runtime_error(path + ": read failed");
  return hex16(h);
}

}  // namespace roctomap::core
