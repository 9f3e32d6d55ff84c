// The fusion strategies (Sec. III-D, Sec. IV-B) and the cell store, against
// hand-computed Bayesian updates and per-cell FusionLstm steps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <utility>
#include <vector>

#include "core/half.hpp"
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

// h and c [layers][hidden] of a slot, in fp32.
std::pair<std::vector<float>, std::vector<float>> state_of(const CellStore& s, uint32_t slot) {
  std::vector<float> h(static_cast<size_t>(s.layers() * s.hidden())), c(h.size());
  s.read_state(slot, h.data(), c.data());
  return {h, c};
}

TEST(CellStore, SlotsZeroStateAndKeyOrder) {
  CellStore s(2, 128, 4, true);
  // More than one chunk, keys given in descending order.
  const int n = static_cast<int>(CellStore::kChunkSlots) + 10;
  std::vector<float> row(128, 0.0f);
  for (int i = 0; i < n; ++i) {
    const uint32_t slot = s.find_or_add(uint64_t(n - i) * 7);
    ASSERT_EQ(slot, uint32_t(i));
    const auto [h, c] = state_of(s, slot);
    for (int j = 0; j < 2 * 128; ++j) ASSERT_EQ(h[j], 0.0f);
    for (int j = 0; j < 2 * 128; ++j) ASSERT_EQ(c[j], 0.0f);
    EXPECT_EQ(s.observations(slot), 0);
    row[0] = float(i), row[127] = 0.0f;
    s.write_row(slot, 0, row.data());  // h of layer 0
    row[0] = 0.0f, row[127] = -float(i);
    s.write_row(slot, 3, row.data());  // c of layer 1
  }
  EXPECT_EQ(s.size(), size_t(n));
  EXPECT_EQ(s.find_or_add(7u * n), 0u);  // existing
  EXPECT_EQ(s.find(7u * 5), n - 5);
  EXPECT_EQ(s.find(3), -1);
  for (int i = 0; i < n; ++i) {
    const auto [h, c] = state_of(s, i);
    EXPECT_EQ(h[0], float(i));
    EXPECT_EQ(c[255], -float(i));
    EXPECT_EQ(static_cast<const float*>(s.state_data(i))[0], float(i));  // as stored: h first
  }
  const auto order = s.slots_by_key();
  for (size_t i = 1; i < order.size(); ++i) EXPECT_LT(s.key(order[i - 1]), s.key(order[i]));
  // State is 2 x 2 x 128 floats; probs, key, time, frame, count on top.
  EXPECT_EQ(s.payload_bytes_per_cell(), 2048u + 16u + 32u);
  EXPECT_GE(s.memory_bytes(), 2u * CellStore::kChunkSlots * 2048u);
  CellStore b(0, 0, 4, false);
  EXPECT_EQ(b.payload_bytes_per_cell(), 16u + 32u);
}

