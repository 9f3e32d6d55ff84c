// The fusion strategies (Sec. III-D, Sec. IV-B) and the cell store, against
// hand-computed Bayesian updates and per-cell FusionLstm steps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "mapping/cell_store.hpp"
#include "mapping/fusion.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/params.hpp"
#include "nn/rng.hpp"

namespace roctomap::mapping {
namespace {

using nn::Shape;
using nn::Tensor;

Tensor randn(const Shape& s, nn::Rng& rng, float sd = 1.0f) {
  Tensor t = Tensor::empty(s);
  for (int64_t i = 0; i < t.numel(); ++i) t.at(i) = sd * rng.normal();
  return t;
}

// ---------------------------------------------------------------- Bayesian update (Eq. 1)

TEST(BayesUpdate, TwoObservationsHandComputed) {
  float post[4];
  const float o1[4] = {0.7f, 0.1f, 0.1f, 0.1f}, o2[4] = {0.6f, 0.2f, 0.1f, 0.1f};
  bayes_update(post, o1, 4, 1e-4f, true);  // uniform prior: the posterior is the observation
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(post[k], o1[k], 1e-7);
  bayes_update(post, o2, 4, 1e-4f, false);
  // (0.42, 0.02, 0.01, 0.01) / 0.46
  EXPECT_NEAR(post[0], 0.42 / 0.46, 1e-7);
  EXPECT_NEAR(post[1], 0.02 / 0.46, 1e-7);
  EXPECT_NEAR(post[2], 0.01 / 0.46, 1e-7);
  EXPECT_NEAR(post[3], 0.01 / 0.46, 1e-7);
}

TEST(BayesUpdate, ClampRaisesSmallClassesAndRenormalises) {
  // Same two observations with min 0.05: classes 2 and 3 (0.0217) are fixed at
  // 0.05, the rest scaled to 0.9, which pushes class 1 (0.0409) under 0.05 too;
  // class 0 gets what is left.
  float post[4];
  const float o1[4] = {0.7f, 0.1f, 0.1f, 0.1f}, o2[4] = {0.6f, 0.2f, 0.1f, 0.1f};
  bayes_update(post, o1, 4, 0.05f, true);
  bayes_update(post, o2, 4, 0.05f, false);
  EXPECT_NEAR(post[0], 0.85, 1e-7);
  EXPECT_NEAR(post[1], 0.05, 1e-7);
  EXPECT_NEAR(post[2], 0.05, 1e-7);
  EXPECT_NEAR(post[3], 0.05, 1e-7);
  // One class under: the others keep their ratios and fill 0.95.
  const float o3[4] = {0.5f, 0.3f, 0.19f, 0.01f};
  bayes_update(post, o3, 4, 0.05f, true);
  EXPECT_NEAR(post[0], 0.5 * 0.95 / 0.99, 1e-7);
  EXPECT_NEAR(post[1], 0.3 * 0.95 / 0.99, 1e-7);
  EXPECT_NEAR(post[2], 0.19 * 0.95 / 0.99, 1e-7);
  EXPECT_NEAR(post[3], 0.05, 1e-7);
}

TEST(BayesUpdate, NoClassReachesZeroSoTheMapCanChangeItsMind) {
  float post[4];
  const float car[4] = {0.0f, 1.0f, 0.0f, 0.0f}, background[4] = {1.0f, 0.0f, 0.0f, 0.0f};
  bayes_update(post, car, 4, 1e-4f, true);
  EXPECT_NEAR(post[1], 1 - 3e-4, 1e-7);
  for (int k : {0, 2, 3}) EXPECT_NEAR(post[k], 1e-4, 1e-9);
  // A certain contradicting observation: the clamped 1e-4 of background wins
  // over the 1e-30 that stands for car's 0.
  bayes_update(post, background, 4, 1e-4f, false);
  EXPECT_NEAR(post[0], 1 - 3e-4, 1e-7);
  for (int k : {1, 2, 3}) EXPECT_NEAR(post[k], 1e-4, 1e-9);
  double sum = 0;
  for (float p : post) sum += p;
  EXPECT_NEAR(sum, 1.0, 1e-6);
}

// ---------------------------------------------------------------- cell store

TEST(CellStore, SlotsZeroStateAndKeyOrder) {
  CellStore s(2, 128, 4, true);
  // More than one chunk, keys given in descending order.
  const int n = static_cast<int>(CellStore::kChunkSlots) + 10;
  for (int i = 0; i < n; ++i) {
    const uint32_t slot = s.find_or_add(uint64_t(n - i) * 7);
    ASSERT_EQ(slot, uint32_t(i));
    for (int j = 0; j < 2 * 128; ++j) ASSERT_EQ(s.h(slot)[j], 0.0f);
    for (int j = 0; j < 2 * 128; ++j) ASSERT_EQ(s.c(slot)[j], 0.0f);
    EXPECT_EQ(s.observations(slot), 0);
    s.h(slot)[0] = float(i);
    s.c(slot)[255] = -float(i);
  }
  EXPECT_EQ(s.size(), size_t(n));
  EXPECT_EQ(s.find_or_add(7u * n), 0u);  // existing
  EXPECT_EQ(s.find(7u * 5), n - 5);
  EXPECT_EQ(s.find(3), -1);
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(s.h(i)[0], float(i));
    EXPECT_EQ(s.c(i)[255], -float(i));
  }
  const auto order = s.slots_by_key();
  for (size_t i = 1; i < order.size(); ++i) EXPECT_LT(s.key(order[i - 1]), s.key(order[i]));
  // State is 2 x 2 x 128 floats; probs, key, time, frame, count on top.
  EXPECT_EQ(s.payload_bytes_per_cell(), 2048u + 16u + 32u);
  EXPECT_GE(s.memory_bytes(), 2u * CellStore::kChunkSlots * 2048u);
  CellStore b(0, 0, 4, false);
  EXPECT_EQ(b.payload_bytes_per_cell(), 16u + 32u);
}

// ---------------------------------------------------------------- LSTM fusion

struct Lstm {
  nn::ParamStore store;
  nn::FusionLstm lstm{store};
  Lstm() {
    nn::Rng rng(1);
    lstm.init(rng);
  }
};

// One cell's step, computed alone.
void single_step(const nn::FusionLstm& lstm, const float* x, std::vector<float>& h, std::vector<float>& c,
                 std::vector<float>& probs) {
  const auto& cfg = lstm.config();
  Tensor tx = Tensor::from(std::vector<float>(x, x + cfg.input), Shape{1, cfg.input});
  Tensor th = Tensor::from(h, Shape{cfg.num_layers, 1, cfg.hidden});
  Tensor tc = Tensor::from(c, Shape{cfg.num_layers, 1, cfg.hidden});
  Tensor tp = Tensor::zeros(Shape{1, cfg.num_classes});
  lstm.step(tx, th, tc, tp);
  h.assign(th.data(), th.data() + th.numel());
  c.assign(tc.data(), tc.data() + tc.numel());
  probs.assign(tp.data(), tp.data() + tp.numel());
}

TEST(LstmFusion, BatchedStepEqualsPerCellSteps) {
  Lstm m;
  nn::Rng rng(7);
  const int64_t N = 300, L = 2, H = 128;  // more than one block of 256 cells
  const Tensor x = randn(Shape{N, 256}, rng);
  Tensor h = randn(Shape{L, N, H}, rng, 0.5f), c = randn(Shape{L, N, H}, rng, 0.5f);
  const Tensor h0 = h.clone(), c0 = c.clone();
  Tensor probs = Tensor::zeros(Shape{N, 4});
  m.lstm.step(x, h, c, probs);
  float worst = 0;
  for (int64_t n = 0; n < N; ++n) {
    std::vector<float> hn(L * H), cn(L * H), pn;
    for (int64_t l = 0; l < L; ++l)
      for (int64_t j = 0; j < H; ++j) {
        hn[l * H + j] = h0.at((l * N + n) * H + j);
        cn[l * H + j] = c0.at((l * N + n) * H + j);
      }
    single_step(m.lstm, x.data() + n * 256, hn, cn, pn);
    for (int64_t l = 0; l < L; ++l)
      for (int64_t j = 0; j < H; ++j) {
        worst = std::max(worst, std::abs(hn[l * H + j] - h.at((l * N + n) * H + j)));
        worst = std::max(worst, std::abs(cn[l * H + j] - c.at((l * N + n) * H + j)));
      }
    for (int k = 0; k < 4; ++k) worst = std::max(worst, std::abs(pn[k] - probs.at(n * 4 + k)));
  }
  EXPECT_LT(worst, 1e-5f) << "largest difference between the batched and the per-cell step";
}

ScanObservations make_obs(std::vector<uint64_t> keys, double time, int64_t frame, nn::Rng& rng) {
  ScanObservations o;
  for (uint64_t k : keys) o.keys.push_back(OccupancyMap::unpack(k));
  const auto M = static_cast<int64_t>(keys.size());
  o.features = randn(Shape{M, 256}, rng);
  o.probs = Tensor::full(Shape{M, 4}, 0.25f);
  o.points.assign(keys.size(), 1);
  o.time = time;
  o.frame = frame;
  return o;
}

// Fuses obs through the store and returns the slots.
std::vector<uint32_t> fuse(Fusion& fusion, CellStore& store, const ScanObservations& obs) {
  std::vector<uint32_t> slots;
  for (const auto& k : obs.keys) slots.push_back(store.find_or_add(OccupancyMap::pack(k)));
  fusion.fuse(obs, slots, store);
  return slots;
}

// Cell A is seen at frames 0 and 2 (napped 1), cell B at frames 0 and 3
// (napped 2); with MNTD 1f A keeps its state and B starts again from zeros.
TEST(LstmFusion, NapKeepsWithinMntdAndResetsBeyond) {
  Lstm m;
  nn::Rng rng(3);
  CellStore store(2, 128, 4, true);
  Fusion fusion(FusionType::kNap, Mntd::frames(1), 1e-4f, &m.lstm);
  const uint64_t A = 11, B = 22;
  const ScanObservations s0 = make_obs({A, B}, 0.0, 0, rng);
  const ScanObservations s2 = make_obs({A}, 0.2, 2, rng);
  const ScanObservations s3 = make_obs({B}, 0.3, 3, rng);
  fuse(fusion, store, s0);
  fuse(fusion, store, s2);
  fuse(fusion, store, s3);

  const std::vector<float> zero(2 * 128, 0.0f);
  std::vector<float> ha = zero, ca = zero, pa, hb = zero, cb = zero, pb;
  single_step(m.lstm, s0.features.data(), ha, ca, pa);
  single_step(m.lstm, s2.features.data(), ha, ca, pa);  // continued
  hb = zero, cb = zero;
  single_step(m.lstm, s3.features.data(), hb, cb, pb);  // reset: a fresh step on zeros
  const uint32_t a = store.find(A), b = store.find(B);
  for (int j = 0; j < 256; ++j) {
    EXPECT_NEAR(store.h(a)[j], ha[j], 1e-6);
    EXPECT_NEAR(store.c(a)[j], ca[j], 1e-6);
    EXPECT_NEAR(store.h(b)[j], hb[j], 1e-6);
    EXPECT_NEAR(store.c(b)[j], cb[j], 1e-6);
  }
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(store.probs(b)[k], pb[k], 1e-6);
  EXPECT_EQ(store.observations(a), 2);
  EXPECT_EQ(store.last_frame(a), 2);
  EXPECT_EQ(store.last_time(b), 0.3);
}

// The ordinary LSTM keeps a state only from one frame to the next.
TEST(LstmFusion, PlainLstmResetsAfterOneMissedFrame) {
  Lstm m;
  nn::Rng rng(4);
  CellStore store(2, 128, 4, true);
  Fusion fusion(FusionType::kLstm, Mntd::infinite(), 1e-4f, &m.lstm);  // the MNTD is ignored
  const uint64_t A = 5, B = 6;
  const ScanObservations s0 = make_obs({A, B}, 0.0, 0, rng);
  const ScanObservations s1 = make_obs({A}, 0.1, 1, rng);
  const ScanObservations s2 = make_obs({B}, 0.2, 2, rng);
  fuse(fusion, store, s0);
  fuse(fusion, store, s1);
  fuse(fusion, store, s2);
  const std::vector<float> zero(2 * 128, 0.0f);
  std::vector<float> ha = zero, ca = zero, pa, hb = zero, cb = zero, pb;
  single_step(m.lstm, s0.features.data(), ha, ca, pa);
  single_step(m.lstm, s1.features.data(), ha, ca, pa);  // consecutive frames: continued
  single_step(m.lstm, s2.features.data(), hb, cb, pb);  // frame 1 missed: reset
  const uint32_t a = store.find(A), b = store.find(B);
  for (int j = 0; j < 256; ++j) {
    EXPECT_NEAR(store.h(a)[j], ha[j], 1e-6);
    EXPECT_NEAR(store.h(b)[j], hb[j], 1e-6);
    EXPECT_NEAR(store.c(b)[j], cb[j], 1e-6);
  }
}

TEST(BayesFusion, FusesThroughTheStoreFromAUniformPrior) {
  nn::Rng rng(5);
  CellStore store(0, 0, 4, false);
  Fusion fusion(FusionType::kBayes, Mntd::frames(0), 1e-4f, nullptr);
  ScanObservations s0 = make_obs({1, 2}, 0.0, 0, rng);
  const float o1[8] = {0.7f, 0.1f, 0.1f, 0.1f, 0.25f, 0.25f, 0.25f, 0.25f};
  std::memcpy(s0.probs.data(), o1, sizeof o1);
  ScanObservations s5 = make_obs({1}, 100.0, 5, rng);  // far beyond any MNTD: Bayes never resets
  const float o2[4] = {0.6f, 0.2f, 0.1f, 0.1f};
  std::memcpy(s5.probs.data(), o2, sizeof o2);
  fuse(fusion, store, s0);
  fuse(fusion, store, s5);
  const uint32_t a = store.find(1), b = store.find(2);
  EXPECT_NEAR(store.probs(a)[0], 0.42 / 0.46, 1e-7);
  EXPECT_NEAR(store.probs(a)[3], 0.01 / 0.46, 1e-7);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(store.probs(b)[k], 0.25, 1e-7);
  EXPECT_EQ(store.observations(a), 2);
  EXPECT_EQ(store.observations(b), 1);
}

TEST(Fusion, TypesByName) {
  EXPECT_EQ(parse_fusion_type("nap"), FusionType::kNap);
  EXPECT_EQ(parse_fusion_type("lstm"), FusionType::kLstm);
  EXPECT_EQ(parse_fusion_type("bayes"), FusionType::kBayes);
  for (auto t : {FusionType::kNap, FusionType::kLstm, FusionType::kBayes})
    EXPECT_EQ(parse_fusion_type(fusion_type_name(t)), t);
  EXPECT_THROW(parse_fusion_type("gru"), std::invalid_argument);
  EXPECT_THROW(Fusion(FusionType::kNap, Mntd::infinite(), 1e-4f, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace roctomap::mapping
