#include "data/point_cloud_parse.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <string_view>

#include "data/types.hpp"

namespace roctomap::data {
namespace {

constexpr uint64_t kMaxPoints = uint64_t{1} << 32;
constexpr uint64_t kMaxCount = 4096;   // values of one PCD field per point
constexpr size_t kMaxFields = 256;

enum class Kind { kSigned, kUnsigned, kFloat };

struct Scalar {
  Kind kind = Kind::kFloat;
  int size = 4;  // bytes
};

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw DataError(path, "cannot open point cloud file");
  std::string bytes{std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  if (f.bad()) throw DataError(path, "cannot read point cloud file");
  return bytes;
}

// One value at p (size bytes, swapped for big-endian files) as double.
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

// A label value as uint32 (int32 -1 is 0xFFFFFFFF); false outside
// [-2^31, 2^32) or not an integer.
bool label_of(double v, uint32_t* out) {
  if (!(v >= -2147483648.0 && v < 4294967296.0) || v != std::floor(v)) return false;
  *out = v < 0 ? static_cast<uint32_t>(static_cast<int32_t>(v)) : static_cast<uint32_t>(v);
  return true;
}

// An ASCII token as double: floats (nan and inf included) or integers.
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

// Reads lines from a byte buffer.
struct Lines {
  const std::string& bytes;
  size_t pos = 0;
  bool next(std::string_view* line) {
    if (pos >= bytes.size()) return false;
    size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) end = bytes.size();
    *line = std::string_view(bytes).substr(pos, end - pos);
    if (!line->empty() && line->back() == '\r') line->remove_suffix(1);
    pos = end + 1;
    return true;
  }
};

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

// Where the fields we read sit among a point's values; -1 absent.
struct Wanted {
  int x = -1, y = -1, z = -1, intensity = -1, label = -1;
  void take(const std::string& path, std::string_view name, int index, uint64_t count) {
    int* slot = name == "x" ? &x : name == "y" ? &y : name == "z" ? &z : name == "intensity" ? &intensity
                : name == "label" ? &label : nullptr;
    if (!slot) return;
    if (*slot >= 0) throw DataError(path, "field '" + std::string(name) + "' appears twice");
    if (count != 1) throw DataError(path, "field '" + std::string(name) + "' has " + std::to_string(count) + " values per point, not 1");
    *slot = index;
  }
  void require_xyz(const std::string& path) const {
    if (x < 0 || y < 0 || z < 0) throw DataError(path, "point cloud has no x, y, z fields");
  }
};

// Appends one point's values: v[field index] for the wanted fields.
struct Sink {
  const std::string& path;
  ParsedCloud& cloud;
  const Wanted& w;
  void reserve(uint64_t n) {
    cloud.xyz.reserve(3 * n);
    if (w.intensity >= 0) cloud.intensity.reserve(n);
    if (w.label >= 0) cloud.label.reserve(n);
  }
  template <class Get>
  void add(Get&& get) {
    const size_t i = cloud.points++;
    cloud.xyz.insert(cloud.xyz.end(), {static_cast<float>(get(w.x)), static_cast<float>(get(w.y)),
                                       static_cast<float>(get(w.z))});
    if (w.intensity >= 0) cloud.intensity.push_back(static_cast<float>(get(w.intensity)));
    if (w.label >= 0) {
      uint32_t l;
      if (!label_of(get(w.label), &l))
        throw DataError(path, "the label of point " + std::to_string(i) + " is not a 32-bit integer");
      cloud.label.push_back(l);
    }
  }
};

// ---------------------------------------------------------------- PCD

struct PcdField {
  std::string name;
  Scalar type;
  uint64_t count = 1;
  size_t offset = 0;  // within the point record (binary) / first value index (ascii)
};

}  // namespace

