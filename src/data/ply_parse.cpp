// Our strict PLY reader (format ascii, binary_little_endian and
// binary_big_endian): the header, then the vertex element's values, as a
// point cloud (parse_ply) or as a table of named properties
// (parse_ply_vertex_table).
#include <algorithm>
#include <cctype>

#include "data/cloud_parse_util.hpp"

namespace roctomap::data {
namespace {

using namespace cloud_parse;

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

// The header: format, elements in file order and which is the vertex element.
struct PlyHeader {
  std::string format;
  std::vector<PlyElement> elements;
  int vertex = -1;
  size_t body_start = 0;  // offset of the data in the file
};

PlyHeader read_ply_header(const std::string& path, const std::string& bytes) {
  Lines lines{bytes};
  std::string_view line;
  if (!lines.next(&line) || line != "ply") throw DataError(path, "corrupt PLY file: not a PLY file (no 'ply' first line)");
  PlyHeader h;
  std::string& format = h.format;
  std::vector<PlyElement>& elements = h.elements;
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

  int& vertex = h.vertex;
  for (size_t i = 0; i < elements.size(); ++i) {
    if (elements[i].props.empty() && elements[i].count > 0)
      throw DataError(path, "corrupt PLY file: element '" + clip(elements[i].name) + "' has no properties");
    if (elements[i].name == "vertex") {
      if (vertex >= 0) throw DataError(path, "corrupt PLY file: two vertex elements");
      vertex = static_cast<int>(i);
    }
  }
  if (vertex < 0) throw DataError(path, "corrupt PLY file: no vertex element");
  h.body_start = std::min(lines.pos, bytes.size());
  return h;
}

// Reads the vertex element after skipping the elements before it: reserve(m)
// once with a bound on the vertices present, then row(get) per vertex, get(k)
// being property k's value (lists: 0). Returns the bytes after the vertex
// element (binary; 0 for ascii).
template <class Reserve, class Row>
uint64_t read_vertices(const std::string& path, const std::string& bytes, const PlyHeader& h, Reserve&& reserve,
                       Row&& row) {
  const PlyElement& ve = h.elements[h.vertex];
  bool has_list = false;
  size_t stride = 0;
  for (const PlyProperty& pr : ve.props) {
    has_list |= pr.list;
    stride += pr.type.size;
  }
  const auto* data = reinterpret_cast<const uint8_t*>(bytes.data());
  PlyBody body{path, data + h.body_start, data + bytes.size(), h.format == "ascii", h.format == "binary_big_endian",
               std::string_view(bytes).substr(h.body_start)};
  for (int i = 0; i < h.vertex; ++i)
    for (uint64_t j = 0; j < h.elements[i].count; ++j) body.instance(h.elements[i], nullptr);

  const uint64_t n = ve.count;
  if (n == 0) return body.ascii ? 0 : static_cast<uint64_t>(body.end - body.p);
  if (!body.ascii && !has_list) {
    if (static_cast<uint64_t>(body.end - body.p) / stride < n)
      throw DataError(path, "corrupt PLY file: truncated: data shorter than " + std::to_string(n) + " vertices of " +
                                std::to_string(stride) + " bytes");
    std::vector<size_t> offset(ve.props.size());
    for (size_t k = 0, at = 0; k < ve.props.size(); ++k) {
      offset[k] = at;
      at += ve.props[k].type.size;
    }
    reserve(n);
    for (uint64_t i = 0; i < n; ++i) {
      const uint8_t* rec = body.p + i * stride;
      row([&](int k) { return value_at(rec + offset[k], ve.props[k].type, body.swap); });
    }
    return static_cast<uint64_t>(body.end - body.p) - n * stride;
  }
  // ascii, or lists among the vertex properties: instance by instance. Each
  // takes at least one byte (two in ascii), which bounds the reservation.
  const uint64_t left = body.ascii ? (body.text.size() - body.tpos) / 2 : static_cast<uint64_t>(body.end - body.p);
  reserve(std::min(n, left / ve.props.size()));
  std::vector<double> v(ve.props.size());
  for (uint64_t i = 0; i < n; ++i) {
    body.instance(ve, &v);
    row([&](int k) { return v[k]; });
  }
  return body.ascii ? 0 : static_cast<uint64_t>(body.end - body.p);
}

}  // namespace

ParsedCloud parse_ply(const std::string& path) {
  const std::string bytes = read_file(path);
  const PlyHeader h = read_ply_header(path, bytes);
  const PlyElement& ve = h.elements[h.vertex];
  Wanted w;
  for (size_t k = 0; k < ve.props.size(); ++k) {
    const PlyProperty& pr = ve.props[k];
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
  ParsedCloud cloud;
  Sink sink{path, cloud, w};
  read_vertices(path, bytes, h, [&](uint64_t m) { sink.reserve(m); }, [&](auto&& get) { sink.add(get); });
  return cloud;
}

int PlyVertexTable::find(std::string_view name) const {
  for (size_t k = 0; k < properties.size(); ++k)
    if (properties[k] == name) return static_cast<int>(k);
  return -1;
}

PlyVertexTable parse_ply_vertex_table(const std::string& path) {
  const std::string bytes = read_file(path);
  const PlyHeader h = read_ply_header(path, bytes);
  PlyVertexTable t;
  t.format = h.format;
  for (const PlyElement& e : h.elements) t.elements.push_back(e.name);
  const PlyElement& ve = h.elements[h.vertex];
  for (const PlyProperty& pr : ve.props) {
    t.properties.push_back(pr.name);
    t.has_list |= pr.list;
  }
  t.count = ve.count;
  const size_t k_props = ve.props.size();
  t.trailing_bytes = read_vertices(
      path, bytes, h, [&](uint64_t m) { t.values.reserve(m * k_props); },
      [&](auto&& get) {
        for (size_t k = 0; k < k_props; ++k) t.values.push_back(ve.props[k].list ? 0.0 : get(static_cast<int>(k)));
      });
  return t;
}

}  // namespace roctomap::data
