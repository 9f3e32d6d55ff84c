// SemanticKITTI sequences: a tiny sequence written with the writers and read
// back, a hand-computed Tr case, every kind of bad input, and the real sample.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>

#include "data/day_meta.hpp"
#include "data/semantickitti.hpp"
#include "data/velodyne_bin.hpp"
#include "core/classes.hpp"
#include "common/data_testing.hpp"

namespace fs = std::filesystem;
using namespace roctomap;
using namespace roctomap::data;

namespace {

using roctomap::testing::expect_data_error;

// Tr (lidar -> camera) of the tiny sequence: not the identity, and not a
// rotation about z only, so a wrong side of Tr shows.
Pose test_tr() {
  Pose tr = Pose::Identity();
  tr.linear() = (Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
                    .toRotationMatrix();
  tr.translation() << 0.27, -0.08, -0.06;
  return tr;
}

std::string tr_line(const Pose& tr) {
  std::ostringstream ss;
  ss.precision(17);
  ss << "Tr:";
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) ss << ' ' << tr.matrix()(r, c);
  return ss.str();
}

// A 3-scan sequence ROOT/sequences/00 with labels, poses, times and calib.
class TinySequence : public ::testing::Test {
 protected:
  void SetUp() override {
    root = fs::temp_directory_path() /
           ("roctomap_test_semantickitti_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    dir = root / "sequences" / "00";
    fs::create_directories(dir / "velodyne");
    fs::create_directories(dir / "labels");
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-20.f, 20.f);
    const uint32_t ids[] = {10, 30, 31, 40, 0, 252, 254, 253, 1, 70};
    for (int k = 0; k < 3; ++k) {
      Scan s;
      const size_t n = 5 + 2 * k;
      for (size_t i = 0; i < n; ++i) {
        s.xyz.insert(s.xyz.end(), {u(rng), u(rng), u(rng)});
        s.intensity.push_back(0.1f * i);
      }
      std::vector<uint32_t> sem(n), inst(n);
      for (size_t i = 0; i < n; ++i) {
        sem[i] = ids[(i + k) % 10];
        inst[i] = static_cast<uint32_t>(100 * k + i);
      }
      write_velodyne_bin(scan_path(k), s);
      write_label_file(label_path(k), sem, inst);
      scans.push_back(s);
      semantic.push_back(sem);
      instance.push_back(inst);
      Pose p = Pose::Identity();
      p.linear() = Eigen::AngleAxisd(0.2 * k, Eigen::Vector3d(0.1, 0.2, 1.0).normalized()).toRotationMatrix();
      p.translation() << 3.0 * k, -1.5 * k, 0.1 * k;
      poses.push_back(p);
      times.push_back(0.1 * k);
    }
    write_poses((dir / "poses.txt").string(), poses, test_tr());
    write_times((dir / "times.txt").string(), times);
    std::ofstream(dir / "calib.txt") << "P0: 718.856 0 607.1928 0 0 718.856 185.2157 0 0 0 1 0\n"
                                     << tr_line(test_tr()) << "\n";
  }
  void TearDown() override { fs::remove_all(root); }

  std::string scan_path(int k) const { return (dir / "velodyne" / ("00000" + std::to_string(k) + ".bin")).string(); }
  std::string label_path(int k) const { return (dir / "labels" / ("00000" + std::to_string(k) + ".label")).string(); }
  SemanticKittiSequence open() const { return SemanticKittiSequence::open(root.string(), "00", default_semantickitti_class_map()); }

  // Replaces line `lineno` (1-based) of a text file.
  static void replace_line(const fs::path& path, int lineno, const std::string& text) {
    std::ifstream in(path);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    lines.at(static_cast<size_t>(lineno - 1)) = text;
    std::ofstream out(path);
    for (const auto& l : lines) out << l << '\n';
  }


  fs::path root, dir;
  std::vector<Scan> scans;
  std::vector<std::vector<uint32_t>> semantic, instance;
  std::vector<Pose> poses;
  std::vector<double> times;
};

}  // namespace