bool lzf_decompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size) {
  const uint8_t* ip = in;
  const uint8_t* const in_end = in + in_size;
  uint8_t* op = out;
  uint8_t* const out_end = out + out_size;
  while (ip < in_end) {
    const unsigned ctrl = *ip++;
    if (ctrl < 32) {  // a run of ctrl + 1 literal bytes
      const size_t len = ctrl + 1;
      if (static_cast<size_t>(in_end - ip) < len || static_cast<size_t>(out_end - op) < len) return false;
      std::memcpy(op, ip, len);
      op += len;
      ip += len;
    } else {  // a back reference
      size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_end) return false;
        len += *ip++;
      }
      if (ip >= in_end) return false;
      const size_t back = ((ctrl & 0x1f) << 8) + *ip++ + 1;
      len += 2;
      if (static_cast<size_t>(op - out) < back || static_cast<size_t>(out_end - op) < len) return false;
      const uint8_t* ref = op - back;
      for (size_t k = 0; k < len; ++k) *op++ = *ref++;  // may overlap: byte by byte
    }
  }
  return op == out_end;
}

ParsedCloud parse_pcd(const std::string& path) {
  const std::string bytes = read_file(path);
  Lines lines{bytes};
  std::vector<std::string_view> names, sizes, types, counts;
  uint64_t width = 0, height = 1, points_claimed = 0;
  bool have_width = false, have_points = false;
  std::string data;
  std::string_view line;
  while (data.empty()) {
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
    if (key == "FIELDS" || key == "COLUMNS") names = vals;
    else if (key == "SIZE") sizes = vals;
    else if (key == "TYPE") types = vals;
    else if (key == "COUNT") counts = vals;
    else if (key == "WIDTH") { one_number(&width); have_width = true; }
    else if (key == "HEIGHT") one_number(&height);
    else if (key == "POINTS") { one_number(&points_claimed); have_points = true; }
    else if (key == "DATA") {
      if (vals.size() != 1) throw DataError(path, "corrupt PCD file: DATA needs one value");
      data = std::string(vals[0]);
    } else {
      throw DataError(path, "corrupt PCD file: unexpected header line '" + clip(line) + "'");
    }
  }
  if (data != "ascii" && data != "binary" && data != "binary_compressed")
    throw DataError(path, "corrupt PCD file: unknown DATA '" + clip(data) + "'");
  if (names.empty()) throw DataError(path, "corrupt PCD file: no FIELDS line");
  if (names.size() > kMaxFields) throw DataError(path, "corrupt PCD file: more than 256 fields");
  if (sizes.size() != names.size() || types.size() != names.size() || (!counts.empty() && counts.size() != names.size()))
    throw DataError(path, "corrupt PCD file: SIZE, TYPE and COUNT need one entry per field");
  if (!have_width) throw DataError(path, "corrupt PCD file: no WIDTH line");
  const uint64_t n = width * height;
  if ((height != 0 && width > kMaxPoints / height) || n > kMaxPoints)
    throw DataError(path, "point cloud claims more than 2^32 points");
  if (have_points && points_claimed != n)
    throw DataError(path, "corrupt PCD file: POINTS " + std::to_string(points_claimed) + " is not WIDTH x HEIGHT (" +
                              std::to_string(n) + ")");

  std::vector<PcdField> fields(names.size());
  Wanted w;
  size_t step = 0, values = 0;
  for (size_t k = 0; k < names.size(); ++k) {
    PcdField& f = fields[k];
    f.name = std::string(names[k]);
    uint64_t size = 0;
    if (!parse_u64(sizes[k], &size) || (size != 1 && size != 2 && size != 4 && size != 8))
      throw DataError(path, "corrupt PCD file: field '" + clip(f.name) + "' has size '" + clip(sizes[k]) + "'");
    f.type.size = static_cast<int>(size);
    if (types[k] == "F" && (size == 4 || size == 8)) f.type.kind = Kind::kFloat;
    else if (types[k] == "I") f.type.kind = Kind::kSigned;
    else if (types[k] == "U") f.type.kind = Kind::kUnsigned;
    else throw DataError(path, "corrupt PCD file: field '" + clip(f.name) + "' has type '" + clip(types[k]) + "' of size " + std::to_string(size));
    if (!counts.empty() && (!parse_u64(counts[k], &f.count) || f.count < 1 || f.count > kMaxCount))
      throw DataError(path, "corrupt PCD file: field '" + clip(f.name) + "' has COUNT '" + clip(counts[k]) + "'");
    w.take(path, f.name, static_cast<int>(k), f.count);
    f.offset = data == "ascii" ? values : step;
    step += size * f.count;
    values += f.count;
  }
  w.require_xyz(path);

  ParsedCloud cloud;
  Sink sink{path, cloud, w};
  const size_t start = std::min(lines.pos, bytes.size());
  const auto* body = reinterpret_cast<const uint8_t*>(bytes.data()) + start;
  const size_t body_size = bytes.size() - start;
  if (data == "binary") {
    if (body_size / step < n)
      throw DataError(path, "corrupt PCD file: binary data shorter than " + std::to_string(n) + " points");
    sink.reserve(n);
    for (uint64_t i = 0; i < n; ++i) {
      const uint8_t* rec = body + i * step;
      sink.add([&](int k) { return value_at(rec + fields[k].offset, fields[k].type, false); });
    }
  } else if (data == "binary_compressed") {
    if (n == 0) return cloud;
    if (body_size < 8) throw DataError(path, "corrupt PCD file: compressed data has no size header");
    uint32_t packed = 0, unpacked = 0;
    std::memcpy(&packed, body, 4);
    std::memcpy(&unpacked, body + 4, 4);
    if (packed > body_size - 8) throw DataError(path, "corrupt PCD file: compressed data shorter than its size header");
    if (uint64_t{unpacked} != n * step)
      throw DataError(path, "corrupt PCD file: compressed data unpacks to " + std::to_string(unpacked) +
                                " bytes, not " + std::to_string(n) + " points of " + std::to_string(step));
    if (uint64_t{unpacked} > 100 * uint64_t{packed} + 64)  // LZF expands at most 88 times
      throw DataError(path, "corrupt PCD file: compressed data too short for its size");
    std::vector<uint8_t> soa(unpacked);
    if (!lzf_decompress(body + 8, packed, soa.data(), soa.size()))
      throw DataError(path, "corrupt PCD file: compressed data do not decompress");
    // Field by field: each field's values of all points, one block after the other.
    std::vector<size_t> block(fields.size());
    for (size_t k = 0, at = 0; k < fields.size(); ++k) {
      block[k] = at;
      at += n * fields[k].type.size * fields[k].count;
    }
    sink.reserve(n);
    for (uint64_t i = 0; i < n; ++i)
      sink.add([&](int k) {
        return value_at(soa.data() + block[k] + i * fields[k].type.size * fields[k].count, fields[k].type, false);
      });
  } else {
    // ascii: one point per line, its values separated by spaces.
    sink.reserve(std::min<uint64_t>(n, body_size / (2 * values)));
    std::vector<std::string_view> tok;
    for (uint64_t i = 0; i < n;) {
      if (!lines.next(&line))
        throw DataError(path, "corrupt PCD file: ascii data hold " + std::to_string(i) + " of " + std::to_string(n) + " points");
      tok = split(line);
      if (tok.empty()) continue;
      if (tok.size() != values)
        throw DataError(path, "corrupt PCD file: point " + std::to_string(i) + " has " + std::to_string(tok.size()) +
                                  " values, not " + std::to_string(values));
      sink.add([&](int k) {
        double v;
        if (!parse_token(tok[fields[k].offset], fields[k].type.kind, &v))
          throw DataError(path, "corrupt PCD file: point " + std::to_string(i) + " has the value '" +
                                    clip(tok[fields[k].offset]) + "' for field '" + fields[k].name + "'");
        return v;
      });
      ++i;
    }
  }
  return cloud;
}

