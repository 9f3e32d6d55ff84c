#include "data/tracklets.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace roctomap::data {
namespace {

// An XML element: its name, its text (concatenated) and its child elements.
struct Element {
  std::string name;
  std::string text;
  std::vector<Element> children;
  size_t offset = 0;  // of its '<', for messages
};

// Recursive-descent parser of the XML subset boost::serialization writes.
class XmlParser {
 public:
  XmlParser(const std::string& src, const std::string& path) : s_(src), path_(path) {}

  Element document() {
    skip_misc();
    if (!at("<")) fail("expected the root element");
    Element root = element();
    skip_misc();
    if (pos_ != s_.size()) fail("content after the root element");
    return root;
  }

  [[noreturn]] void fail(const std::string& what, size_t at_offset = std::string::npos) const {
    throw DataError(path_, "malformed XML at line " + std::to_string(line_of(at_offset == std::string::npos ? pos_ : at_offset)) +
                               ": " + what);
  }
  size_t line_of(size_t offset) const {
    size_t line = 1;
    for (size_t i = 0; i < offset && i < s_.size(); ++i) line += s_[i] == '\n';
    return line;
  }

 private:
  bool at(const char* lit) const { return s_.compare(pos_, std::char_traits<char>::length(lit), lit) == 0; }
  void skip_ws() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  void skip_past(const char* end, const char* what) {
    const size_t e = s_.find(end, pos_);
    if (e == std::string::npos) fail(std::string("unterminated ") + what);
    pos_ = e + std::char_traits<char>::length(end);
  }
  // Whitespace, comments, <?...?> and <!DOCTYPE ...> between elements.
  void skip_misc() {
    for (;;) {
      skip_ws();
      if (at("<?")) skip_past("?>", "processing instruction");
      else if (at("<!--")) skip_past("-->", "comment");
      else if (at("<!")) skip_past(">", "declaration");
      else return;
    }
  }
  std::string name() {
    const size_t b = pos_;
    while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_' ||
                                s_[pos_] == ':' || s_[pos_] == '-' || s_[pos_] == '.'))
      ++pos_;
    if (pos_ == b) fail("expected an element name");
    return s_.substr(b, pos_ - b);
  }
  void text(std::string& out) {
    while (pos_ < s_.size() && s_[pos_] != '<') {
      if (s_[pos_] == '&') {
        static const std::pair<const char*, char> entities[] = {
            {"&lt;", '<'}, {"&gt;", '>'}, {"&amp;", '&'}, {"&quot;", '"'}, {"&apos;", '\''}};
        bool known = false;
        for (const auto& [ent, c] : entities)
          if (at(ent)) {
            out += c;
            pos_ += std::char_traits<char>::length(ent);
            known = true;
            break;
          }
        if (!known) fail("unknown entity");
      } else {
        out += s_[pos_++];
      }
    }
  }
  Element element() {
    Element el;
    el.offset = pos_;
    ++pos_;  // '<'
    el.name = name();
    // Attributes: skipped, but quoted values may hold '>'.
    for (;;) {
      if (pos_ >= s_.size()) fail("unterminated start tag <" + el.name + ">", el.offset);
      const char c = s_[pos_];
      if (c == '"' || c == '\'') {
        const size_t e = s_.find(c, pos_ + 1);
        if (e == std::string::npos) fail("unterminated attribute value", el.offset);
        pos_ = e + 1;
      } else if (at("/>")) {
        pos_ += 2;
        return el;
      } else if (c == '>') {
        ++pos_;
        break;
      } else if (c == '<') {
        fail("'<' inside the start tag <" + el.name + ">");
      } else {
        ++pos_;
      }
    }
    // Content up to the matching end tag.
    for (;;) {
      if (pos_ >= s_.size()) fail("element <" + el.name + "> is never closed", el.offset);
      if (at("</")) {
        pos_ += 2;
        const std::string end = name();
        if (end != el.name) fail("</" + end + "> closes <" + el.name + "> (opened at line " + std::to_string(line_of(el.offset)) + ")");
        skip_ws();
        if (!at(">")) fail("expected '>' after </" + end);
        ++pos_;
        return el;
      }
      if (at("<!--")) skip_past("-->", "comment");
      else if (at("<![CDATA[")) {
        pos_ += 9;
        const size_t e = s_.find("]]>", pos_);
        if (e == std::string::npos) fail("unterminated CDATA");
        el.text += s_.substr(pos_, e - pos_);
        pos_ = e + 3;
      } else if (at("<?")) skip_past("?>", "processing instruction");
      else if (at("<")) el.children.push_back(element());
      else text(el.text);
    }
  }

  const std::string& s_;
  const std::string& path_;
  size_t pos_ = 0;
};

