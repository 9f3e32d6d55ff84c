// Our strict PCD reader (v0.7: DATA ascii, binary and binary_compressed):
// the header, the fields' layout, then the body in its encoding.
#include <algorithm>
#include <cstring>

#include "data/cloud_parse_util.hpp"
#include "data/lzf.hpp"

namespace roctomap::data {
namespace {

using namespace cloud_parse;

// The header up to its DATA line (views into the file's bytes).
struct PcdHeader {
  std::vector<std::string_view> names, sizes, types, counts;
  std::string data;  // ascii, binary or binary_compressed
  uint64_t n = 0;    // points: WIDTH x HEIGHT
};

PcdHeader read_pcd_header(const std::string& path, Lines& lines) {
  PcdHeader h;
  uint64_t width = 0, height = 1, points_claimed = 0;
  bool have_width = false, have_points = false;
  std::string_view line;
  while (h.data.empty()) {
    if (!lines.next(&line)) throw DataError(path, "corrupt PCD file: no DATA line");
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string_view> tok = split(line);
    if (tok.empty()) continue;
    const std::string_view key = tok[0];
    const std::vector<std::string_view> vals(tok.begin() + 1, tok.end());
    auto one_number = [&](uint64_t* out) {
      if (vals.size() != 1 || !parse_u64(vals[0], out))
        throw DataError(path, "corrupt PCD file: " + std::string(key) + " is not one number");
    };
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS" || key == "COLUMNS") h.names = vals;
    else if (key == "SIZE") h.sizes = vals;
    else if (key == "TYPE") h.types = vals;
    else if (key == "COUNT") h.counts = vals;
    else if (key == "WIDTH") { one_number(&width); have_width = true; }
    else if (key == "HEIGHT") one_number(&height);
    else if (key == "POINTS") { one_number(&points_claimed); have_points = true; }
    else if (key == "DATA") {
      if (vals.size() != 1) throw DataError(path, "corrupt PCD file: DATA needs one value");
      h.data = std::string(vals[0]);
    } else {
      throw DataError(path, "corrupt PCD file: unexpected header line '" + clip(line) + "'");
    }
  }
  if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
    throw DataError(path, "corrupt PCD file: unknown DATA '" + clip(h.data) + "'");
  if (h.names.empty()) throw DataError(path, "corrupt PCD file: no FIELDS line");
  if (h.names.size() > kMaxFields) throw DataError(path, "corrupt PCD file: more than 256 fields");
  if (h.sizes.size() != h.names.size() || h.types.size() != h.names.size() ||
      (!h.counts.empty() && h.counts.size() != h.names.size()))
    throw DataError(path, "corrupt PCD file: SIZE, TYPE and COUNT need one entry per field");
  if (!have_width) throw DataError(path, "corrupt PCD file: no WIDTH line");
  h.n = width * height;
  if ((height != 0 && width > kMaxPoints / height) || h.n > kMaxPoints)
    throw DataError(path, "point cloud claims more than 2^32 points");
  if (have_points && points_claimed != h.n)
    throw DataError(path, "corrupt PCD file: POINTS " + std::to_string(points_claimed) + " is not WIDTH x HEIGHT (" +
                              std::to_string(h.n) + ")");
  return h;
}

struct PcdField {
  std::string name;
  Scalar type;
  uint64_t count = 1;
  size_t offset = 0;  // within the point record (binary) / first value index (ascii)
};

// The fields, where the wanted ones sit, and the size of a point.
struct PcdLayout {
  std::vector<PcdField> fields;
  Wanted w;
  size_t step = 0;    // bytes per point (binary)
  size_t values = 0;  // values per point (ascii)
};

PcdLayout pcd_layout(const std::string& path, const PcdHeader& h) {
  PcdLayout l;
  l.fields.resize(h.names.size());
  for (size_t k = 0; k < h.names.size(); ++k) {
    PcdField& f = l.fields[k];
    f.name = std::string(h.names[k]);
    uint64_t size = 0;
    if (!parse_u64(h.sizes[k], &size) || (size != 1 && size != 2 && size != 4 && size != 8))
      throw DataError(path, "corrupt PCD file: field '" + clip(f.name) + "' has size '" + clip(h.sizes[k]) + "'");
    f.type.size = static_cast<int>(size);
    if (h.types[k] == "F" && (size == 4 || size == 8)) f.type.kind = Kind::kFloat;
    else if (h.types[k] == "I") f.type.kind = Kind::kSigned;
    else if (h.types[k] == "U") f.type.kind = Kind::kUnsigned;
    else throw DataError(path, "corrupt PCD file: field '" + clip(f.name) + "' has type '" + clip(h.types[k]) + "' of size " + std::to_string(size));
    if (!h.counts.empty() && (!parse_u64(h.counts[k], &f.count) || f.count < 1 || f.count > kMaxCount))
      throw DataError(path, "corrupt PCD file: field '" + clip(f.name) + "' has COUNT '" + clip(h.counts[k]) + "'");
    l.w.take(path, f.name, static_cast<int>(k), f.count);
    f.offset = h.data == "ascii" ? l.values : l.step;
    l.step += size * f.count;
    l.values += f.count;
  }
  l.w.require_xyz(path);
  return l;
}

// DATA binary: n records of `step` bytes.
void read_binary(const std::string& path, const uint8_t* body, size_t body_size, uint64_t n, const PcdLayout& l,
                 Sink& sink) {
  if (body_size / l.step < n)
    throw DataError(path, "corrupt PCD file: binary data shorter than " + std::to_string(n) + " points");
  sink.reserve(n);
  for (uint64_t i = 0; i < n; ++i) {
    const uint8_t* rec = body + i * l.step;
    sink.add([&](int k) { return value_at(rec + l.fields[k].offset, l.fields[k].type, false); });
  }
}

// DATA binary_compressed: packed and unpacked sizes (uint32 each), then the
// LZF data of the fields one after the other (each field's values of all points).
void read_compressed(const std::string& path, const uint8_t* body, size_t body_size, uint64_t n, const PcdLayout& l,
                     Sink& sink) {
  if (n == 0) return;
  if (body_size < 8) throw DataError(path, "corrupt PCD file: compressed data has no size header");
  uint32_t packed = 0, unpacked = 0;
  std::memcpy(&packed, body, 4);
  std::memcpy(&unpacked, body + 4, 4);
  if (packed > body_size - 8) throw DataError(path, "corrupt PCD file: compressed data shorter than its size header");
  if (uint64_t{unpacked} != n * l.step)
    throw DataError(path, "corrupt PCD file: compressed data unpacks to " + std::to_string(unpacked) +
                              " bytes, not " + std::to_string(n) + " points of " + std::to_string(l.step));
  if (uint64_t{unpacked} > 100 * uint64_t{packed} + 64)  // LZF expands at most 88 times
    throw DataError(path, "corrupt PCD file: compressed data too short for its size");
  std::vector<uint8_t> soa(unpacked);
  if (!lzf_decompress(body + 8, packed, soa.data(), soa.size()))
    throw DataError(path, "corrupt PCD file: compressed data do not decompress");
  std::vector<size_t> block(l.fields.size());
  for (size_t k = 0, at = 0; k < l.fields.size(); ++k) {
    block[k] = at;
    at += n * l.fields[k].type.size * l.fields[k].count;
  }
  sink.reserve(n);
  for (uint64_t i = 0; i < n; ++i)
    sink.add([&](int k) {
      return value_at(soa.data() + block[k] + i * l.fields[k].type.size * l.fields[k].count, l.fields[k].type, false);
    });
}

// DATA ascii: one point per line, its values separated by spaces.
void read_ascii(const std::string& path, Lines& lines, size_t body_size, uint64_t n, const PcdLayout& l, Sink& sink) {
  sink.reserve(std::min<uint64_t>(n, body_size / (2 * l.values)));
  std::vector<std::string_view> tok;
  std::string_view line;
  for (uint64_t i = 0; i < n;) {
    if (!lines.next(&line))
      throw DataError(path, "corrupt PCD file: ascii data hold " + std::to_string(i) + " of " + std::to_string(n) + " points");
    tok = split(line);
    if (tok.empty()) continue;
    if (tok.size() != l.values)
      throw DataError(path, "corrupt PCD file: point " + std::to_string(i) + " has " + std::to_string(tok.size()) +
                                " values, not " + std::to_string(l.values));
    sink.add([&](int k) {
      double v;
      if (!parse_token(tok[l.fields[k].offset], l.fields[k].type.kind, &v))
        throw DataError(path, "corrupt PCD file: point " + std::to_string(i) + " has the value '" +
                                  clip(tok[l.fields[k].offset]) + "' for field '" + l.fields[k].name + "'");
      return v;
    });
    ++i;
  }
}

}  // namespace

ParsedCloud parse_pcd(const std::string& path) {
  const std::string bytes = read_file(path);
  Lines lines{bytes};
  const PcdHeader header = read_pcd_header(path, lines);
  const PcdLayout layout = pcd_layout(path, header);
  ParsedCloud cloud;
  Sink sink{path, cloud, layout.w};
  const size_t start = std::min(lines.pos, bytes.size());
  const auto* body = reinterpret_cast<const uint8_t*>(bytes.data()) + start;
  const size_t body_size = bytes.size() - start;
  if (header.data == "binary") read_binary(path, body, body_size, header.n, layout, sink);
  else if (header.data == "binary_compressed") read_compressed(path, body, body_size, header.n, layout, sink);
  else read_ascii(path, lines, body_size, header.n, layout, sink);
  return cloud;
}

}  // namespace roctomap::data
