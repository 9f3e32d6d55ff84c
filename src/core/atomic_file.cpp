#include "core/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace roctomap::core {
namespace {

std::string dir_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string base_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

[[noreturn]] void fail(const std::string& path, const std::string& what, int err) {
  throw std::runtime_error("cannot write '" + path + "': " + what + ": " + std::strerror(err));
}

// fsync of a file or directory; some filesystems do not sync directories.
int fsync_path(const std::string& p, int flags) {
  const int fd = ::open(p.c_str(), flags | O_CLOEXEC);
  if (fd < 0) return errno;
  int err = 0;
  if (::fsync(fd) != 0 && errno != EINVAL && errno != ENOTSUP) err = errno;
  ::close(fd);
  return err;
}

}  // namespace

std::string temp_path_for(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  const std::string dir = dir_of(path);
  const std::string prefix = path.find('/') == std::string::npos ? "" : dir + "/";
  return prefix + "." + base_of(path) + ".tmp." + std::to_string(::getpid()) + "." +
         std::to_string(counter.fetch_add(1));
}

void commit_atomic(const std::string& temp, const std::string& path) {
  if (int err = fsync_path(temp, O_RDONLY)) {
    remove_quietly(temp);
    fail(path, "fsync of temp file '" + temp + "' failed", err);
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    remove_quietly(temp);
    fail(path, "rename from '" + temp + "' failed", err);
  }
  // The new file is in place; make the rename itself durable.
  if (int err = fsync_path(dir_of(path), O_RDONLY | O_DIRECTORY))
    fail(path, "fsync of directory '" + dir_of(path) + "' failed", err);
}

void check_output_dir(const std::string& path) {
  if (path.empty()) throw std::runtime_error("cannot write a file with an empty path");
  const std::string dir = dir_of(path);
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) {
    if (errno == ENOENT)
      throw std::runtime_error("cannot write '" + path + "': directory '" + dir + "' does not exist");
    fail(path, "directory '" + dir + "'", errno);
  }
  if (!S_ISDIR(st.st_mode)) throw std::runtime_error("cannot write '" + path + "': '" + dir + "' is not a directory");
  if (::access(dir.c_str(), W_OK | X_OK) != 0) fail(path, "directory '" + dir + "' is not writable", errno);
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw std::runtime_error("cannot write '" + path + "': it is a directory");
}

void remove_quietly(const std::string& path) { ::unlink(path.c_str()); }

void write_text_atomic(const std::string& path, const std::string& text) {
  AtomicWrite w(path);
  std::FILE* f = std::fopen(w.temp().c_str(), "wb");
  const bool ok = f && std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = f && std::fclose(f) == 0;
  if (!ok || !closed) throw std::runtime_error(path + ": cannot write");
  w.commit();
}

AtomicWrite::AtomicWrite(const std::string& path) : path_(path) {
  check_output_dir(path);
  temp_ = temp_path_for(path);
}

AtomicWrite::~AtomicWrite() {
  if (!committed_) remove_quietly(temp_);
}

void AtomicWrite::commit() {
  committed_ = true;  // commit_atomic removes the temp itself on failure
  commit_atomic(temp_, path_);
}

}  // namespace roctomap::core