TEST_F(TinySequence, RoundTrip) {
  const SemanticKittiSequence seq = open();
  ASSERT_EQ(seq.size(), 3u);
  EXPECT_TRUE(seq.has_labels());
  EXPECT_TRUE(seq.lidar_to_camera().isApprox(test_tr(), 1e-12));
  const ClassMap cm = default_semantickitti_class_map();
  for (size_t k = 0; k < 3; ++k) {
    const Scan s = seq.scan(k);
    EXPECT_EQ(s.xyz, scans[k].xyz);
    EXPECT_EQ(s.intensity, scans[k].intensity);
    EXPECT_EQ(s.index, static_cast<int64_t>(k));
    EXPECT_DOUBLE_EQ(s.time, times[k]);
    EXPECT_DOUBLE_EQ(seq.time(k), times[k]);
    ASSERT_EQ(s.label.size(), s.size());
    for (size_t i = 0; i < s.size(); ++i) {
      EXPECT_EQ(s.label[i], map_label(cm, semantic[k][i])) << "scan " << k << " point " << i;
      EXPECT_EQ(s.instance[i], instance[k][i]);
    }
    EXPECT_LT((seq.pose(k).matrix() - poses[k].matrix()).cwiseAbs().maxCoeff(), 1e-12) << "scan " << k;
  }
  // The labels as written: point 0 of scan 0 is a car (10), point 1 a person (30).
  EXPECT_EQ(seq.scan(0).label[0], kCar);
  EXPECT_EQ(seq.scan(0).label[1], kPedestrian);
  EXPECT_EQ(seq.scan(0).label[4], kIgnoreLabel);
}