// ---------------------------------------------------------------- PLY

namespace {

struct PlyProperty {
  std::string name;
  Scalar type;
  bool list = false;
  Scalar count_type;  // of a list
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> props;
};

bool ply_scalar(std::string_view t, Scalar* s) {
  static const std::pair<std::string_view, Scalar> kTypes[] = {
      {"char", {Kind::kSigned, 1}},    {"int8", {Kind::kSigned, 1}},     {"uchar", {Kind::kUnsigned, 1}},
      {"uint8", {Kind::kUnsigned, 1}}, {"short", {Kind::kSigned, 2}},    {"int16", {Kind::kSigned, 2}},
      {"ushort", {Kind::kUnsigned, 2}}, {"uint16", {Kind::kUnsigned, 2}}, {"int", {Kind::kSigned, 4}},
      {"int32", {Kind::kSigned, 4}},   {"uint", {Kind::kUnsigned, 4}},   {"uint32", {Kind::kUnsigned, 4}},
      {"float", {Kind::kFloat, 4}},    {"float32", {Kind::kFloat, 4}},   {"double", {Kind::kFloat, 8}},
      {"float64", {Kind::kFloat, 8}}};
  for (const auto& [name, type] : kTypes)
    if (name == t) { *s = type; return true; }
  return false;
}

// Walks a PLY body: binary (bytes) or ascii (tokens), with bounds checks.
struct PlyBody {
  const std::string& path;
  const uint8_t* p;
  const uint8_t* end;
  bool ascii, swap;
  std::string_view text;  // ascii
  size_t tpos = 0;

