// The batch plan of fusion training: every sequence once per epoch, rows
// longest first, bucketing cuts the padding, the plan depends on (seed,
// epoch) alone; and training with the bucketed plan still learns and gives
// the same bits for one and two threads.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <numeric>

#include "common/temp_dir_test.hpp"
#include "nn/optim.hpp"
#include "train/fusion_batches.hpp"
#include "train/fusion_training.hpp"

using namespace roctomap;
using roctomap::nn::Rng;

namespace {

// Sequences of lengths 1 to max_len (uniform), features and targets random.
ObservationSet random_set(int sequences, int max_len, int64_t dim, uint64_t seed) {
  ObservationSet set;
  set.feature_dim = dim;
  Rng rng(seed);
  for (int s = 0; s < sequences; ++s) {
    const int64_t len = 1 + static_cast<int64_t>(rng.below(max_len));
    std::vector<float> f(len * dim);
    for (float& v : f) v = rng.uniform(-1.0f, 1.0f);
    std::vector<double> t(len);
    std::vector<int64_t> fr(len);
    std::vector<int32_t> y(len);
    for (int64_t i = 0; i < len; ++i) {
      t[i] = static_cast<double>(i);
      fr[i] = i;
      y[i] = static_cast<int32_t>(rng.below(4));
    }
    set.add_sequence({static_cast<uint16_t>(s), 0, 0}, f.data(), t.data(), fr.data(), y.data(), len);
  }
  return set;
}

// Row-steps a plan runs with the finished rows dropped at each segment.
int64_t processed(const std::vector<FusionBatch>& plan, int64_t segment) {
  int64_t n = 0;
  for (const FusionBatch& b : plan)
    for (int64_t t0 = 0; t0 < b.steps(); t0 += segment)
      n += b.rows_at(t0) * (std::min(b.steps(), t0 + segment) - t0);
  return n;
}

}  // namespace

TEST(FusionBatches, EverySequenceOnceRowsLongestFirst) {
  const ObservationSet set = random_set(1000, 60, 2, 1);
  for (int pool : {0, 1, 8, 64}) {
    const FusionBatchPlan plan{.batch = 32, .random_start = true, .pool = pool, .seed = 5};
    const std::vector<FusionBatch> batches = plan_fusion_batches(set, plan, 3);
    std::vector<int> seen(set.size(), 0);
    for (const FusionBatch& b : batches) {
      ASSERT_LE(b.seqs.size(), 32u);
      ASSERT_EQ(b.starts.size(), b.seqs.size());
      for (size_t r = 0; r < b.seqs.size(); ++r) {
        ++seen[b.seqs[r]];
        EXPECT_GE(b.starts[r], 0);
        EXPECT_LT(b.starts[r], set.length(b.seqs[r]));
        EXPECT_EQ(b.remaining[r], set.length(b.seqs[r]) - b.starts[r]);
        if (r > 0) {
          EXPECT_LE(b.remaining[r], b.remaining[r - 1]) << "pool " << pool;
        }
      }
      // rows_at: the rows with a remainder beyond t.
      for (int64_t t : {int64_t{0}, b.steps() / 2, b.steps()}) {
        const int64_t n = b.rows_at(t);
        for (int64_t r = 0; r < static_cast<int64_t>(b.remaining.size()); ++r) EXPECT_EQ(r < n, b.remaining[r] > t);
      }
    }
    EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int c) { return c == 1; })) << "pool " << pool;
  }
}

TEST(FusionBatches, SameStartsForEveryPoolAndTheSamePlanPerSeedAndEpoch) {
  const ObservationSet set = random_set(500, 40, 2, 2);
  auto starts_of = [&](int pool, uint64_t seed, int epoch) {
    std::vector<int64_t> st(set.size(), -1);
    for (const FusionBatch& b : plan_fusion_batches(set, {.batch = 16, .pool = pool, .seed = seed}, epoch))
      for (size_t r = 0; r < b.seqs.size(); ++r) st[b.seqs[r]] = b.starts[r];
    return st;
  };
  EXPECT_EQ(starts_of(0, 1, 0), starts_of(64, 1, 0));
  EXPECT_NE(starts_of(64, 1, 0), starts_of(64, 1, 1));
  EXPECT_NE(starts_of(64, 1, 0), starts_of(64, 2, 0));
  const auto a = plan_fusion_batches(set, {.batch = 16, .pool = 8, .seed = 1}, 4);
  const auto b = plan_fusion_batches(set, {.batch = 16, .pool = 8, .seed = 1}, 4);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].seqs, b[i].seqs);
}

