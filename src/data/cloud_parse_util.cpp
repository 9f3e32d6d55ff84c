#include "data/cloud_parse_util.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

namespace roctomap::data::cloud_parse {

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw DataError(path, "cannot open point cloud file");
  std::string bytes{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  if (f.bad()) throw DataError(path, "cannot read point cloud file");
  return bytes;
}

double value_at(const uint8_t* p, Scalar t, bool swap) {
  uint8_t b[8] = {};
  const int n = std::min(t.size, 8);
  for (int k = 0; k < n; ++k) b[k] = p[swap ? n - 1 - k : k];
  switch (t.kind) {
    case Kind::kFloat:
      if (t.size == 4) { float v; std::memcpy(&v, b, 4); return v; }
      else { double v; std::memcpy(&v, b, 8); return v; }
    case Kind::kSigned:
      switch (t.size) {
        case 1: { int8_t v; std::memcpy(&v, b, 1); return v; }
        case 2: { int16_t v; std::memcpy(&v, b, 2); return v; }
        case 4: { int32_t v; std::memcpy(&v, b, 4); return v; }
        default: { int64_t v; std::memcpy(&v, b, 8); return static_cast<double>(v); }
      }
    case Kind::kUnsigned:
      switch (t.size) {
        case 1: return b[0];
        case 2: { uint16_t v; std::memcpy(&v, b, 2); return v; }
        case 4: { uint32_t v; std::memcpy(&v, b, 4); return v; }
        default: { uint64_t v; std::memcpy(&v, b, 8); return static_cast<double>(v); }
      }
  }
  return 0;
}

bool label_of(double v, uint32_t* out) {
  if (!(v >= -2147483648.0 && v < 4294967296.0) || v != std::floor(v)) return false;
  *out = v < 0 ? static_cast<uint32_t>(static_cast<int32_t>(v)) : static_cast<uint32_t>(v);
  return true;
}

bool parse_token(std::string_view tok, Kind kind, double* out) {
  const char* b = tok.data();
  const char* e = b + tok.size();
  if (b != e && *b == '+') ++b;
  if (kind == Kind::kFloat) {
    auto [p, ec] = std::from_chars(b, e, *out);  // out of double's range: refused
    return ec == std::errc() && p == e;
  }
  if (kind == Kind::kSigned) {
    int64_t v;
    auto [p, ec] = std::from_chars(b, e, v);
    *out = static_cast<double>(v);
    return ec == std::errc() && p == e;
  }
  uint64_t v;
  auto [p, ec] = std::from_chars(b, e, v);
  *out = static_cast<double>(v);
  return ec == std::errc() && p == e;
}

bool Lines::next(std::string_view* line) {
  if (pos >= bytes.size()) return false;
  size_t end = bytes.find('\n', pos);
  if (end == std::string::npos) end = bytes.size();
  *line = std::string_view(bytes).substr(pos, end - pos);
  if (!line->empty() && line->back() == '\r') line->remove_suffix(1);
  pos = end + 1;
  return true;
}

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    const size_t j = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t') ++i;
    if (i > j) out.push_back(s.substr(j, i - j));
  }
  return out;
}

bool parse_u64(std::string_view s, uint64_t* out) {
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), *out);
  return ec == std::errc() && p == s.data() + s.size();
}

std::string clip(std::string_view s) { return std::string(s.substr(0, 40)); }

}  // namespace roctomap::data::cloud_parse
