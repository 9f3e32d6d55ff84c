#include "mapping/mntd.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>

namespace roctomap::mapping {
namespace {

// Slack on the time rule: two timestamps with day offsets (~1e6 s) differ in
// their last bits, so t - t0 of a gap meant to be exactly MNTD can come out a
// few 1e-10 s above it. Scan times carry microseconds at best.
constexpr double kTimeSlack = 1e-6;

// Seconds per unit letter; 0 for an unknown letter.
double unit_seconds(char u) {
  switch (u) {
    case 's': return 1.0;
    case 'm': return 60.0;
    case 'h': return 3600.0;
    case 'd': return 86400.0;
    default: return 0.0;
  }
}

[[noreturn]] void bad(const std::string& text, const std::string& why) {
  throw std::invalid_argument("MNTD '" + text + "': " + why +
                              " (expected frames '100f', seconds '30s', minutes '5m', hours '2h', days '1d' or 'inf')");
}

// The shortest decimal text that reads back as exactly v.
std::string shortest(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

Mntd Mntd::parse(const std::string& text) {
  if (text == "inf") return infinite();
  if (text.size() < 2) bad(text, "too short");
  const char unit = text.back();
  const std::string number = text.substr(0, text.size() - 1);
  double v = 0;
  const auto r = std::from_chars(number.data(), number.data() + number.size(), v);
  if (r.ec != std::errc() || r.ptr != number.data() + number.size()) bad(text, "'" + number + "' is not a number");
  if (!std::isfinite(v)) bad(text, "not a finite number");
  if (v < 0) bad(text, "negative");
  if (unit == 'f') {
    if (v != std::floor(v) || v > 9007199254740992.0) bad(text, "frames must be a whole number");
    return frames(static_cast<int64_t>(v));
  }
  const double s = unit_seconds(unit);
  if (s == 0) bad(text, std::string("unknown unit '") + unit + "'");
  return seconds(v * s);
}

std::string Mntd::str() const {
  switch (unit) {
    case Unit::kInfinite: return "inf";
    case Unit::kFrames: return std::to_string(static_cast<int64_t>(value)) + "f";
    case Unit::kSeconds:
      // The largest unit that holds the value a whole number of times.
      for (const char u : {'d', 'h', 'm'}) {
        const double n = value / unit_seconds(u);
        if (value > 0 && n == std::floor(n) && n * unit_seconds(u) == value) return shortest(n) + u;
      }
      return shortest(value) + "s";
  }
  return "inf";
}

bool Mntd::keeps(int64_t f0, double t0, int64_t f, double t) const {
  switch (unit) {
    case Unit::kInfinite: return true;
    case Unit::kFrames: return static_cast<double>(f - f0 - 1) <= value;  // frames napped through
    case Unit::kSeconds: return t - t0 <= value + kTimeSlack;
  }
  return true;
}

}  // namespace roctomap::mapping
