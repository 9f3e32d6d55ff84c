#pragma once
// Lists of days (sequences) on the command line: "08-14" (a range, both
// ends included), "01,03,05", "01-03,07", or "all".
#include <string>
#include <vector>

namespace roctomap::data {

// The sequences of `spec` in order, each checked against `available` (the
// folders under ROOT/sequences). Numbers are matched by value, so "8-14"
// names "08".."14" when that is how the folders are spelled.
// std::invalid_argument naming the spec for a malformed spec, a reversed
// range, a day that is not available, or an empty list.
std::vector<std::string> parse_day_list(const std::string& spec, const std::vector<std::string>& available);

}  // namespace roctomap::data