TEST(FusionBatches, BucketingCutsThePadding) {
  // Lengths 1..100 with random starts: unsorted batches run mostly padding.
  const ObservationSet set = random_set(4000, 100, 2, 3);
  const auto plain = plan_fusion_batches(set, {.batch = 32, .pool = 0, .seed = 1}, 0);
  const auto bucketed = plan_fusion_batches(set, {.batch = 32, .pool = 64, .seed = 1}, 0);
  int64_t observed = 0;
  for (const FusionBatch& b : plain) observed += std::accumulate(b.remaining.begin(), b.remaining.end(), int64_t{0});
  const double plain_ratio = static_cast<double>(processed(plain, 50)) / observed;
  const double bucketed_ratio = static_cast<double>(processed(bucketed, 50)) / observed;
  std::printf("row-steps run per step trained: plain %.2f, bucketed %.2f\n", plain_ratio, bucketed_ratio);
  EXPECT_GT(plain_ratio, 2.0);
  EXPECT_LT(bucketed_ratio, 1.15);
}

class FusionEpochThreads : public roctomap::testing::TempDirTest {};

TEST_F(FusionEpochThreads, OneAndTwoThreadsGiveTheSameBits) {
  const ObservationSet set = random_set(300, 40, 16, 4);
  FusionTrainConfig cfg;
  cfg.batch = 32;
  cfg.segment = 10;
  cfg.progress = false;
  const std::vector<FusionBatch> plan = plan_fusion_batches(set, batch_plan(cfg), 0);
  std::vector<std::vector<float>> weights;
  std::vector<double> losses;
  const int saved = omp_get_max_threads();
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    nn::ParamStore store;
    nn::FusionLstm model(store, {.input = 16, .hidden = 64, .num_layers = 2, .num_classes = 4});
    Rng rng(9);
    model.init(rng);
    nn::Adam adam(store, nn::AdamOptions{.lr = cfg.lr});
    const FusionEpochTrain tr = train_fusion_epoch(model, adam, set, plan, cfg);
    EXPECT_EQ(tr.observed, set.observations() - std::accumulate(plan.begin(), plan.end(), int64_t{0},
                                                                 [](int64_t a, const FusionBatch& b) {
                                                                   int64_t skipped = 0;
                                                                   for (int64_t s : b.starts) skipped += s;
                                                                   return a + skipped;
                                                                 }));
    EXPECT_GT(tr.optimizer_steps, static_cast<int64_t>(plan.size()) - 1);
    weights.push_back(store.flat_values().to_vector());
    losses.push_back(tr.loss);
  }
  omp_set_num_threads(saved);
  EXPECT_EQ(losses[0], losses[1]);
  EXPECT_TRUE(weights[0] == weights[1]) << "1 and 2 threads trained different weights";
}

