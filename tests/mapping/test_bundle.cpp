// The deployment bundle: a lossless round trip of weights, classes, class map
// and config; a bayes-only bundle; and the refusals (other version, other
// architecture, corrupt weights, a weight file or a text file).
#include <gtest/gtest.h>
#include <hdf5.h>

#include <fstream>

#include "common/data_testing.hpp"
#include "common/temp_dir_test.hpp"
#include "mapping/bundle.hpp"
#include "nn/rng.hpp"
#include "nn/weights_io.hpp"
#include "core/classes.hpp"

using namespace roctomap;
using namespace roctomap::mapping;
using roctomap::testing::expect_data_error;

namespace {

BundleContents random_bundle(bool with_fusion) {
  BundleContents b = BundleContents::with_default_models(with_fusion);
  nn::Rng rng(7);
  b.detector->init(rng);
  if (with_fusion) b.fusion->init(rng);
  b.class_map_yaml = "learning_map:\n  10: car\n  30: pedestrian\ndefault: background\n";
  PipelineConfig& c = b.config;
  c.detector.ground.cell_size = 3.5f;
  c.detector.ground.fit_iterations = 5;
  c.detector.cluster.band_widths = {5, 5, 30};
  c.detector.cluster.min_cluster_size = 8;
  c.detector.max_points_per_cluster = 256;
  c.detector.unclustered_background_prob = 0.9f;
  c.occupancy.resolution = 0.2;
  c.occupancy.max_range = 50;
  c.occupancy.retention_s = 120;
  c.fusion = "lstm";
  c.mntd = "100f";
  return b;
}

void expect_same_params(nn::ParamStore& a, nn::ParamStore& b) {
  ASSERT_EQ(a.size(), b.size());
  for (int i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.entry(i).name, b.entry(i).name);
    const nn::Tensor x = a.value(i), y = b.value(i);
    ASSERT_EQ(x.numel(), y.numel());
    EXPECT_EQ(std::memcmp(x.data(), y.data(), x.numel() * sizeof(float)), 0) << a.entry(i).name;
  }
}

// Rewrites a string or int attribute of an object of the file in place.
void set_attr(const std::string& path, const std::string& obj, const std::string& name, const std::string* text,
              int32_t number) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t o = H5Oopen(f, obj.c_str(), H5P_DEFAULT);
  ASSERT_GE(o, 0);
  ASSERT_GE(H5Adelete(o, name.c_str()), 0);
  const hid_t space = H5Screate(H5S_SCALAR);
  if (text) {
    const hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    const char* p = text->c_str();
    const hid_t a = H5Acreate2(o, name.c_str(), t, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, &p);
    H5Aclose(a);
    H5Tclose(t);
  } else {
    const hid_t a = H5Acreate2(o, name.c_str(), H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT32, &number);
    H5Aclose(a);
  }
  H5Sclose(space);
  H5Oclose(o);
  H5Fclose(f);
}

}  // namespace

class BundleTest : public roctomap::testing::TempDirTest {};

TEST_F(BundleTest, RoundTrip) {
  const BundleContents b = random_bundle(true);
  write_bundle(path("b.h5"), b);
  BundleContents r = read_bundle(path("b.h5"));
  ASSERT_TRUE(r.detector);
  ASSERT_TRUE(r.fusion);
  expect_same_params(*b.detector_store, *r.detector_store);
  expect_same_params(*b.fusion_store, *r.fusion_store);
  EXPECT_EQ(r.detector->architecture(), "pointnet/3-64-64-64-128-1024/1024-512-256/4");
  EXPECT_EQ(r.fusion->architecture(), "lstm/256-128x2/4");
  EXPECT_EQ(r.class_names, class_names());
  EXPECT_EQ(r.class_colours, b.class_colours);
  EXPECT_EQ(r.class_map_yaml, b.class_map_yaml);
  EXPECT_EQ(pipeline_config_json(r.config), pipeline_config_json(b.config));
  EXPECT_EQ(r.config.detector.cluster.band_widths, (std::vector<float>{5, 5, 30}));
  EXPECT_EQ(r.config.occupancy.resolution, 0.2);
  EXPECT_EQ(r.config.mntd, "100f");
  EXPECT_EQ(r.config.fusion, "lstm");
  // The models read back are usable: the stores outlive a move of the contents.
  BundleContents moved = std::move(r);
  EXPECT_EQ(&moved.detector->store(), moved.detector_store.get());
}

TEST_F(BundleTest, DefaultConfigIsThePapers) {
  const BundleContents b = BundleContents::with_default_models(false);
  EXPECT_EQ(b.config.mntd, "1d");
  EXPECT_EQ(b.config.fusion, "nap");
  EXPECT_EQ(b.config.occupancy.resolution, 0.4);
  const nlohmann::json j = pipeline_config_json(b.config);
  EXPECT_EQ(j["map"]["retention_s"].get<double>(), 300.0);
  EXPECT_EQ(j["detector"]["max_points_per_cluster"].get<int>(), 64);
  nlohmann::json missing = j;
  missing["detector"]["ground"].erase("max_step");
  try {
    pipeline_config_from_json(missing);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("detector.ground.max_step"), std::string::npos) << e.what();
  }
}

