// The page: the template (page/viewer.html) with its markers replaced by the
// CSS, the app, three.js, its licence, the panels' description (JSON) and one
// base64 blob per day (cell_encoding.hpp).
#include "view/map_page.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "core/atomic_file.hpp"
#include "core/classes.hpp"
#include "view/cell_encoding.hpp"
#include "view/page_assets.hpp"

namespace roctomap::view {
namespace {

using nlohmann::json;

std::string html_escape(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += ch;
    }
  }
  return out;
}

// JSON inside a <script> element: "</" would end the element.
std::string script_json(const json& j) {
  std::string s = j.dump();
  for (size_t p = s.find("</"); p != std::string::npos; p = s.find("</", p + 3)) s.replace(p, 2, "<\\/");
  return s;
}

json class_table(const std::vector<PageClass>& classes) {
  if (classes.size() != kNumClasses + 1)
    throw std::invalid_argument("map page: " + std::to_string(classes.size()) + " classes, not " +
                                std::to_string(kNumClasses) + " and 'do not care'");
  json table = json::array();
  for (const PageClass& c : classes) table.push_back({{"name", c.name}, {"colour", c.colour}});
  return table;
}

// Replaces each marker of the template once, in order.
std::string fill(std::string_view tmpl, const std::vector<std::pair<std::string, std::string_view>>& parts) {
  std::string out;
  size_t at = 0;
  for (const auto& [marker, value] : parts) {
    const size_t p = tmpl.find(marker, at);
    if (p == std::string_view::npos) throw std::logic_error("map page template: no marker " + marker);
    out.append(tmpl.substr(at, p - at));
    out.append(value);
    at = p + marker.size();
  }
  out.append(tmpl.substr(at));
  return out;
}

}  // namespace

std::string map_page_html(const MapPage& page) {
  if (page.panels.empty()) throw std::invalid_argument("map page: no panel");
  if (!(page.resolution > 0 && std::isfinite(page.resolution)))
    throw std::invalid_argument("map page: the resolution must be positive");
  json meta = {{"title", page.title}, {"resolution", page.resolution}, {"classes", class_table(page.classes)},
               {"panels", json::array()}};
  std::string data;
  int blob = 0;
  auto add_blob = [&](const std::vector<uint8_t>& bytes) {
    const std::string id = "roctomap-blob-" + std::to_string(blob++);
    data += "<script type=\"application/octet-stream\" id=\"" + id + "\">";
    data += base64_encode(bytes);
    data += "</script>\n";
    return id;
  };
  for (const MapPanel& panel : page.panels) {
    if (panel.days.empty()) throw std::invalid_argument("map page: panel '" + panel.title + "' has no day");
    json p = {{"title", panel.title},
              {"kind", panel.kind == PanelKind::kGroundTruth ? "ground_truth" : "prediction"},
              {"days", json::array()}};
    for (const PageDay& day : panel.days) {
      const double base = cells_time_base(day.cells);
      json d = {{"name", day.name}, {"cells", day.cells.size()}, {"time_base", base},
                {"path_points", day.path.size()}};
      d["blob"] = add_blob(encode_cells(day.cells, base));
      d["path_blob"] = day.path.size() > 1 ? json(add_blob(encode_path(day.path))) : json(nullptr);
      p["days"].push_back(std::move(d));
    }
    meta["panels"].push_back(std::move(p));
  }
  const std::string title = html_escape(page.title), meta_text = script_json(meta);
  return fill(assets::kViewerHtml, {{"@ROCTOMAP_TITLE@", title},
                                    {"@ROCTOMAP_CSS@", assets::kViewerCss},
                                    {"@ROCTOMAP_BODY_CLASS@", page.header_html.empty() ? "viewer" : "document"},
                                    {"@ROCTOMAP_THREE_LICENSE@", assets::kThreeLicense},
                                    {"@ROCTOMAP_HEADER@", page.header_html},
                                    {"@ROCTOMAP_META@", meta_text},
                                    {"@ROCTOMAP_DATA@", data},
                                    {"@ROCTOMAP_THREE@", assets::kThreeJs},
                                    {"@ROCTOMAP_ORBIT@", assets::kOrbitControlsJs},
                                    {"@ROCTOMAP_JS@", assets::kViewerJs}});
}

void write_map_page(const std::string& path, const MapPage& page) { core::write_text_atomic(path, map_page_html(page)); }

}  // namespace roctomap::view
