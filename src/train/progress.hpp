#pragma once
// A progress bar for long work: redrawn in place on a terminal, one line per
// tenth of the work otherwise (logs, CI).
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <string>

namespace roctomap {

class ProgressBar {
 public:
  // out == nullptr: silent.
  ProgressBar(std::string label, int64_t total, std::FILE* out = stderr);
  // done: units finished so far; status: shown after the bar ("loss 0.41 acc 0.88").
  void update(int64_t done, const std::string& status = "");
  void finish(const std::string& status = "");
  double elapsed_seconds() const;

 private:
  void draw(int64_t done, const std::string& status, bool final_line);
  std::string label_;
  int64_t total_;
  std::FILE* out_;
  bool tty_;
  int last_tenth_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace roctomap
