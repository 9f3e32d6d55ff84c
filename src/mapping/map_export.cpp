#include "mapping/map_export.hpp"

#include <octomap/ColorOcTree.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <unordered_set>

#include "data/point_cloud_parse.hpp"
#include "data/types.hpp"
#include "mapping/side_file.hpp"
#include "core/atomic_file.hpp"
#include "core/canvas.hpp"
#include "core/classes.hpp"

namespace roctomap::mapping {
namespace {

static_assert(std::endian::native == std::endian::little, "the PLY files are written as the memory layout");

// ------------------------------------------------------------------- PLY

constexpr const char* kProbNames[kNumClasses] = {"p_background", "p_car", "p_pedestrian", "p_cyclist"};

#pragma pack(push, 1)
struct PlyRecord {  // the written layout, 52 bytes
  float x, y, z;
  int32_t label;
  float p[kNumClasses];
  float occupancy;
  double last_time;
  int32_t last_frame;
  uint32_t observations;
};
#pragma pack(pop)
static_assert(sizeof(PlyRecord) == 52);

std::string ply_header(size_t n) {
  std::string h = "ply\nformat binary_little_endian 1.0\ncomment roctomap cells (resolution in the .json side file)\n";
  h += "element vertex " + std::to_string(n) + "\n";
  h += "property float x\nproperty float y\nproperty float z\nproperty int label\n";
  for (const char* p : kProbNames) h += std::string("property float ") + p + "\n";
  h += "property float occupancy\nproperty double last_time\nproperty int last_frame\nproperty uint observations\n";
  h += "end_header\n";
  return h;
}

void write_side_file(const std::string& side_path, double resolution, size_t n) {
  const nlohmann::json side = {{"format", "roctomap cells"}, {"version", 1}, {"resolution", resolution}, {"cells", n}};
  std::ofstream f(side_path);
  f << side.dump(2) << '\n';
  f.close();
  if (!f) throw data::DataError(side_path, "write failed");
}

// ------------------------------------------------------------------- BEV

constexpr Rgb kDoNotCare{235, 200, 40};
constexpr Rgb kRight{40, 170, 40}, kWrong{220, 30, 30}, kNotScored{200, 200, 200};

// A cell to draw: its centre, colour and layer (higher layers on top; within
// a layer the higher cell on top).
struct Stamp {
  double x, y, z;
  Rgb colour;
  int layer;
};

int class_layer(int label) { return label == kBackground || label == kIgnoreLabel ? 0 : 1; }

struct Frame {  // world extent -> panel pixels
  Eigen::AlignedBox2d extent;
  double ppm;
  int width, height;
};

Frame make_frame(const std::vector<Stamp>& stamps, double resolution, const MapBevView& view) {
  Eigen::AlignedBox2d e = view.extent;
  if (e.isEmpty()) {
    for (const Stamp& s : stamps) e.extend(Eigen::Vector2d(s.x, s.y));
    if (e.isEmpty()) e = Eigen::AlignedBox2d(Eigen::Vector2d(-10, -10), Eigen::Vector2d(10, 10));
    const Eigen::Vector2d m = Eigen::Vector2d::Constant(view.margin + resolution / 2);
    e = Eigen::AlignedBox2d(e.min() - m, e.max() + m);
  }
  const Eigen::Vector2d size = e.sizes();
  return {e, view.pixels_per_metre, std::max(1, static_cast<int>(std::ceil(size.x() * view.pixels_per_metre))),
          std::max(1, static_cast<int>(std::ceil(size.y() * view.pixels_per_metre)))};
}

// Cells are pixel-aligned squares: written straight into the raster, clipped
// to the panel so neighbouring panels are never painted.
void draw_stamps(Image& img, int x0, int y0, const Frame& f, std::vector<Stamp> stamps, double resolution) {
  std::stable_sort(stamps.begin(), stamps.end(),
                   [](const Stamp& a, const Stamp& b) { return a.layer != b.layer ? a.layer < b.layer : a.z < b.z; });
  const int side = std::max(1, static_cast<int>(std::lround(resolution * f.ppm)));
  for (const Stamp& s : stamps) {
    const int px = static_cast<int>(std::floor((s.x - resolution / 2 - f.extent.min().x()) * f.ppm));
    const int py = static_cast<int>(std::floor((f.extent.max().y() - (s.y + resolution / 2)) * f.ppm));
    const int cx0 = std::max(px, 0), cy0 = std::max(py, 0);
    const int cx1 = std::min(px + side, f.width), cy1 = std::min(py + side, f.height);
    for (int y = cy0; y < cy1; ++y)
      for (int x = cx0; x < cx1; ++x) img.set(x0 + x, y0 + y, s.colour);
  }
}

std::vector<Stamp> prediction_stamps(const std::vector<CellView>& cells) {
  std::vector<Stamp> s;
  s.reserve(cells.size());
  for (const CellView& c : cells)
    s.push_back({c.centre.x(), c.centre.y(), c.centre.z(), class_colour(c.label), class_layer(c.label)});
  return s;
}

struct LegendItem {
  std::string name;
  Rgb colour;
};

constexpr int kPad = 12;
constexpr double kTitleSize = 16, kTextSize = 11;  // em, pixels
constexpr Rgb kInk{0, 0, 0};

int line_height(double size) {
  const TextSize t = measure_text("", size);
  return static_cast<int>(std::ceil(t.ascent + t.descent));
}

int legend_height() { return line_height(kTextSize) + 2 * 8; }

// The legend and a 10 m scale bar in one row whose top is y.
void draw_legend(Canvas& cv, int x, int y, const std::vector<LegendItem>& items, double ppm) {
  const double baseline = y + 5 + 0.36 * kTextSize;  // the text's middle level with the 10-pixel swatches
  double cx = x;
  for (const LegendItem& it : items) {
    cv.fill_rect(cx, y, 10, 10, it.colour);
    cv.stroke_rect(cx, y, 10, 10, {90, 90, 90});
    cv.text(cx + 14, baseline, it.name, kInk, kTextSize);
    cx += 14 + std::ceil(cv.measure(it.name, kTextSize).width) + 16;
  }
  const int bar = static_cast<int>(std::lround(10.0 * ppm));
  cv.fill_rect(cx, y + 4, bar, 3, kInk);
  cv.text(cx + bar + 6, baseline, "10 m", kInk, kTextSize);
}

int legend_width(const std::vector<LegendItem>& items, double ppm) {
  double w = 0;
  for (const LegendItem& it : items) w += 14 + std::ceil(measure_text(it.name, kTextSize).width) + 16;
  return static_cast<int>(std::ceil(w + std::lround(10.0 * ppm) + 6 + measure_text("10 m", kTextSize).width));
}

std::vector<LegendItem> class_legend(bool with_do_not_care) {
  std::vector<LegendItem> items;
  for (int k = 0; k < kNumClasses; ++k) items.push_back({class_names()[k], class_colour(k)});
  if (with_do_not_care) items.push_back({"do not care", kDoNotCare});
  return items;
}

// Panels side by side under a title, each with its caption, the legend below.
Image compose(const std::vector<std::pair<std::string, std::vector<Stamp>>>& panels, const Frame& f,
              double resolution, const std::string& title, const std::vector<LegendItem>& legend) {
  const TextSize title_font = measure_text("", kTitleSize, Weight::kBold), font = measure_text("", kTextSize);
  const int title_h = line_height(kTitleSize) + kPad / 2;
  const int caption_h = panels.size() > 1 ? line_height(kTextSize) + 6 : 0;
  const int n = static_cast<int>(panels.size());
  int slot = f.width;  // a panel and its caption
  for (const auto& p : panels)
    slot = std::max(slot, static_cast<int>(std::ceil(measure_text(p.first, kTextSize).width)) + 8);
  const int width = std::max(n * slot + (n + 1) * kPad, legend_width(legend, f.ppm) + 2 * kPad);
  const int height = kPad + title_h + caption_h + f.height + kPad + legend_height();
  Image img(width, height, {255, 255, 255});
  const int y0 = kPad + title_h + caption_h;
  for (int i = 0; i < n; ++i) draw_stamps(img, kPad + i * (slot + kPad), y0, f, panels[i].second, resolution);

  Canvas cv(img);
  cv.text(kPad, kPad + title_font.ascent, title, kInk, kTitleSize, Weight::kBold);
  for (int i = 0; i < n; ++i) {
    const int x0 = kPad + i * (slot + kPad);
    if (caption_h > 0) cv.text(x0, kPad + title_h + font.ascent, panels[i].first, kInk, kTextSize);
    cv.stroke_rect(x0 - 1, y0 - 1, f.width + 2, f.height + 2, {120, 120, 120});
  }
  draw_legend(cv, kPad, y0 + f.height + kPad, legend, f.ppm);
  cv.finish();
  return img;
}

}  // namespace

Rgb class_colour(int label) {
  switch (label) {
    case kBackground: return {150, 150, 150};
    case kCar: return {20, 70, 220};
    case kPedestrian: return {200, 0, 0};
    case kCyclist: return {190, 0, 190};
    case kIgnoreLabel: return kDoNotCare;
    default: return {0, 0, 0};
  }
}

void write_cells_ply(const std::string& path, const std::vector<CellView>& cells, double resolution) {
  if (!(resolution > 0)) throw std::invalid_argument("write_cells_ply: resolution must be positive");
  std::vector<PlyRecord> records(cells.size());
  for (size_t i = 0; i < cells.size(); ++i) {
    const CellView& c = cells[i];
    PlyRecord& r = records[i];
    r.x = static_cast<float>(c.centre.x());
    r.y = static_cast<float>(c.centre.y());
    r.z = static_cast<float>(c.centre.z());
    r.label = c.label;
    for (int k = 0; k < kNumClasses; ++k) r.p[k] = c.probs[k];
    r.occupancy = c.occupancy;
    r.last_time = c.last_time;
    r.last_frame = static_cast<int32_t>(c.last_frame);
    r.observations = static_cast<uint32_t>(std::min<int64_t>(c.observations, UINT32_MAX));
  }
  const std::string side_path = path + ".json";
  core::AtomicWrite side(side_path);
  write_side_file(side.temp(), resolution, cells.size());
  core::AtomicWrite out(path);
  {
    std::ofstream f(out.temp(), std::ios::binary);
    const std::string header = ply_header(cells.size());
    f.write(header.data(), static_cast<std::streamsize>(header.size()));
    f.write(reinterpret_cast<const char*>(records.data()),
            static_cast<std::streamsize>(records.size() * sizeof(PlyRecord)));
    f.close();
    if (!f) throw data::DataError(path, "write failed");
  }
  out.commit();
  side.commit();
}

std::vector<CellView> read_cells_ply(const std::string& path, double* resolution) {
  if (!std::filesystem::exists(path)) throw data::DataError(path, "missing");
  const double res = read_resolution_side_file(path + ".json", "a cells file");
  // data's PLY reader checks the header and every count against the bytes
  // present; a cells file is more: binary little-endian, one vertex element
  // of scalar properties and nothing after it.
  const data::PlyVertexTable t = data::parse_ply_vertex_table(path);
  if (t.format != "binary_little_endian")
    throw data::DataError(path, "unsupported PLY format '" + t.format + "' (binary_little_endian 1.0 expected)");
  for (const std::string& e : t.elements)
    if (e != "vertex") throw data::DataError(path, "unexpected element '" + e + "' (one 'element vertex N' expected)");
  if (t.has_list) throw data::DataError(path, "list properties are not cells");
  if (t.trailing_bytes > 0) throw data::DataError(path, "trailing bytes after the last cell");
  auto find = [&](const std::string& name, bool required) {
    const int k = t.find(name);
    if (k < 0 && required) throw data::DataError(path, "no property '" + name + "': not a cells file");
    return k;
  };
  const int px = find("x", true), py = find("y", true), pz = find("z", true), pl = find("label", true);
  int pp[kNumClasses];
  for (int k = 0; k < kNumClasses; ++k) pp[k] = find(kProbNames[k], true);
  const int po = find("occupancy", false), pt = find("last_time", false), pf = find("last_frame", false),
            pn = find("observations", false);

  const octomap::OcTree tree(res);  // key <-> coordinate conversion
  std::vector<CellView> cells(static_cast<size_t>(t.count));
  std::unordered_set<uint64_t> seen;
  seen.reserve(cells.size());
  for (size_t i = 0; i < cells.size(); ++i) {
    CellView& c = cells[i];
    const double x = t.at(i, px), y = t.at(i, py), z = t.at(i, pz);
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !key_checked(tree, x, y, z, c.key))
      throw data::DataError(path, "cell " + std::to_string(i) + " lies outside the map's extent");
    const octomap::point3d centre = tree.keyToCoord(c.key);
    if (std::abs(centre.x() - x) > 0.01 * res || std::abs(centre.y() - y) > 0.01 * res ||
        std::abs(centre.z() - z) > 0.01 * res)
      throw data::DataError(path, "cell " + std::to_string(i) + " is not a cell centre at " + std::to_string(res) + " m");
    c.centre = Eigen::Vector3d(tree.keyToCoord(c.key[0]), tree.keyToCoord(c.key[1]), tree.keyToCoord(c.key[2]));
    const double label = t.at(i, pl);
    if (!(label >= 0 && label < kNumClasses))
      throw data::DataError(path, "cell " + std::to_string(i) + " has label " + std::to_string(label));
    c.label = static_cast<int32_t>(label);
    for (int k = 0; k < kNumClasses; ++k) c.probs[k] = static_cast<float>(t.at(i, pp[k]));
    if (po >= 0) c.occupancy = static_cast<float>(t.at(i, po));
    if (pt >= 0) c.last_time = t.at(i, pt);
    if (pf >= 0) c.last_frame = static_cast<int64_t>(t.at(i, pf));
    if (pn >= 0) c.observations = static_cast<int64_t>(t.at(i, pn));
    if (!seen.insert(OccupancyMap::pack(c.key)).second)
      throw data::DataError(path, "cell " + std::to_string(i) + " appears twice");
  }
  if (resolution) *resolution = res;
  return cells;
}