TEST(FusionBatches, PackedBatchHoldsTheRunningRowsOfThePaddedOne) {
  ObservationSet set = random_set(40, 30, 3, 6);
  for (size_t i = 0; i < set.frame.size(); ++i) set.frame[i] = static_cast<int64_t>(i * (i % 3));  // gaps
  const auto plan = plan_fusion_batches(set, {.batch = 8, .pool = 0, .seed = 2}, 0);
  const mapping::Mntd mntd = mapping::Mntd::parse("5f");
  int64_t resets = 0;
  for (const FusionBatch& fb : plan)
    for (int64_t t0 = 0; t0 < fb.steps(); t0 += 7) {
      const int64_t t1 = std::min(fb.steps(), t0 + 7), B = static_cast<int64_t>(fb.seqs.size());
      const SequenceBatch pad = make_sequence_batch(set, fb.seqs, fb.starts, t0, t1, mntd);
      const PackedSequenceBatch pk = make_packed_batch(set, fb.seqs, fb.starts, t0, t1, mntd);
      ASSERT_EQ(static_cast<int64_t>(pk.batch_sizes.size()), t1 - t0);
      EXPECT_EQ(pk.observed(), pad.observed);
      int64_t row = 0;
      for (int64_t t = 0; t < t1 - t0; ++t) {
        EXPECT_EQ(pk.batch_sizes[t], fb.rows_at(t0 + t));
        for (int64_t b = 0; b < B; ++b) {
          const int64_t r = t * B + b;
          if (b >= pk.batch_sizes[t]) {
            EXPECT_EQ(pad.step[r], 0);
            continue;
          }
          EXPECT_EQ(pad.step[r], 1);
          EXPECT_EQ(pk.target[row], pad.target[r]);
          EXPECT_EQ(pk.reset[row], pad.reset[r]);
          resets += pk.reset[row];
          for (int64_t d = 0; d < 3; ++d) EXPECT_EQ(pk.x.at(row * 3 + d), pad.x.at(r * 3 + d));
          ++row;
        }
      }
      EXPECT_EQ(row, pk.observed());
    }
  EXPECT_GT(resets, 0);
  // Rows out of order (a shorter remainder before a longer one) are refused.
  const FusionBatch& fb = plan.front();
  std::vector<size_t> seqs(fb.seqs.rbegin(), fb.seqs.rend());
  std::vector<int64_t> starts(fb.starts.rbegin(), fb.starts.rend());
  if (fb.remaining.front() > fb.remaining.back()) {
    EXPECT_THROW(make_packed_batch(set, seqs, starts, 0, fb.steps()), std::invalid_argument);
  }
}

TEST(FusionEpochPacked, TrainsTheSameWeightsAsPaddedSegmentsUpToRounding) {
  const ObservationSet set = random_set(200, 40, 16, 7);
  FusionTrainConfig cfg;
  cfg.batch = 16;
  cfg.segment = 10;
  cfg.progress = false;
  cfg.adaptive_threads = false;
  const std::vector<FusionBatch> plan = plan_fusion_batches(set, batch_plan(cfg), 0);
  std::vector<std::vector<float>> weights;
  std::vector<FusionEpochTrain> runs;
  for (bool packed : {false, true}) {
    cfg.packed = packed;
    nn::ParamStore store;
    nn::FusionLstm model(store, {.input = 16, .hidden = 32, .num_layers = 2, .num_classes = 4});
    Rng rng(9);
    model.init(rng);
    nn::Adam adam(store, nn::AdamOptions{.lr = cfg.lr});
    runs.push_back(train_fusion_epoch(model, adam, set, plan, cfg));
    weights.push_back(store.flat_values().to_vector());
  }
  EXPECT_EQ(runs[0].observed, runs[1].observed);
  EXPECT_EQ(runs[0].optimizer_steps, runs[1].optimizer_steps);
  EXPECT_EQ(runs[1].processed, runs[1].observed) << "packed segments run no padding";
  EXPECT_GT(runs[0].processed, runs[0].observed);
  EXPECT_NEAR(runs[0].loss, runs[1].loss, 1e-5);
  float moved = 0;
  nn::ParamStore init_store;
  nn::FusionLstm init(init_store, {.input = 16, .hidden = 32, .num_layers = 2, .num_classes = 4});
  Rng rng(9);
  init.init(rng);
  const std::vector<float> w0 = init_store.flat_values().to_vector();
  for (size_t i = 0; i < w0.size(); ++i) {
    moved = std::max(moved, std::abs(weights[0][i] - w0[i]));
    EXPECT_NEAR(weights[1][i], weights[0][i], 2e-5f) << "weight " << i;
  }
  EXPECT_GT(moved, 1e-3f) << "the epoch trained nothing";
}
