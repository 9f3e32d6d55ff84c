// The map page's data (src/view, pipeline/map_page_cells): base64 against RFC 4648's vectors, the cell
// arrays against a plain reader of their documented layout, the page's
// structure (everything inlined once, no marker left, no early </script>),
// and the cells of a saved map read without its LSTM against the map itself.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "common/temp_dir_test.hpp"
#include "core/classes.hpp"
#include "data/types.hpp"
#include "mapping/semantic_map.hpp"
#include "mapping/semantic_map_cells.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/params.hpp"
#include "nn/rng.hpp"
#include "nn/weights_io.hpp"
#include "pipeline/map_page_cells.hpp"
#include "view/cell_encoding.hpp"
#include "view/map_page.hpp"
#include "view/page_assets.hpp"

namespace roctomap::view {
namespace {

// ---------------------------------------------------------------- reference reader of the layout
struct DecodedCell {
  uint32_t observations, last_frame;
  float last_time;
  uint16_t key[3];
  uint8_t probs[4], label, occupancy;
};

std::vector<DecodedCell> decode(const std::vector<uint8_t>& b, size_t n) {
  std::vector<DecodedCell> out(n);
  for (size_t i = 0; i < n; ++i) {
    DecodedCell& c = out[i];
    std::memcpy(&c.observations, &b[4 * i], 4);
    std::memcpy(&c.last_frame, &b[4 * n + 4 * i], 4);
    std::memcpy(&c.last_time, &b[8 * n + 4 * i], 4);
    std::memcpy(c.key, &b[12 * n + 6 * i], 6);
    std::memcpy(c.probs, &b[18 * n + 4 * i], 4);
    c.label = b[22 * n + i];
    c.occupancy = b[23 * n + i];
  }
  return out;
}

std::vector<uint8_t> base64_decode(const std::string& s) {
  const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<uint8_t> out;
  uint32_t acc = 0;
  int bits = 0;
  for (const char ch : s) {
    if (ch == '=') break;
    acc = acc << 6 | static_cast<uint32_t>(alphabet.find(ch));
    if ((bits += 6) >= 8) out.push_back(static_cast<uint8_t>(acc >> (bits -= 8)));
  }
  return out;
}

PageCell make_cell(int label, uint16_t kx, uint16_t ky, uint16_t kz, double t, int64_t frame, int64_t obs) {
  PageCell c;
  c.key = {kx, ky, kz};
  c.label = label;
  c.probs = {0.1f, 0.2f, 0.3f, 0.4f};
  c.occupancy = 0.7f;
  c.last_time = t;
  c.last_frame = frame;
  c.observations = obs;
  return c;
}

size_t occurrences(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

// ---------------------------------------------------------------- encoding
TEST(MapPage, Base64MatchesRfc4648) {
  const std::vector<std::pair<std::string, std::string>> vectors = {
      {"", ""}, {"f", "Zg=="}, {"fo", "Zm8="}, {"foo", "Zm9v"}, {"foob", "Zm9vYg=="}, {"fooba", "Zm9vYmE="},
      {"foobar", "Zm9vYmFy"}};
  for (const auto& [in, want] : vectors) EXPECT_EQ(base64_encode(std::vector<uint8_t>(in.begin(), in.end())), want) << in;
  std::vector<uint8_t> all(256);
  for (int i = 0; i < 256; ++i) all[i] = static_cast<uint8_t>(i);
  EXPECT_EQ(base64_decode(base64_encode(all)), all);
}

TEST(MapPage, CellArraysFollowTheDocumentedLayout) {
  std::vector<PageCell> cells = {make_cell(kCar, 32768, 32769, 32770, 86400.0 + 12.25, 12345, 7),
                                          make_cell(kIgnoreLabel, 1, 65535, 40000, NAN, -1, 0),
                                          make_cell(kCyclist, 100, 200, 300, 86400.0, 5000000000LL, 1LL << 40)};
  cells[2].probs = {0.0f, 1.0f, 0.5f, 0.999f};
  cells[2].occupancy = 0.0f;
  const double base = cells_time_base(cells);
  EXPECT_EQ(base, 86400.0);
  const std::vector<uint8_t> bytes = encode_cells(cells, base);
  ASSERT_EQ(bytes.size(), kBytesPerCell * cells.size());
  const std::vector<DecodedCell> d = decode(bytes, cells.size());
  for (size_t i = 0; i < cells.size(); ++i) {
    for (int a = 0; a < 3; ++a) EXPECT_EQ(d[i].key[a], cells[i].key[a]) << i;
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(d[i].probs[k] / 255.0, cells[i].probs[k], 0.5 / 255) << i << " " << k;
    EXPECT_NEAR(d[i].occupancy / 255.0, cells[i].occupancy, 0.5 / 255) << i;
  }
  EXPECT_EQ(d[0].label, kCar);
  EXPECT_EQ(d[1].label, kPageDoNotCare);
  EXPECT_EQ(d[2].label, kCyclist);
  EXPECT_FLOAT_EQ(d[0].last_time, 12.25f);
  EXPECT_TRUE(std::isnan(d[1].last_time));
  EXPECT_EQ(d[2].last_time, 0.0f);
  EXPECT_EQ(d[0].last_frame, 12345u);
  EXPECT_EQ(d[1].last_frame, 0xFFFFFFFFu);  // none
  EXPECT_EQ(d[2].last_frame, 0xFFFFFFFFu);  // beyond uint32
  EXPECT_EQ(d[0].observations, 7u);
  EXPECT_EQ(d[2].observations, 0xFFFFFFFFu);  // clamped
  cells[0].label = 7;
  EXPECT_THROW(encode_cells(cells, base), std::invalid_argument);
}

TEST(MapPage, PathIsFloat32Triples) {
  const std::vector<Eigen::Vector3f> path = {{1.5f, -2.25f, 3.0f}, {4.0f, 5.0f, -6.5f}};
  const std::vector<uint8_t> b = encode_path(path);
  ASSERT_EQ(b.size(), 24u);
  float v[6];
  std::memcpy(v, b.data(), 24);
  EXPECT_EQ(v[1], -2.25f);
  EXPECT_EQ(v[5], -6.5f);
}

// ---------------------------------------------------------------- the page
TEST(MapPage, PageInlinesEverythingOnceAndDescribesItsPanels) {
  MapPage page;
  page.title = "day </script><b>08</b> & more";
  page.resolution = 0.4;
  page.classes = pipeline::page_classes();
  MapPanel pred{"Nap-LSTM", PanelKind::kPrediction, {}};
  pred.days.push_back({"08", {make_cell(kCar, 32768, 32768, 32768, 5.0, 1, 2)}, {{0, 0, 0}, {1, 0, 0}, {2, 1, 0}}});
  pred.days.push_back({"09", {}, {}});
  mapping::GroundTruthMap gt(0.4);
  gt.add({{32768, 32768, 32768}, kCar, 12});
  gt.add({{32770, 32768, 32768}, kIgnoreLabel, 3});
  MapPanel truth{"ground truth", PanelKind::kGroundTruth, {{"08", pipeline::page_cells(gt), {}}}};
  page.panels = {pred, truth};
  const std::string html = map_page_html(page);

  // three.js, its controls and its licence, each inlined once; no marker left.
  EXPECT_EQ(occurrences(html, std::string(assets::kThreeJs)), 1u);
  EXPECT_EQ(occurrences(html, std::string(assets::kOrbitControlsJs)), 1u);
  EXPECT_EQ(occurrences(html, "Copyright \xC2\xA9 2010-2024 three.js authors"), 1u);
  EXPECT_EQ(html.find("@ROCTOMAP_"), std::string::npos);
  // Nothing loaded from elsewhere: no src= or href= but the empty icon.
  EXPECT_EQ(html.find(" src="), std::string::npos);
  EXPECT_EQ(occurrences(html, "href="), 1u);
  // No inlined source closes its <script> early: as many closings as openings.
  EXPECT_EQ(occurrences(html, "<script"), occurrences(html, "</script>"));
  EXPECT_NE(html.find("<title>day &lt;/script&gt;&lt;b&gt;08&lt;/b&gt; &amp; more</title>"), std::string::npos);

  // The description of the panels, and the blobs it names.
  const std::string open = "<script type=\"application/json\" id=\"roctomap-meta\">";
  const size_t a = html.find(open) + open.size(), b = html.find("</script>", a);
  const nlohmann::json meta = nlohmann::json::parse(html.substr(a, b - a));
  EXPECT_EQ(meta["title"], page.title);
  ASSERT_EQ(meta["panels"].size(), 2u);
  EXPECT_EQ(meta["panels"][1]["kind"], "ground_truth");
  ASSERT_EQ(meta["panels"][0]["days"].size(), 2u);
  EXPECT_EQ(meta["panels"][0]["days"][0]["path_points"], 3);
  EXPECT_EQ(meta["panels"][0]["days"][1]["cells"], 0);
  EXPECT_EQ(meta["classes"].size(), 5u);
  EXPECT_EQ(meta["classes"][kCar]["colour"], nlohmann::json({20, 70, 220}));
  auto blob = [&](const std::string& id) {
    const std::string tag = "id=\"" + id + "\">";
    const size_t s = html.find(tag) + tag.size();
    return base64_decode(html.substr(s, html.find("</script>", s) - s));
  };
  const nlohmann::json& gt_day = meta["panels"][1]["days"][0];
  const std::vector<DecodedCell> g = decode(blob(gt_day["blob"]), 2);
  EXPECT_EQ(g[0].label, kCar);
  EXPECT_EQ(g[0].probs[kCar], 255);
  EXPECT_EQ(g[0].observations, 12u);
  EXPECT_EQ(g[1].label, kPageDoNotCare);
  EXPECT_EQ(g[1].key[0], 32770);
  EXPECT_TRUE(std::isnan(g[1].last_time));
  EXPECT_EQ(blob(meta["panels"][0]["days"][0]["path_blob"]), encode_path(page.panels[0].days[0].path));
}

TEST(MapPage, RefusesAnEmptyPage) {
  MapPage page;
  page.classes = pipeline::page_classes();
  EXPECT_THROW(map_page_html(page), std::invalid_argument);
  page.panels.push_back({"empty", PanelKind::kPrediction, {}});
  EXPECT_THROW(map_page_html(page), std::invalid_argument);
  page.panels[0].days.push_back({"01", {}, {}});
  EXPECT_NO_THROW(map_page_html(page));
  page.classes.pop_back();
  EXPECT_THROW(map_page_html(page), std::invalid_argument);
  page.classes = pipeline::page_classes();
  page.resolution = 0;
  EXPECT_THROW(map_page_html(page), std::invalid_argument);
}

// ---------------------------------------------------------------- cells of a saved map
class MapCells : public testing::TempDirTest {};

TEST_F(MapCells, ReadWithoutTheLstmEqualsTheMapsOwnCells) {
  nn::ParamStore store;
  nn::FusionLstm lstm(store, nn::FusionLstmConfig{});
  nn::Rng rng(3);
  lstm.init(rng);
  mapping::SemanticMapConfig config;
  config.occupancy.retention_s = 0;
  mapping::SemanticMap map(config, &lstm);
  // Four scans of a wall; the last three, farther, clear the first one's cells.
  for (int s = 0; s < 4; ++s) {
    data::Scan scan;
    std::vector<int32_t> cluster_of;
    for (int i = 0; i < 40; ++i) {
      const float x = s < 1 ? 6.0f : 9.0f;
      scan.xyz.insert(scan.xyz.end(), {x, -4.0f + 0.2f * i, 0.3f + 0.05f * (i % 7)});
      cluster_of.push_back(i % 3 == 0 ? 0 : -1);
    }
    mapping::ScanDetection d;
    d.clusters.resize(1);
    d.cluster_of = cluster_of;
    d.ground.assign(cluster_of.size(), 0);
    d.features = nn::Tensor::empty(nn::Shape{2, 256});
    for (int64_t i = 0; i < d.features.numel(); ++i) d.features.at(i) = rng.normal();
    d.probs = nn::Tensor::empty(nn::Shape{2, 4});
    for (int k = 0; k < 8; ++k) d.probs.at(k) = k % 4 == (s + k / 4) % 4 ? 0.7f : 0.1f;
    map.integrate(scan, data::Pose::Identity(), d, 10.0 * s, s);
  }
  map.save(path("map.h5"));
  double res = 0;
  const std::vector<mapping::CellView> got = mapping::read_map_cells(path("map.h5"), &res);
  const std::vector<mapping::CellView> want = map.cells();
  EXPECT_EQ(res, 0.4);
  ASSERT_EQ(got.size(), want.size());
  int freed = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].key, want[i].key) << i;
    EXPECT_EQ(got[i].centre, want[i].centre) << i;
    EXPECT_EQ(got[i].label, want[i].label) << i;
    EXPECT_EQ(got[i].probs, want[i].probs) << i;
    EXPECT_EQ(got[i].occupancy, want[i].occupancy) << i;
    EXPECT_EQ(got[i].last_time, want[i].last_time) << i;
    EXPECT_EQ(got[i].last_frame, want[i].last_frame) << i;
    EXPECT_EQ(got[i].observations, want[i].observations) << i;
    freed += want[i].occupancy <= 0.5f;
  }
  EXPECT_GT(freed, 0);  // the file holds cells that are no longer occupied
}

TEST_F(MapCells, RefusesWhatIsNotASemanticMap) {
  double res = 0;
  try {
    mapping::read_map_cells(path("missing.h5"), &res);
    FAIL() << "no error";
  } catch (const data::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.h5"), std::string::npos) << e.what();
  }
  nn::ParamStore store;
  nn::FusionLstm lstm(store, nn::FusionLstmConfig{});
  nn::save_weights(path("weights.h5"), store, nn::WeightsMeta{lstm.architecture(), 1, {}, {}});
  try {
    mapping::read_map_cells(path("weights.h5"), &res);
    FAIL() << "no error";
  } catch (const data::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("not a semantic map"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace roctomap::view