// 16-bit stores round what they are given to nearest even and give it back
// widened, row by row, across chunks; the payload is 1 KiB of state plus the rest.
TEST(CellStore, SixteenBitStatesRoundAndWiden) {
  nn::Rng rng(9);
  for (const StatePrecision p : {StatePrecision::kF16, StatePrecision::kBF16}) {
    SCOPED_TRACE(state_precision_name(p));
    CellStore s(2, 128, 4, true, p);
    const auto narrow = [p](float v) { return p == StatePrecision::kF16 ? core::float_to_half(v) : core::float_to_bf16(v); };
    const auto widen = [p](uint16_t v) { return p == StatePrecision::kF16 ? core::half_to_float(v) : core::bf16_to_float(v); };
    const uint32_t n = CellStore::kChunkSlots + 3;
    std::vector<std::vector<float>> given(n);
    for (uint32_t i = 0; i < n; ++i) {
      ASSERT_EQ(s.find_or_add(i), i);
      given[i].resize(4 * 128);
      for (float& v : given[i]) v = 3.0f * rng.normal();
      for (int r = 0; r < 4; ++r) s.write_row(i, r, given[i].data() + r * 128);
    }
    for (uint32_t i : {0u, 1u, uint32_t(CellStore::kChunkSlots), n - 1}) {
      const auto [h, c] = state_of(s, i);
      const auto* raw = static_cast<const uint16_t*>(s.state_data(i));
      for (int j = 0; j < 256; ++j) {
        ASSERT_EQ(raw[j], narrow(given[i][j])) << i << " " << j;
        ASSERT_EQ(h[j], widen(narrow(given[i][j])));
        ASSERT_EQ(c[j], widen(narrow(given[i][256 + j])));
        // Round to nearest: within half a unit in the last place (2^-11 / 2^-8 relative).
        ASSERT_LE(std::abs(h[j] - given[i][j]), std::abs(given[i][j]) * (p == StatePrecision::kF16 ? 0x1p-11f : 0x1p-8f));
      }
    }
    // A cell state beyond fp16's range is kept at its largest finite value
    // (bf16 has fp32's range), so the next step sees no inf.
    std::vector<float> big(128, 1e6f);
    s.write_row(1, 2, big.data());
    EXPECT_EQ(state_of(s, 1).second[5], p == StatePrecision::kF16 ? 65504.0f : widen(narrow(1e6f)));
    s.zero_state(1);
    EXPECT_EQ(state_of(s, 1).first, std::vector<float>(256, 0.0f));
    EXPECT_EQ(state_of(s, 1).second, std::vector<float>(256, 0.0f));
    EXPECT_EQ(s.payload_bytes_per_cell(), 1024u + 16u + 32u);
    EXPECT_LE(s.payload_bytes_per_cell(), 1100u);  // issue 15: at most 1,100 bytes per cell
    EXPECT_GE(s.memory_bytes(), 2u * CellStore::kChunkSlots * 1024u);
    EXPECT_LT(s.memory_bytes(), 2u * CellStore::kChunkSlots * 2048u);
  }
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
  const auto [sha, sca] = state_of(store, a);
  const auto [shb, scb] = state_of(store, b);
  for (int j = 0; j < 256; ++j) {
    EXPECT_NEAR(sha[j], ha[j], 1e-6);
    EXPECT_NEAR(sca[j], ca[j], 1e-6);
    EXPECT_NEAR(shb[j], hb[j], 1e-6);
    EXPECT_NEAR(scb[j], cb[j], 1e-6);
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
  const auto [sha, sca] = state_of(store, a);
  const auto [shb, scb] = state_of(store, b);
  for (int j = 0; j < 256; ++j) {
    EXPECT_NEAR(sha[j], ha[j], 1e-6);
    EXPECT_NEAR(shb[j], hb[j], 1e-6);
    EXPECT_NEAR(scb[j], cb[j], 1e-6);
  }
}

// With a 16-bit store, the fusion is the fp32 step on the state rounded to
// 16 bits after every step: the same batched steps through an fp32 store
// whose states are rounded in place after each scan give the same bits.
TEST(LstmFusion, SixteenBitStoreRoundsBetweenFp32Steps) {
  Lstm m;
  for (const StatePrecision p : {StatePrecision::kF16, StatePrecision::kBF16}) {
    SCOPED_TRACE(state_precision_name(p));
    nn::Rng rng(6);
    CellStore store(2, 128, 4, true, p), rounded(2, 128, 4, true), exact(2, 128, 4, true);
    Fusion fusion(FusionType::kNap, Mntd::infinite(), 1e-4f, &m.lstm);
    std::vector<float> row(128);
    for (int t = 0; t < 20; ++t) {
      const ScanObservations o = make_obs({42, 43, 44}, 0.1 * t, t, rng);
      fuse(fusion, store, o);
      fuse(fusion, rounded, o);
      fuse(fusion, exact, o);
      for (uint32_t slot = 0; slot < rounded.size(); ++slot)
        for (int r = 0; r < 4; ++r) {
          rounded.read_row(slot, r, row.data());
          for (float& x : row)
            x = p == StatePrecision::kF16 ? core::half_to_float(core::float_to_half(x))
                                          : core::bf16_to_float(core::float_to_bf16(x));
          rounded.write_row(slot, r, row.data());
        }
    }
    float drift = 0;
    for (uint32_t slot = 0; slot < 3; ++slot) {
      const auto [sh, sc] = state_of(store, slot);
      const auto [rh, rc] = state_of(rounded, slot);
      const auto [eh, ec] = state_of(exact, slot);
      ASSERT_EQ(sh, rh);
      ASSERT_EQ(sc, rc);
      for (int k = 0; k < 4; ++k) ASSERT_EQ(store.probs(slot)[k], rounded.probs(slot)[k]);
      for (int j = 0; j < 256; ++j) drift = std::max({drift, std::abs(sh[j] - eh[j]), std::abs(sc[j] - ec[j])});
    }
    EXPECT_GT(drift, 0.0f);   // the rounding is there ...
    EXPECT_LT(drift, 0.05f);  // ... and stays small over 20 steps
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