  std::string_view token(const char* what) {
    while (tpos < text.size() && std::isspace(static_cast<unsigned char>(text[tpos]))) ++tpos;
    const size_t b = tpos;
    while (tpos < text.size() && !std::isspace(static_cast<unsigned char>(text[tpos]))) ++tpos;
    if (tpos == b) throw DataError(path, std::string("corrupt PLY file: data end early (reading ") + what + ")");
    return text.substr(b, tpos - b);
  }
  double scalar(Scalar t, const std::string& name) {
    if (ascii) {
      const std::string_view tok = token(name.c_str());
      double v;
      if (!parse_token(tok, t.kind, &v))
        throw DataError(path, "corrupt PLY file: value '" + clip(tok) + "' of property '" + clip(name) + "' is not a number of its type");
      return v;
    }
    if (end - p < t.size) throw DataError(path, "corrupt PLY file: data end early (reading " + clip(name) + ")");
    const double v = value_at(p, t, swap);
    p += t.size;
    return v;
  }
  // Skips (or reads, into v) one instance of the element.
  void instance(const PlyElement& e, std::vector<double>* v) {
    for (size_t k = 0; k < e.props.size(); ++k) {
      const PlyProperty& pr = e.props[k];
      if (!pr.list) {
        const double x = scalar(pr.type, pr.name);
        if (v) (*v)[k] = x;
        continue;
      }
      const double c = scalar(pr.count_type, pr.name);
      if (!(c >= 0 && c <= 1e9)) throw DataError(path, "corrupt PLY file: list '" + clip(pr.name) + "' has a bad length");
      if (!ascii) {
        const uint64_t skip = static_cast<uint64_t>(c) * pr.type.size;
        if (static_cast<uint64_t>(end - p) < skip) throw DataError(path, "corrupt PLY file: data end early (list " + clip(pr.name) + ")");
        p += skip;
      } else {
        for (uint64_t i = 0; i < static_cast<uint64_t>(c); ++i) (void)token(pr.name.c_str());
      }
    }
  }
};

}  // namespace

