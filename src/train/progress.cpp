#include "train/progress.hpp"

#include <unistd.h>

#include <algorithm>

namespace roctomap {

ProgressBar::ProgressBar(std::string label, int64_t total, std::FILE* out)
    : label_(std::move(label)),
      total_(std::max<int64_t>(total, 1)),
      out_(out),
      tty_(out != nullptr && isatty(fileno(out)) != 0),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

double ProgressBar::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void ProgressBar::update(int64_t done, const std::string& status) {
  if (out_ == nullptr) return;
  const auto now = std::chrono::steady_clock::now();
  if (tty_) {
    if (now - last_draw_ < std::chrono::milliseconds(100) && done < total_) return;
    last_draw_ = now;
    draw(done, status, false);
  } else {
    const int tenth = static_cast<int>(10 * done / total_);
    if (tenth == last_tenth_ || tenth == 10) return;
    last_tenth_ = tenth;
    draw(done, status, false);
  }
}

void ProgressBar::finish(const std::string& status) {
  if (out_ != nullptr) draw(total_, status, true);
}

void ProgressBar::draw(int64_t done, const std::string& status, bool final_line) {
  constexpr int kWidth = 24;
  const double frac = std::clamp(static_cast<double>(done) / total_, 0.0, 1.0);
  const int fill = static_cast<int>(frac * kWidth);
  std::string bar(fill, '=');
  if (fill < kWidth) bar += '>' + std::string(kWidth - fill - 1, ' ');
  const double t = elapsed_seconds();
  const double eta = frac > 0 ? t / frac - t : 0;
  std::fprintf(out_, "%s%s [%s] %3d%% %s | %.1fs%s%s", tty_ ? "\r\033[K" : "", label_.c_str(),
               bar.c_str(), static_cast<int>(frac * 100), status.c_str(), t,
               final_line ? "" : (" eta " + std::to_string(static_cast<int>(eta)) + "s").c_str(),
               (final_line || !tty_) ? "\n" : "");
  std::fflush(out_);
}

}  // namespace roctomap
