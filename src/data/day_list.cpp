#include "data/day_list.hpp"

#include <charconv>
#include <stdexcept>

namespace roctomap::data {
namespace {

bool parse_int(const std::string& s, long* out) {
  if (s.empty() || s.size() > 9) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && p == s.data() + s.size() && *out >= 0;
}

// The available sequence whose name is the number n, or "".
std::string find_day(long n, const std::vector<std::string>& available) {
  for (const std::string& a : available) {
    long v = 0;
    if (parse_int(a, &v) && v == n) return a;
  }
  return "";
}

}  // namespace

std::vector<std::string> parse_day_list(const std::string& spec, const std::vector<std::string>& available) {
  const auto fail = [&](const std::string& why) {
    return std::invalid_argument("day list '" + spec + "': " + why);
  };
  if (spec == "all") {
    if (available.empty()) throw fail("no sequences available");
    return available;
  }
  std::vector<std::string> days;
  size_t start = 0;
  while (start <= spec.size()) {
    const size_t comma = spec.find(',', start);
    const std::string item = spec.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const size_t dash = item.find('-');
    long lo = 0, hi = 0;
    if (dash == std::string::npos) {
      if (!parse_int(item, &lo)) throw fail("'" + item + "' is not a day number or range");
      hi = lo;
    } else if (!parse_int(item.substr(0, dash), &lo) || !parse_int(item.substr(dash + 1), &hi)) {
      throw fail("'" + item + "' is not a range like 08-14");
    }
    if (hi < lo) throw fail("range '" + item + "' is reversed");
    for (long n = lo; n <= hi; ++n) {
      const std::string name = find_day(n, available);
      if (name.empty()) throw fail("day " + std::to_string(n) + " is not among the sequences");
      days.push_back(name);
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (days.empty()) throw fail("no days");
  return days;
}

}  // namespace roctomap::data
