// Detector training: it learns the simulated classes, and an interrupted run
// resumed from its checkpoint ends with exactly the weights of an
// uninterrupted one.
#include <gtest/gtest.h>
#include <omp.h>

#include <filesystem>

#include "nn/weights_io.hpp"
#include "core/classes.hpp"
#include "train/detector_training.hpp"

namespace fs = std::filesystem;
using namespace roctomap;

namespace {

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("roctomap_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

DetectorTrainConfig small_config(const fs::path& dir, int epochs) {
  DetectorTrainConfig cfg;
  cfg.epochs = epochs;
  cfg.batch = 16;
  cfg.out_dir = dir.string();
  cfg.progress = false;
  cfg.seed = 7;
  return cfg;
}

std::vector<float> trained_weights(const fs::path& dir) {
  nn::ParamStore store;
  nn::PointNet model(store);
  nn::load_weights((dir / "detector.h5").string(), store, model.architecture());
  return store.flat_values().to_vector();
}

}  // namespace

TEST(DetectorTraining, SimulatedClustersAreClassifiedWellAboveChance) {
  SyntheticObjectConfig sim;
  sim.max_points = 128;
  const auto train = simulate_object_set(120, sim, 1);
  const auto val = simulate_object_set(20, sim, 2);
  nn::ParamStore store;
  nn::PointNet model(store);
  nn::Rng rng(3);
  model.init(rng);
  const fs::path dir = fresh_dir("learn");
  const auto history = train_detector(model, train, val, small_config(dir, 6));
  ASSERT_EQ(history.size(), 6u);
  EXPECT_LT(history.back().train_loss, history.front().train_loss);
  // Four balanced classes: chance is 0.25.
  EXPECT_GT(history.back().val_accuracy, 0.6) << "validation accuracy after 6 epochs";
  for (const char* f : {"detector.h5", "checkpoint.h5", "metrics.csv", "loss.png", "accuracy.png"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  fs::remove_all(dir);
}

// Exact resume, plain and with the pretraining recipe (weight average and
// dropout: the average is optimizer state in the checkpoint, the dropout
// masks come from the epoch's Rng).
class DetectorResume : public ::testing::TestWithParam<bool> {};

TEST_P(DetectorResume, ReachesTheWeightsOfAnUninterruptedRun) {
  const bool recipe = GetParam();
  SyntheticObjectConfig sim;
  sim.max_points = 64;
  const auto train = simulate_object_set(12, sim, 1);
  const auto val = simulate_object_set(4, sim, 2);
  auto fresh_model_run = [&](const fs::path& dir, int epochs, bool resume) {
    nn::ParamStore store;
    nn::PointNet model(store);
    nn::Rng rng(3);
    model.init(rng);
    DetectorTrainConfig cfg = small_config(dir, epochs);
    cfg.resume = resume;
    cfg.steps_per_epoch = 10;
    if (recipe) cfg.ema = 0.99f, cfg.dropout = 0.3f;
    return train_detector(model, train, val, cfg);
  };
  const std::string tag = recipe ? "_recipe" : "";
  const fs::path straight = fresh_dir("straight" + tag), resumed = fresh_dir("resumed" + tag);
  fresh_model_run(straight, 3, false);
  fresh_model_run(resumed, 1, false);  // "interrupted" after one epoch
  const auto history = fresh_model_run(resumed, 3, true);
  ASSERT_EQ(history.size(), 3u);
  const std::vector<float> a = trained_weights(straight), b = trained_weights(resumed);
  ASSERT_EQ(a.size(), b.size());
  size_t differing = 0;
  for (size_t i = 0; i < a.size(); ++i) differing += a[i] != b[i];
  EXPECT_EQ(differing, 0u) << "parameters differ after resume";
  fs::remove_all(straight);
  fs::remove_all(resumed);
}

INSTANTIATE_TEST_SUITE_P(PlainAndRecipe, DetectorResume, ::testing::Bool());

// With weight averaging the saved detector is the average kept in the
// checkpoint's optimizer state, not the last step's weights; validation
// scores the average too.
TEST(DetectorTraining, SavedDetectorIsTheWeightAverage) {
  SyntheticObjectConfig sim;
  sim.max_points = 64;
  const auto train = simulate_object_set(12, sim, 1);
  const auto val = simulate_object_set(8, sim, 2);
  const fs::path dir = fresh_dir("average");
  nn::ParamStore store;
  nn::PointNet model(store);
  nn::Rng rng(3);
  model.init(rng);
  DetectorTrainConfig cfg = small_config(dir, 2);
  cfg.steps_per_epoch = 10;
  cfg.ema = 0.9f;
  const auto history = train_detector(model, train, val, cfg);
  const std::vector<float> saved = trained_weights(dir);
  EXPECT_EQ(store.flat_values().to_vector(), saved) << "the model left in the store is the saved one";

  nn::ParamStore raw;
  nn::PointNet again(raw);
  nn::Adam adam(raw, nn::AdamOptions{.ema = cfg.ema});
  nn::load_checkpoint((dir / "checkpoint.h5").string(), raw, adam, again.architecture());
  EXPECT_EQ(adam.average().to_vector(), saved);
  const std::vector<float> last = raw.flat_values().to_vector();
  size_t differing = 0;
  for (size_t i = 0; i < last.size(); ++i) differing += last[i] != saved[i];
  EXPECT_GT(differing, last.size() / 2) << "the average equals the last weights";
  // The last epoch's validation is the saved model's.
  EXPECT_NEAR(history.back().val_loss, evaluate_clusters(model, val, cfg.batch).loss, 1e-5);
  fs::remove_all(dir);
}

// The weights do not depend on the thread count, fixed or chosen step by step
// by the thread governor: choosing it changes only the time.
TEST(DetectorTraining, SameWeightsOnOneThreadAndOnThreadsChosenPerStep) {
  SyntheticObjectConfig sim;
  sim.max_points = 64;
  const auto train = simulate_object_set(24, sim, 1);
  const auto val = simulate_object_set(4, sim, 2);
  const int caller = omp_get_max_threads();
  auto run = [&](const fs::path& dir, int threads, bool adaptive) {
    omp_set_num_threads(threads);
    nn::ParamStore store;
    nn::PointNet model(store);
    nn::Rng rng(3);
    model.init(rng);
    DetectorTrainConfig cfg = small_config(dir, 2);
    cfg.steps_per_epoch = 12;
    cfg.adaptive_threads = adaptive;
    train_detector(model, train, val, cfg);
    EXPECT_EQ(omp_get_max_threads(), threads) << "the caller's thread count is restored";
    return trained_weights(dir);
  };
  const fs::path one = fresh_dir("one_thread"), chosen = fresh_dir("chosen_threads");
  const std::vector<float> a = run(one, 1, false), b = run(chosen, 2, true);
  omp_set_num_threads(caller);
  ASSERT_EQ(a.size(), b.size());
  size_t differing = 0;
  for (size_t i = 0; i < a.size(); ++i) differing += a[i] != b[i];
  EXPECT_EQ(differing, 0u);
  fs::remove_all(one);
  fs::remove_all(chosen);
}
