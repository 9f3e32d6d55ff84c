#pragma once
// Writing a file atomically: write a temp file in the same directory, fsync it,
// rename it over the target, fsync the directory. A reader (or a crash) sees
// either the old file or the complete new one, never a partial file.
#include <string>

namespace roctomap::core {

// A fresh name next to path: "<dir>/.<name>.tmp.<pid>.<n>". Same directory, so
// the rename in commit_atomic stays on one filesystem.
std::string temp_path_for(const std::string& path);

// fsyncs temp, renames it over path, fsyncs the directory. On failure removes
// temp and throws std::runtime_error naming path and the system error.
void commit_atomic(const std::string& temp, const std::string& path);

// Throws std::runtime_error unless the directory that would hold path exists
// and is writable, and path itself is not a directory.
void check_output_dir(const std::string& path);

// Writes `text` to path atomically (an AtomicWrite). Throws std::runtime_error
// "PATH: cannot write" (or check_output_dir's error) on failure; the old file
// stays.
void write_text_atomic(const std::string& path, const std::string& text);

// Removes a file, ignoring every error (cleanup on a failure path).
void remove_quietly(const std::string& path);

// The temp file of one atomic write: removed when the guard dies uncommitted.
//   AtomicWrite w(path); write_to(w.temp()); w.commit();
class AtomicWrite {
 public:
  explicit AtomicWrite(const std::string& path);
  ~AtomicWrite();
  AtomicWrite(const AtomicWrite&) = delete;
  AtomicWrite& operator=(const AtomicWrite&) = delete;

  const std::string& temp() const { return temp_; }
  void commit();

 private:
  std::string path_;
  std::string temp_;
  bool committed_ = false;
};

}  // namespace roctomap::core