void write_color_octree(const std::string& path, const std::vector<CellView>& cells, double resolution) {
  if (!(resolution > 0)) throw std::invalid_argument("write_color_octree: resolution must be positive");
  octomap::ColorOcTree tree(resolution);
  const float upper = octomap::logodds(0.971);
  for (const CellView& c : cells) {
    const float lo = c.occupancy > 0.5f ? octomap::logodds(static_cast<double>(c.occupancy)) : upper;
    octomap::ColorOcTreeNode* node = tree.updateNode(c.key, lo, true);
    node->setLogOdds(lo);  // the value itself, not an update of a previous one
    const Rgb col = class_colour(c.label);
    node->setColor(col.r, col.g, col.b);
  }
  tree.updateInnerOccupancy();  // also averages the colours of the inner nodes
  core::AtomicWrite out(path);
  if (!tree.write(out.temp())) throw data::DataError(path, "write failed");
  out.commit();
}

Image render_cells_bev(const std::vector<CellView>& cells, double resolution, const MapBevView& view,
                       const std::string& title) {
  const std::vector<Stamp> stamps = prediction_stamps(cells);
  const Frame f = make_frame(stamps, resolution, view);
  return compose({{"", stamps}}, f, resolution, title, class_legend(false));
}

Image render_prediction_vs_truth(const std::vector<CellView>& pred, const GroundTruthMap& gt,
                                 const MapBevView& view, const std::string& title) {
  const double res = gt.resolution();
  const octomap::OcTree tree(res);
  std::vector<Stamp> truth, errors;
  std::unordered_map<uint64_t, int32_t> predicted;
  for (const CellView& c : pred) predicted.emplace(OccupancyMap::pack(c.key), c.label);
  std::unordered_set<uint64_t> in_truth;
  for (const GroundTruthCell& g : gt.cells()) {
    const octomap::OcTreeKey key(g.key[0], g.key[1], g.key[2]);
    const octomap::point3d p = tree.keyToCoord(key);
    truth.push_back({p.x(), p.y(), p.z(), class_colour(g.label), class_layer(g.label)});
    const uint64_t packed = OccupancyMap::pack(key);
    in_truth.insert(packed);
    const auto it = predicted.find(packed);
    if (g.label == kIgnoreLabel) {
      errors.push_back({p.x(), p.y(), p.z(), kDoNotCare, 0});
    } else if (it == predicted.end()) {
      errors.push_back({p.x(), p.y(), p.z(), kNotScored, 0});
    } else {
      const bool right = it->second == g.label;
      errors.push_back({p.x(), p.y(), p.z(), right ? kRight : kWrong, right ? 1 : 2});
    }
  }
  for (const CellView& c : pred)
    if (!in_truth.count(OccupancyMap::pack(c.key)))
      errors.push_back({c.centre.x(), c.centre.y(), c.centre.z(), kNotScored, 0});
  const std::vector<Stamp> prediction = prediction_stamps(pred);
  std::vector<Stamp> all = prediction;
  all.insert(all.end(), truth.begin(), truth.end());
  const Frame f = make_frame(all, res, view);
  std::vector<LegendItem> legend = class_legend(true);
  legend.push_back({"right", kRight});
  legend.push_back({"wrong", kWrong});
  legend.push_back({"not scored", kNotScored});
  return compose({{"prediction", prediction}, {"ground truth", truth}, {"errors", errors}}, f, res, title, legend);
}

}  // namespace roctomap::mapping
