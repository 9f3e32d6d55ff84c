// Class maps: the YAML file against the built-in SemanticKITTI table, and
// every kind of bad file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "data/class_map.hpp"
#include "data/types.hpp"
#include "core/classes.hpp"

namespace fs = std::filesystem;
using namespace roctomap;
using namespace roctomap::data;

namespace {

// A scratch folder, removed at exit.
struct TempDir {
  fs::path dir = fs::temp_directory_path() / ("roctomap_test_class_map_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(dir); }
  ~TempDir() { fs::remove_all(dir); }
};

std::string write_temp(const std::string& name, const std::string& text) {
  static const TempDir tmp;
  const std::string path = (tmp.dir / name).string();
  std::ofstream(path) << text;
  return path;
}

// The DataError of load_class_map(path), which must name the file.
std::string load_error(const std::string& path) {
  try {
    load_class_map(path);
  } catch (const DataError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    return e.what();
  }
  ADD_FAILURE() << "no DataError for " << path;
  return "";
}

}  // namespace

TEST(ClassMap, DefaultSemanticKitti) {
  const ClassMap cm = default_semantickitti_class_map();
  EXPECT_EQ(map_label(cm, 10), kCar);
  EXPECT_EQ(map_label(cm, 252), kCar);
  EXPECT_EQ(map_label(cm, 30), kPedestrian);
  EXPECT_EQ(map_label(cm, 254), kPedestrian);
  EXPECT_EQ(map_label(cm, 31), kCyclist);
  EXPECT_EQ(map_label(cm, 253), kCyclist);
  EXPECT_EQ(map_label(cm, 0), kIgnoreLabel);
  EXPECT_EQ(map_label(cm, 1), kIgnoreLabel);
  for (uint32_t id : {11u, 13u, 18u, 32u, 40u, 50u, 70u, 80u, 99u, 255u, 259u, 12345u})
    EXPECT_EQ(map_label(cm, id), kBackground) << "id " << id;
  // A raw label: instance id 7 in the upper 16 bits does not change the class.
  EXPECT_EQ(map_label(cm, 10u | 7u << 16), kCar);
}

TEST(ClassMap, ConfigFileEqualsBuiltIn) {
  const std::string path = std::string(ROCTOMAP_SOURCE_DIR) + "/config/class_map_semantickitti.yaml";
  const ClassMap file = load_class_map(path);
  const ClassMap builtin = default_semantickitti_class_map();
  EXPECT_EQ(file.default_class, builtin.default_class);
  EXPECT_EQ(file.map, builtin.map);
  for (uint32_t id = 0; id <= 0xFFFF; ++id) ASSERT_EQ(map_label(file, id), map_label(builtin, id)) << "id " << id;
}

TEST(ClassMap, NamesAndIndices) {
  const std::string path = write_temp("ok.yaml", "learning_map:\n  5: 1\n  6: -1\n  7: cyclist\n  8: pedestrian\ndefault: ignore\n");
  const ClassMap cm = load_class_map(path);
  EXPECT_EQ(map_label(cm, 5), kCar);
  EXPECT_EQ(map_label(cm, 6), kIgnoreLabel);
  EXPECT_EQ(map_label(cm, 7), kCyclist);
  EXPECT_EQ(map_label(cm, 8), kPedestrian);
  EXPECT_EQ(map_label(cm, 9), kIgnoreLabel);
}

TEST(ClassMap, BadFilesNameTheFile) {
  const struct {
    const char* name;
    const char* text;
    const char* expect;  // part of the message
  } cases[] = {
      {"malformed.yaml", "learning_map: {10: car\ndefault: [", "malformed YAML"},
      {"unknown_name.yaml", "learning_map:\n  10: truck\ndefault: background\n", "unknown class 'truck'"},
      {"bad_index.yaml", "learning_map:\n  10: 7\ndefault: background\n", "unknown class '7'"},
      {"bad_default.yaml", "learning_map:\n  10: car\ndefault: road\n", "unknown class 'road'"},
      {"no_default.yaml", "learning_map:\n  10: car\n", "missing key 'default'"},
      {"no_map.yaml", "default: background\n", "learning_map"},
      {"bad_key.yaml", "learning_map:\n  car: car\ndefault: background\n", "not a semantic id"},
      {"big_key.yaml", "learning_map:\n  70000: car\ndefault: background\n", "not a semantic id"},
      {"not_a_map.yaml", "- 1\n- 2\n", "expected a map"},
  };
  for (const auto& c : cases) {
    const std::string msg = load_error(write_temp(c.name, c.text));
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.name << ": " << msg;
  }
  const std::string missing = (fs::temp_directory_path() / "roctomap_no_such_class_map.yaml").string();
  EXPECT_NE(load_error(missing).find("cannot open"), std::string::npos);
}
