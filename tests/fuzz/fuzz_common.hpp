#pragma once
// libFuzzer targets feed every reader through a file, as users do: the input
// bytes are written to one temp file per process and the reader opens it.
// A reader may refuse the input only with its documented error types;
// anything else (a crash, a sanitizer report, another exception) is a finding.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "data/types.hpp"

namespace roctomap::fuzz {

inline std::string temp_file(const char* extension) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir ? dir : "/tmp") + "/roctomap_fuzz_" + std::to_string(getpid()) + extension;
}

inline const std::string& write_input(const uint8_t* data, size_t size, const char* extension) {
  static const std::string path = temp_file(extension);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

// Runs fn(path); DataError (and the extra types the reader documents) are
// expected refusals.
template <class... Expected, class Fn>
void expect_refusal_only(Fn&& fn) {
  try {
    fn();
  } catch (const data::DataError&) {
  } catch (const std::exception& e) {
    if (!(... || (dynamic_cast<const Expected*>(&e) != nullptr))) {
      std::fprintf(stderr, "undocumented exception: %s\n", e.what());
      std::abort();
    }
  }
}

}  // namespace roctomap::fuzz