// Field access with messages that say where.
class Reader {
 public:
  Reader(const XmlParser& p, const std::string& path) : p_(p), path_(path) {}
  const Element& child(const Element& el, const std::string& name, const std::string& where) const {
    for (const Element& c : el.children)
      if (c.name == name) return c;
    throw DataError(path_, where + " (line " + std::to_string(p_.line_of(el.offset)) + "): missing <" + name + ">");
  }
  double number(const Element& el, const std::string& name, const std::string& where) const {
    const Element& c = child(el, name, where);
    const std::string t = trim(c.text);
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || *end != '\0' || !std::isfinite(v))
      throw DataError(path_, where + " (line " + std::to_string(p_.line_of(c.offset)) + "): <" + name + "> '" + t +
                                 "' is not a finite number");
    return v;
  }
  int integer(const Element& el, const std::string& name, const std::string& where) const {
    const double v = number(el, name, where);
    if (v != std::floor(v) || std::abs(v) > 1e9)
      throw DataError(path_, where + ": <" + name + "> is not an integer");
    return static_cast<int>(v);
  }
  // The <item> children, checked against <count>.
  std::vector<const Element*> items(const Element& el, const std::string& where) const {
    std::vector<const Element*> out;
    for (const Element& c : el.children)
      if (c.name == "item") out.push_back(&c);
    const int count = integer(el, "count", where);
    if (count != static_cast<int>(out.size()))
      throw DataError(path_, where + ": <count> is " + std::to_string(count) + " but there are " +
                                 std::to_string(out.size()) + " items");
    return out;
  }
  static std::string trim(const std::string& s) {
    const size_t b = s.find_first_not_of(" \t\r\n");
    if (b == std::string::npos) return "";
    return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
  }

 private:
  const XmlParser& p_;
  const std::string& path_;
};

}  // namespace

std::vector<Tracklet> read_tracklets(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw DataError(path, "cannot open tracklet file");
  std::ostringstream ss;
  ss << f.rdbuf();
  const std::string src = ss.str();

  XmlParser parser(src, path);
  const Element root = parser.document();
  if (root.name != "boost_serialization") throw DataError(path, "root element is <" + root.name + ">, expected <boost_serialization>");
  const Reader rd(parser, path);
  const Element& list = rd.child(root, "tracklets", "boost_serialization");

  std::vector<Tracklet> tracklets;
  for (const Element* item : rd.items(list, "tracklets")) {
    const std::string where = "tracklet " + std::to_string(tracklets.size());
    Tracklet t;
    t.type = Reader::trim(rd.child(*item, "objectType", where).text);
    if (t.type.empty()) throw DataError(path, where + ": empty <objectType>");
    t.h = rd.number(*item, "h", where);
    t.w = rd.number(*item, "w", where);
    t.l = rd.number(*item, "l", where);
    if (t.h <= 0 || t.w <= 0 || t.l <= 0) throw DataError(path, where + ": box size must be positive");
    t.first_frame = rd.integer(*item, "first_frame", where);
    if (t.first_frame < 0) throw DataError(path, where + ": negative <first_frame>");
    const Element& poses = rd.child(*item, "poses", where);
    for (const Element* p : rd.items(poses, where + " poses")) {
      const std::string pw = where + " pose " + std::to_string(t.poses.size());
      t.poses.push_back({rd.number(*p, "tx", pw), rd.number(*p, "ty", pw), rd.number(*p, "tz", pw),
                         rd.number(*p, "rx", pw), rd.number(*p, "ry", pw), rd.number(*p, "rz", pw)});
    }
    tracklets.push_back(std::move(t));
  }
  return tracklets;
}

bool TrackletBox::contains(const Eigen::Vector3d& p) const {
  // Into the box frame: x along the length, y along the width.
  const Eigen::Vector3d d = p - center;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const double x = c * d.x() + s * d.y();
  const double y = -s * d.x() + c * d.y();
  return std::abs(x) <= 0.5 * l && std::abs(y) <= 0.5 * w && std::abs(d.z()) <= 0.5 * h;
}

std::vector<TrackletBox> boxes_at_frame(const std::vector<Tracklet>& tracklets, int frame) {
  std::vector<TrackletBox> boxes;
  for (size_t k = 0; k < tracklets.size(); ++k) {
    const Tracklet& t = tracklets[k];
    if (frame < t.first_frame || frame > t.last_frame()) continue;
    const TrackletPose& p = t.poses[static_cast<size_t>(frame - t.first_frame)];
    boxes.push_back({static_cast<int>(k), t.type, Eigen::Vector3d(p.tx, p.ty, p.tz + 0.5 * t.h), t.h, t.w, t.l, p.rz});
  }
  return boxes;
}

}  // namespace roctomap::data