ParsedCloud parse_ply(const std::string& path) {
  const std::string bytes = read_file(path);
  Lines lines{bytes};
  std::string_view line;
  if (!lines.next(&line) || line != "ply") throw DataError(path, "corrupt PLY file: no 'ply' first line (not PLY)");
  std::string format;
  std::vector<PlyElement> elements;
  for (bool done = false; !done;) {
    if (!lines.next(&line)) throw DataError(path, "corrupt PLY file: header has no end_header line");
    const std::vector<std::string_view> tok = split(line);
    if (tok.empty()) continue;
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "end_header") {
      done = true;
    } else if (tok[0] == "format") {
      if (tok.size() != 3 || tok[2] != "1.0") throw DataError(path, "corrupt PLY file: unsupported format line '" + clip(line) + "'");
      format = std::string(tok[1]);
    } else if (tok[0] == "element") {
      PlyElement e;
      if (tok.size() != 3 || !parse_u64(tok[2], &e.count) || e.count > kMaxPoints)
        throw DataError(path, "corrupt PLY file: bad element line '" + clip(line) + "'");
      e.name = std::string(tok[1]);
      elements.push_back(std::move(e));
    } else if (tok[0] == "property") {
      if (elements.empty()) throw DataError(path, "corrupt PLY file: property before any element");
      PlyProperty pr;
      bool ok;
      if (tok.size() == 5 && tok[1] == "list") {
        pr.list = true;
        ok = ply_scalar(tok[2], &pr.count_type) && pr.count_type.kind != Kind::kFloat && ply_scalar(tok[3], &pr.type);
        pr.name = std::string(tok[4]);
      } else {
        ok = tok.size() == 3 && ply_scalar(tok[1], &pr.type);
        if (ok) pr.name = std::string(tok[2]);
      }
      if (!ok) throw DataError(path, "corrupt PLY file: bad property line '" + clip(line) + "'");
      if (elements.back().props.size() >= kMaxFields) throw DataError(path, "corrupt PLY file: element with more than 256 properties");
      elements.back().props.push_back(std::move(pr));
    } else {
      throw DataError(path, "corrupt PLY file: unexpected header line '" + clip(line) + "'");
    }
  }
  if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
    throw DataError(path, format.empty() ? std::string("corrupt PLY file: header has no format line")
                                         : "corrupt PLY file: unsupported format '" + clip(format) + "'");

  int vertex = -1;
  for (size_t i = 0; i < elements.size(); ++i) {
    if (elements[i].props.empty() && elements[i].count > 0)
      throw DataError(path, "corrupt PLY file: element '" + clip(elements[i].name) + "' has no properties");
    if (elements[i].name == "vertex") {
      if (vertex >= 0) throw DataError(path, "corrupt PLY file: two vertex elements");
      vertex = static_cast<int>(i);
    }
  }
  if (vertex < 0) throw DataError(path, "corrupt PLY file: no vertex element");
  const PlyElement& ve = elements[vertex];
  Wanted w;
  bool has_list = false;
  size_t stride = 0;
  for (size_t k = 0; k < ve.props.size(); ++k) {
    const PlyProperty& pr = ve.props[k];
    has_list |= pr.list;
    stride += pr.type.size;
    if (pr.list) {
      if (pr.name == "x" || pr.name == "y" || pr.name == "z" || pr.name == "intensity" || pr.name == "label")
        throw DataError(path, "corrupt PLY file: vertex property '" + pr.name + "' is a list");
      continue;
    }
    w.take(path, pr.name, static_cast<int>(k), 1);
  }
  w.require_xyz(path);
  if (w.label >= 0 && ve.props[w.label].type.kind == Kind::kFloat)
    throw DataError(path, "corrupt PLY file: vertex property 'label' is not an integer type");

  const size_t start = std::min(lines.pos, bytes.size());
  const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
  PlyBody body{path, data + start, data + bytes.size(), format == "ascii", format == "binary_big_endian",
               std::string_view(bytes).substr(start)};
  for (int i = 0; i < vertex; ++i)
    for (uint64_t j = 0; j < elements[i].count; ++j) body.instance(elements[i], nullptr);

  ParsedCloud cloud;
  Sink sink{path, cloud, w};
  const uint64_t n = ve.count;
  if (!body.ascii && !has_list) {
    if (static_cast<uint64_t>(body.end - body.p) / stride < n)
      throw DataError(path, "corrupt PLY file: data shorter than " + std::to_string(n) + " vertices of " + std::to_string(stride) + " bytes");
    std::vector<size_t> offset(ve.props.size());
    for (size_t k = 0, at = 0; k < ve.props.size(); ++k) {
      offset[k] = at;
      at += ve.props[k].type.size;
    }
    sink.reserve(n);
    for (uint64_t i = 0; i < n; ++i) {
      const uint8_t* rec = body.p + i * stride;
      sink.add([&](int k) { return value_at(rec + offset[k], ve.props[k].type, body.swap); });
    }
    return cloud;
  }
  // ascii, or lists among the vertex properties: instance by instance. Each
  // takes at least one byte (two in ascii), which bounds the reservation.
  const uint64_t left = body.ascii ? (body.text.size() - body.tpos) / 2 : static_cast<uint64_t>(body.end - body.p);
  sink.reserve(std::min(n, left / ve.props.size()));
  std::vector<double> v(ve.props.size());
  for (uint64_t i = 0; i < n; ++i) {
    body.instance(ve, &v);
    sink.add([&](int k) { return v[k]; });
  }
  return cloud;
}

}  // namespace roctomap::data