// The clustering's band merge is part of the config; a bundle written before
// it (no key) clustered band by band and reads back so.
TEST_F(BundleTest, BandMergeTravelsAndOlderBundlesClusterBandByBand) {
  const BundleContents b = BundleContents::with_default_models(false);
  ASSERT_TRUE(b.config.detector.cluster.merge_across_bands);
  nlohmann::json j = pipeline_config_json(b.config);
  EXPECT_TRUE(j["detector"]["cluster"]["merge_across_bands"].get<bool>());
  EXPECT_TRUE(pipeline_config_from_json(j).detector.cluster.merge_across_bands);
  j["detector"]["cluster"]["merge_across_bands"] = false;
  EXPECT_FALSE(pipeline_config_from_json(j).detector.cluster.merge_across_bands);
  j["detector"]["cluster"].erase("merge_across_bands");
  EXPECT_FALSE(pipeline_config_from_json(j).detector.cluster.merge_across_bands);
  j["detector"]["cluster"]["merge_across_bands"] = "yes";
  EXPECT_THROW(pipeline_config_from_json(j), std::invalid_argument);
}

// The detector's input frame travels too; a bundle written before it
// (detectors trained on centred clusters) runs centred.
TEST_F(BundleTest, InputFrameTravelsAndOlderBundlesRunCentred) {
  const BundleContents b = BundleContents::with_default_models(false);
  ASSERT_TRUE(b.config.detector.z_from_ground);
  nlohmann::json j = pipeline_config_json(b.config);
  EXPECT_TRUE(j["detector"]["z_from_ground"].get<bool>());
  EXPECT_TRUE(pipeline_config_from_json(j).detector.z_from_ground);
  j["detector"]["z_from_ground"] = false;
  EXPECT_FALSE(pipeline_config_from_json(j).detector.z_from_ground);
  j["detector"].erase("z_from_ground");
  EXPECT_FALSE(pipeline_config_from_json(j).detector.z_from_ground);
  j["detector"]["z_from_ground"] = 1.5;
  EXPECT_THROW(pipeline_config_from_json(j), std::invalid_argument);
}

TEST_F(BundleTest, BayesOnlyBundleHasNoFusion) {
  const BundleContents b = random_bundle(false);
  write_bundle(path("bayes.h5"), b);
  const BundleContents r = read_bundle(path("bayes.h5"));
  EXPECT_FALSE(r.fusion);
  EXPECT_FALSE(r.fusion_store);
  expect_same_params(*b.detector_store, *r.detector_store);
}

TEST_F(BundleTest, RefusesAnotherVersion) {
  write_bundle(path("b.h5"), random_bundle(true));
  set_attr(path("b.h5"), "/", "bundle_version", nullptr, 2);
  expect_data_error([&] { read_bundle(path("b.h5")); }, path("b.h5"), "bundle format version 2, this build reads version 1");
}

TEST_F(BundleTest, RefusesAnotherArchitecture) {
  write_bundle(path("d.h5"), random_bundle(true));
  const std::string arch = "pointnet/3-64-128-1024/1024-256/4";
  set_attr(path("d.h5"), "/detector", "architecture", &arch, 0);
  expect_data_error([&] { read_bundle(path("d.h5")); }, path("d.h5"),
                    "detector architecture 'pointnet/3-64-128-1024/1024-256/4', this build runs "
                    "'pointnet/3-64-64-64-128-1024/1024-512-256/4'");
  write_bundle(path("f.h5"), random_bundle(true));
  const std::string lstm = "lstm/256-64x1/4";
  set_attr(path("f.h5"), "/fusion", "architecture", &lstm, 0);
  expect_data_error([&] { read_bundle(path("f.h5")); }, path("f.h5"), "fusion architecture 'lstm/256-64x1/4'");
}

TEST_F(BundleTest, RefusesCorruptWeights) {
  write_bundle(path("b.h5"), random_bundle(true));
  const hid_t f = H5Fopen(path("b.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, "/fusion/params/decoder/bias", H5P_DEFAULT);
  ASSERT_GE(d, 0);
  float v[4];
  H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
  v[2] += 1.0f;
  H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
  H5Dclose(d);
  H5Fclose(f);
  expect_data_error([&] { read_bundle(path("b.h5")); }, path("b.h5"), "checksum mismatch");
}

TEST_F(BundleTest, RefusesForeignFiles) {
  nn::ParamStore store;
  nn::PointNet net(store);
  nn::save_weights(path("weights.h5"), store, {net.architecture(), nn::kWeightsFormatVersion, class_names(), {}});
  expect_data_error([&] { read_bundle(path("weights.h5")); }, path("weights.h5"), "not a roctomap bundle");
  std::ofstream(path("text.h5")) << "hello";
  expect_data_error([&] { read_bundle(path("text.h5")); }, path("text.h5"), "not a readable HDF5 file");
  expect_data_error([&] { read_bundle(path("none.h5")); }, path("none.h5"), "not a readable HDF5 file");
}