TEST_F(TinySequence, PosesApplyTrByHand) {
  // Tr = [Rz(90) | (1, 2, 3)], P = [I | (10, 0, 0)]:
  // Tr^-1 P Tr = [Rz(90)^T Rz(90) | Rz(90)^T (t + (10,0,0)) - Rz(90)^T t] = [I | Rz(90)^T (10, 0, 0)] = [I | (0, -10, 0)].
  std::ofstream(dir / "calib.txt") << "Tr: 0 -1 0 1 1 0 0 2 0 0 1 3\n";
  std::ofstream(dir / "poses.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n"
                                   << "1 0 0 10 0 1 0 0 0 0 1 0\n"
                                   << "0 -1 0 0 1 0 0 0 0 0 1 0\n";
  const SemanticKittiSequence seq = open();
  EXPECT_TRUE(seq.pose(0).isApprox(Pose::Identity(), 1e-12));
  EXPECT_TRUE(seq.pose(1).linear().isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_LT((seq.pose(1).translation() - Eigen::Vector3d(0, -10, 0)).norm(), 1e-12) << seq.pose(1).translation().transpose();
  // P = [Rz(90) | 0]: Tr^-1 P Tr = [Rz(90) | Rz(90)^T (Rz(90) t - t)] = [Rz(90) | t - Rz(90)^T t] = [Rz(90) | (-1, 3, 0)].
  Eigen::Matrix3d Rz90;
  Rz90 << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_TRUE(seq.pose(2).linear().isApprox(Rz90, 1e-12));
  EXPECT_LT((seq.pose(2).translation() - Eigen::Vector3d(-1, 3, 0)).norm(), 1e-12) << seq.pose(2).translation().transpose();

  // Without calib.txt Tr is the identity: poses.txt holds lidar poses.
  fs::remove(dir / "calib.txt");
  EXPECT_LT((open().pose(1).translation() - Eigen::Vector3d(10, 0, 0)).norm(), 1e-12);
}

TEST_F(TinySequence, ListSequences) {
  fs::create_directories(root / "sequences" / "07");
  fs::create_directories(root / "sequences" / "01");
  EXPECT_EQ(list_sequences(root.string()), (std::vector<std::string>{"00", "01", "07"}));
  expect_data_error([&] { list_sequences((root / "nowhere").string()); }, "nowhere", "no sequences folder");
}

TEST_F(TinySequence, PoseCountMismatch) {
  write_poses((dir / "poses.txt").string(), {poses[0], poses[1]}, test_tr());
  expect_data_error([&] { open(); }, "poses.txt", "poses.txt has 2 poses for 3 scans");
}

TEST_F(TinySequence, TimesCountMismatch) {
  write_times((dir / "times.txt").string(), {0.0, 0.1, 0.2, 0.3});
  expect_data_error([&] { open(); }, "times.txt", "times.txt has 4 times for 3 scans");
}

TEST_F(TinySequence, TimesMalformed) {
  replace_line(dir / "times.txt", 2, "0.1 0.2");
  expect_data_error([&] { open(); }, "times.txt", "line 2: expected one time");
  replace_line(dir / "times.txt", 2, "-1");
  expect_data_error([&] { open(); }, "times.txt", "line 2: time goes backwards");
}

TEST_F(TinySequence, LabelCountMismatch) {
  write_label_file(label_path(1), std::vector<uint32_t>(6, 40), {});
  const SemanticKittiSequence seq = open();  // checked when the scan is read
  EXPECT_NO_THROW(seq.scan(0));
  expect_data_error([&] { seq.scan(1); }, "000001.label", "has 6 labels for 7 points");
}

TEST_F(TinySequence, TruncatedLabelFile) {
  std::ofstream(label_path(2), std::ios::binary | std::ios::app) << "xy";
  const SemanticKittiSequence seq = open();
  expect_data_error([&] { seq.scan(2); }, "000002.label", "not a multiple of 4");
}

TEST_F(TinySequence, MissingLabelFile) {
  fs::remove(label_path(1));
  expect_data_error([&] { open(); }, "000001.label", "label file missing");
}

TEST_F(TinySequence, MalformedPosesLine) {
  replace_line(dir / "poses.txt", 2, "1 0 0 0 0 1 0 0 0 0 1");
  expect_data_error([&] { open(); }, "poses.txt", "line 2: expected 12 numbers");
  replace_line(dir / "poses.txt", 2, "1 0 0 0 0 1 0 0 0 0 1 x");
  expect_data_error([&] { open(); }, "poses.txt", "line 2: 'x' is not a number");
  replace_line(dir / "poses.txt", 2, "1 0 0 0 0 2 0 0 0 0 1 0");
  expect_data_error([&] { open(); }, "poses.txt", "not orthonormal");
}

TEST_F(TinySequence, NanInPoses) {
  replace_line(dir / "poses.txt", 3, "1 0 0 nan 0 1 0 0 0 0 1 0");
  expect_data_error([&] { open(); }, "poses.txt", "line 3: NaN");
}

TEST_F(TinySequence, MissingFiles) {
  expect_data_error([&] { SemanticKittiSequence::open(root.string(), "42", default_semantickitti_class_map()); },
                    (fs::path("sequences") / "42").string(), "sequence folder does not exist");
  fs::remove(dir / "times.txt");
  expect_data_error([&] { open(); }, "times.txt", "cannot open");
  fs::remove(dir / "poses.txt");
  expect_data_error([&] { open(); }, "poses.txt", "cannot open");
}

TEST_F(TinySequence, CalibWithoutTr) {
  std::ofstream(dir / "calib.txt") << "P0: 718.856 0 607.1928 0 0 718.856 185.2157 0 0 0 1 0\n";
  expect_data_error([&] { open(); }, "calib.txt", "missing calibration entry Tr");
}

TEST_F(TinySequence, NoLabelsFolderMeansUnlabelled) {
  fs::remove_all(dir / "labels");
  const SemanticKittiSequence seq = open();
  EXPECT_FALSE(seq.has_labels());
  EXPECT_TRUE(seq.scan(0).label.empty());
}

TEST(SemanticKittiSample, RealScan) {
  const fs::path dir = fs::path(ROCTOMAP_SHARED_DATA_DIR) / "semantickitti_sample" / "sequences" / "00";
  if (!fs::is_directory(dir)) GTEST_SKIP() << "no SemanticKITTI sample at " << dir << " (shared data not present)";
  const Scan s = read_velodyne_bin((dir / "velodyne" / "000000.bin").string());
  ASSERT_EQ(s.size(), 50u);
  const std::vector<uint32_t> raw = read_label_file((dir / "labels" / "000000.label").string(), s.size());
  ASSERT_EQ(raw.size(), 50u);
  const ClassMap cm = default_semantickitti_class_map();
  std::map<uint32_t, int> semantic_hist;
  std::map<int32_t, int> class_hist;
  for (uint32_t r : raw) {
    ++semantic_hist[r & 0xFFFF];
    ++class_hist[map_label(cm, r)];
  }
  std::cout << "[ sample   ] semantic id histogram:";
  for (const auto& [id, n] : semantic_hist) std::cout << ' ' << id << ':' << n;
  std::cout << "\n[ sample   ] class histogram:";
  for (const auto& [c, n] : class_hist) std::cout << ' ' << (c == kIgnoreLabel ? "ignore" : class_names()[c]) << ':' << n;
  std::cout << '\n';
  // Every id is a SemanticKITTI id of semantic-kitti.yaml.
  EXPECT_EQ(class_hist[kIgnoreLabel], 2);  // unlabeled 0 twice; the rest is building, vegetation, pole, ...
  for (const auto& [id, n] : semantic_hist) EXPECT_TRUE(cm.map.count(id)) << "id " << id;
  EXPECT_EQ(class_hist[kIgnoreLabel] + class_hist[kBackground] + class_hist[kCar] + class_hist[kPedestrian] +
                class_hist[kCyclist],
            50);
}

TEST_F(TinySequence, WrittenFormatsAndDayYaml) {
  // The simulator's compact numbers, and calib.txt with the identity Tr.
  Pose p = Pose::Identity();
  p.translation() << 1.5, -0.25, 1.0 / 3.0;
  write_poses((dir / "p.txt").string(), {p}, Pose::Identity(), {true, 9});
  std::ifstream pf(dir / "p.txt");
  std::string line;
  std::getline(pf, line);
  EXPECT_EQ(line, "1.000000000e+00 0.000000000e+00 0.000000000e+00 1.500000000e+00 0.000000000e+00 1.000000000e+00 "
                  "0.000000000e+00 -2.500000000e-01 0.000000000e+00 0.000000000e+00 1.000000000e+00 3.333333333e-01");
  write_times((dir / "t.txt").string(), {0.0, 12.5}, {true, 6});
  std::ifstream tf(dir / "t.txt");
  std::string t0, t1;
  tf >> t0 >> t1;
  EXPECT_EQ(t0, "0.000000e+00");
  EXPECT_EQ(t1, "1.250000e+01");
  write_calib((dir / "c.txt").string());
  std::ifstream cf(dir / "c.txt");
  const std::string calib{std::istreambuf_iterator<char>(cf), std::istreambuf_iterator<char>()};
  EXPECT_NE(calib.find("P2: 1 0 0 0 0 1 0 0 0 0 1 0\n"), std::string::npos);
  EXPECT_NE(calib.find("Tr: 1 0 0 0 0 1 0 0 0 0 1 0\n"), std::string::npos);

  // day.yaml: written, read back; absent file or key: no start time.
  const std::string yaml = (dir / "day.yaml").string();
  EXPECT_FALSE(read_day_start_time(yaml).has_value());
  write_day_yaml(yaml, {3, 205200.0, 80, "a note"});
  std::ifstream yf(yaml);
  const std::string text{std::istreambuf_iterator<char>(yf), std::istreambuf_iterator<char>()};
  EXPECT_EQ(text, "day: 3\nstart_time: 205200.0  # a note\nscans: 80\n");
  EXPECT_EQ(read_day_start_time(yaml), 205200.0);
  std::ofstream(yaml) << "day: 3\n";
  EXPECT_FALSE(read_day_start_time(yaml).has_value());
  std::ofstream(yaml) << "start_time: soon\n";
  expect_data_error([&] { read_day_start_time(yaml); }, "day.yaml", "not a number");
  std::ofstream(yaml) << "start_time: [1, 2\n";
  expect_data_error([&] { read_day_start_time(yaml); }, "day.yaml", "not valid YAML");
}
