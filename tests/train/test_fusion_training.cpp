// Training the Nap-LSTM on observation sequences: memory beats a memoryless
// classifier where the answer needs memory, padding is inert, resume is
// bit-exact, and early stopping keeps the best epoch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "common/temp_dir_test.hpp"
#include "nn/weights_io.hpp"
#include "train/fusion_training.hpp"

using namespace roctomap;
using roctomap::nn::FusionLstm;
using roctomap::nn::FusionLstmConfig;
using roctomap::nn::ParamStore;
using roctomap::nn::Rng;

namespace {

constexpr int64_t kDim = 8;
const FusionLstmConfig kSmall{.input = kDim, .hidden = 16, .num_layers = 2, .num_classes = 4};

// The memory task: each sequence is one cell of class c (its target at every
// step). Its first observation, and each later one with probability
// p_signal, carries the class (one-hot in the first four features); every
// other observation is noise in the last four features alone. A classifier
// that sees one observation at a time can only guess on noise observations.
struct MemoryTask {
  ObservationSet set;
  double memoryless_bound = 0;  // best possible accuracy without memory
};
MemoryTask memory_task(int sequences, int min_len, int max_len, double p_signal, uint64_t seed,
                       int target_shift = 0) {
  MemoryTask task;
  task.set.feature_dim = kDim;
  Rng rng(seed);
  int64_t signal = 0, total = 0;
  std::vector<int64_t> noise_per_class(kNumClasses, 0);
  for (int s = 0; s < sequences; ++s) {
    const int c = static_cast<int>(rng.below(kNumClasses));
    const int len = min_len + static_cast<int>(rng.below(max_len - min_len + 1));
    std::vector<float> f(len * kDim, 0.0f);
    std::vector<double> t(len);
    std::vector<int64_t> fr(len);
    std::vector<int32_t> y(len, (c + target_shift) % kNumClasses);
    for (int i = 0; i < len; ++i) {
      const bool sig = i == 0 || rng.uniform() < p_signal;
      if (sig)
        f[i * kDim + c] = 1.0f;
      else
        ++noise_per_class[y[i]];
      for (int d = 4; d < kDim; ++d) f[i * kDim + d] = rng.uniform(-0.5f, 0.5f);
      t[i] = 100.0 * i;
      fr[i] = 3 * i;  // two frames napped between observations
      signal += sig;
      ++total;
    }
    task.set.add_sequence({static_cast<uint16_t>(s), 0, 0}, f.data(), t.data(), fr.data(), y.data(), len);
  }
  // Signal observations right, noise observations the most common class.
  task.memoryless_bound =
      static_cast<double>(signal + *std::max_element(noise_per_class.begin(), noise_per_class.end())) / total;
  return task;
}

FusionTrainConfig quick_config(const std::string& out) {
  FusionTrainConfig cfg;
  cfg.epochs = 3;
  cfg.lr = 0.01f;
  cfg.batch = 16;
  cfg.segment = 6;
  cfg.patience = 0;
  cfg.out_dir = out;
  cfg.progress = false;
  return cfg;
}

std::vector<float> weights_of(FusionLstm& model) { return model.store().flat_values().to_vector(); }

}  // namespace

class FusionTraining : public roctomap::testing::TempDirTest {};

TEST_F(FusionTraining, TheLstmRemembersWhatAMemorylessClassifierCannot) {
  const MemoryTask train = memory_task(384, 6, 16, 0.15, 1);
  const MemoryTask val = memory_task(128, 6, 16, 0.15, 2);
  FusionTrainConfig cfg = quick_config(path("nap"));
  cfg.epochs = 12;
  cfg.segment = 5;  // sequences span several segments: memory crosses them in the carried state

  ParamStore store;
  FusionLstm model(store, kSmall);
  Rng rng(3);
  model.init(rng);
  const FusionTrainResult r = train_fusion(model, train.set, val.set, cfg);
  const SequenceEval ev = evaluate_sequences(model, val.set);

  // The same network made memoryless: a training MNTD of 0 frames resets its
  // state before every observation (they are three frames apart).
  FusionTrainConfig cfg0 = cfg;
  cfg0.out_dir = path("memoryless");
  cfg0.mntd = mapping::Mntd::frames(0);
  ParamStore store0;
  FusionLstm model0(store0, kSmall);
  Rng rng0(3);
  model0.init(rng0);
  train_fusion(model0, train.set, val.set, cfg0);
  const SequenceEval ev0 = evaluate_sequences(model0, val.set, 256, 50, mapping::Mntd::frames(0));

  std::printf("memory task: Nap-LSTM %.3f, memoryless LSTM %.3f, memoryless bound %.3f\n", ev.accuracy, ev0.accuracy,
              val.memoryless_bound);
  EXPECT_LE(ev0.accuracy, val.memoryless_bound + 0.02) << "memoryless bound " << val.memoryless_bound;
  EXPECT_GT(ev.accuracy, val.memoryless_bound + 0.25)
      << "Nap-LSTM " << ev.accuracy << " vs memoryless bound " << val.memoryless_bound << " (memoryless LSTM "
      << ev0.accuracy << ")";
  EXPECT_GT(ev.accuracy, ev0.accuracy + 0.25);
  EXPECT_DOUBLE_EQ(r.history[r.best_epoch - 1].val_accuracy, ev.accuracy) << "validation = evaluate_sequences";
  EXPECT_EQ(ev.steps, val.set.observations());
}

TEST_F(FusionTraining, PaddedStepsAddNoLossAndLeaveTheStateAlone) {
  // Two sequences of 3 and 7 observations, the second from observation 2:
  // the batch runs 5 steps and row 0 is padding at steps 3 and 4.
  const MemoryTask task = memory_task(2, 3, 3, 0.5, 5);
  ObservationSet set = task.set;
  {
    const MemoryTask longer = memory_task(1, 7, 7, 0.5, 6);
    const int64_t b = longer.set.offsets[0];
    set.add_sequence({9, 9, 9}, longer.set.feature(b), &longer.set.time[b], &longer.set.frame[b],
                     &longer.set.target[b], 7);
  }
  const std::vector<size_t> seqs{0, 2};
  const std::vector<int64_t> starts{0, 2};
  SequenceBatch b = make_sequence_batch(set, seqs, starts, 0, 5);
  ASSERT_EQ(b.x.shape(), (nn::Shape{5, 2, kDim}));
  EXPECT_EQ(b.observed, 3 + 5);
  for (int t = 0; t < 5; ++t) {
    EXPECT_EQ(b.step[t * 2 + 0], t < 3 ? 1 : 0) << "t " << t;
    EXPECT_EQ(b.target[t * 2 + 0], t < 3 ? set.target[t] : kIgnoreLabel) << "t " << t;
    EXPECT_EQ(b.step[t * 2 + 1], 1);
    EXPECT_EQ(b.target[t * 2 + 1], set.target[set.offsets[2] + 2 + t]);
    EXPECT_EQ(b.x.at((t * 2 + 1) * kDim), set.feature(set.offsets[2] + 2 + t)[0]);
  }

  ParamStore store;
  FusionLstm model(store, kSmall);
  Rng rng(7);
  model.init(rng);
  struct Run {
    float loss;
    std::vector<float> grads;
    nn::Lstm::State state;
  };
  auto run = [&](const nn::Tensor& x) {
    nn::Tape tape;
    store.zero_grad();
    Run r{0, {}, model.lstm().zero_state(2)};
    const nn::Var logits = model.forward(&tape, x, r.state, b.step, b.reset);
    nn::NllOptions opt;
    opt.ignore_index = kIgnoreLabel;
    const nn::Var loss = nn::cross_entropy(logits, b.target, opt);
    tape.backward(loss);
    r.loss = loss.value.at(0);
    r.grads = store.flat_grads().to_vector();
    return r;
  };
  const Run clean = run(b.x);
  // Garbage in the padded steps changes nothing.
  nn::Tensor dirty = b.x.clone();
  for (int t = 3; t < 5; ++t)
    for (int64_t d = 0; d < kDim; ++d) dirty.at((t * 2 + 0) * kDim + d) = 100.0f * (d + 1);
  const Run noisy = run(dirty);
  EXPECT_EQ(clean.loss, noisy.loss);
  EXPECT_EQ(clean.grads, noisy.grads);

  // Row 0's final state is the state after its last real step: the same as
  // running sequence 0 alone for 3 steps.
  const std::vector<size_t> only{0};
  const std::vector<int64_t> zero{0};
  const SequenceBatch alone = make_sequence_batch(set, only, zero, 0, 3);
  nn::Lstm::State s1 = model.lstm().zero_state(1);
  model.forward(nullptr, alone.x, s1, alone.step, alone.reset);
  for (size_t l = 0; l < s1.h.size(); ++l)
    for (int64_t j = 0; j < kSmall.hidden; ++j) {
      EXPECT_NEAR(noisy.state.h[l].at(j), s1.h[l].at(j), 1e-6f) << "layer " << l << " unit " << j;
      EXPECT_NEAR(noisy.state.c[l].at(j), s1.c[l].at(j), 1e-6f) << "layer " << l << " unit " << j;
    }
}

TEST_F(FusionTraining, ResetMaskFollowsTheTrainingMntd) {
  // Frames 0, 3, 6, ...: two frames napped before each observation.
  const MemoryTask task = memory_task(1, 4, 4, 0.5, 8);
  const std::vector<size_t> seqs{0};
  const std::vector<int64_t> starts{0};
  const SequenceBatch inf = make_sequence_batch(task.set, seqs, starts, 0, 4);
  const SequenceBatch two = make_sequence_batch(task.set, seqs, starts, 0, 4, mapping::Mntd::frames(2));
  const SequenceBatch one = make_sequence_batch(task.set, seqs, starts, 0, 4, mapping::Mntd::frames(1));
  const SequenceBatch secs = make_sequence_batch(task.set, seqs, starts, 0, 4, mapping::Mntd::seconds(50));
  EXPECT_EQ(inf.reset, (std::vector<uint8_t>{0, 0, 0, 0}));
  EXPECT_EQ(two.reset, (std::vector<uint8_t>{0, 0, 0, 0}));
  EXPECT_EQ(one.reset, (std::vector<uint8_t>{0, 1, 1, 1}));
  EXPECT_EQ(secs.reset, (std::vector<uint8_t>{0, 1, 1, 1}));
}

TEST_F(FusionTraining, ResumeIsBitExact) {
  const MemoryTask train = memory_task(64, 4, 12, 0.2, 11);
  const MemoryTask val = memory_task(24, 4, 12, 0.2, 12);
  auto fresh = [](ParamStore& store) {
    auto m = std::make_unique<FusionLstm>(store, kSmall);
    Rng rng(13);
    m->init(rng);
    return m;
  };
  FusionTrainConfig cfg = quick_config(path("whole"));
  ParamStore sa;
  auto a = fresh(sa);
  const FusionTrainResult ra = train_fusion(*a, train.set, val.set, cfg);

  FusionTrainConfig part = quick_config(path("resumed"));
  part.epochs = 1;
  ParamStore sb;
  auto b = fresh(sb);
  train_fusion(*b, train.set, val.set, part);
  part.epochs = 3;
  part.resume = true;
  ParamStore sc;
  auto c = fresh(sc);  // a new process: weights come from the checkpoint
  const FusionTrainResult rc = train_fusion(*c, train.set, val.set, part);

  EXPECT_EQ(weights_of(*a), weights_of(*c)) << "best weights";
  ParamStore la, lc;
  auto ma = fresh(la), mc = fresh(lc);
  nn::load_weights(path("whole/checkpoint.h5"), la, ma->architecture());
  nn::load_weights(path("resumed/checkpoint.h5"), lc, mc->architecture());
  EXPECT_EQ(weights_of(*ma), weights_of(*mc)) << "last epoch's weights";
  ASSERT_EQ(ra.history.size(), 3u);
  ASSERT_EQ(rc.history.size(), 3u);
  for (size_t e = 0; e < 3; ++e) {
    EXPECT_EQ(ra.history[e].train_loss, rc.history[e].train_loss) << "epoch " << e + 1;
    EXPECT_EQ(ra.history[e].val_mean_accuracy, rc.history[e].val_mean_accuracy) << "epoch " << e + 1;
  }
  EXPECT_EQ(ra.best_epoch, rc.best_epoch);
  for (const char* f : {"fusion.h5", "checkpoint.h5", "metrics.csv", "loss.png", "accuracy.png"})
    EXPECT_TRUE(std::filesystem::exists(path(std::string("resumed/") + f))) << f;
  EXPECT_EQ(nn::read_weights_meta(path("resumed/fusion.h5")).architecture, "lstm/8-16x2/4");
}

// For either score (the validation loss, the default, or the mean accuracy).
class FusionEarlyStopping : public FusionTraining, public ::testing::WithParamInterface<bool> {};

TEST_P(FusionEarlyStopping, KeepsTheBestEpoch) {
  // Validation targets are the training classes shifted by one: the better
  // the model learns, the worse it validates, so the best epoch is an early
  // one and training stops `patience` epochs after it.
  const bool by_loss = GetParam();
  const MemoryTask train = memory_task(96, 4, 10, 0.3, 21);
  const MemoryTask val = memory_task(32, 4, 10, 0.3, 22, 1);
  FusionTrainConfig cfg = quick_config(path("stop"));
  cfg.epochs = 12;
  cfg.patience = 2;
  cfg.select_by_val_loss = by_loss;
  ParamStore store;
  FusionLstm model(store, kSmall);
  Rng rng(23);
  model.init(rng);
  const FusionTrainResult r = train_fusion(model, train.set, val.set, cfg);
  ASSERT_TRUE(r.stopped_early);
  ASSERT_EQ(static_cast<int>(r.history.size()), r.best_epoch + cfg.patience);
  double best = -1e9;
  int best_epoch = 0;
  for (const auto& e : r.history) {
    const double score = by_loss ? -e.val_loss : e.val_mean_accuracy;
    if (score > best) {
      best = score;
      best_epoch = e.epoch;
    }
  }
  EXPECT_EQ(r.best_epoch, best_epoch);

  // The weights of that epoch: a run of exactly best_epoch epochs (the
  // trajectory does not depend on validation).
  FusionTrainConfig ref = cfg;
  ref.epochs = r.best_epoch;
  ref.patience = 0;
  ref.out_dir = path("ref");
  ParamStore rs;
  FusionLstm rm(rs, kSmall);
  Rng rr(23);
  rm.init(rr);
  ObservationSet no_val;
  no_val.feature_dim = kDim;
  train_fusion(rm, train.set, no_val, ref);
  EXPECT_EQ(weights_of(model), weights_of(rm)) << "the model holds the best epoch's weights";
  ParamStore fs;
  FusionLstm fm(fs, kSmall);
  nn::load_weights(path("stop/fusion.h5"), fs, fm.architecture());
  EXPECT_EQ(weights_of(fm), weights_of(rm)) << "fusion.h5 is the best epoch's";

  // Resuming a stopped run trains no further.
  FusionTrainConfig again = cfg;
  again.resume = true;
  ParamStore as;
  FusionLstm am(as, kSmall);
  const FusionTrainResult ra = train_fusion(am, train.set, val.set, again);
  EXPECT_EQ(ra.history.size(), r.history.size());
  EXPECT_EQ(weights_of(am), weights_of(rm));

  // A checkpoint is resumed with the score it chose by, or not at all.
  FusionTrainConfig other = again;
  other.select_by_val_loss = !by_loss;
  ParamStore os;
  FusionLstm om(os, kSmall);
  try {
    train_fusion(om, train.set, val.set, other);
    ADD_FAILURE() << "resumed a checkpoint chosen by another score";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stop/checkpoint.h5"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(by_loss ? "chosen by val_loss" : "chosen by val_mean_accuracy"),
              std::string::npos) << e.what();
  }
  // A run without validation resumes too (its best score is still the
  // starting one, which the checkpoint must hold as a number).
  FusionTrainConfig more = ref;
  more.resume = true;
  more.epochs = ref.epochs + 1;
  ParamStore ms;
  FusionLstm mm(ms, kSmall);
  Rng mr(23);
  mm.init(mr);
  FusionTrainResult rmore;
  EXPECT_NO_THROW(rmore = train_fusion(mm, train.set, no_val, more));
  EXPECT_EQ(static_cast<int>(rmore.history.size()), more.epochs);
}

INSTANTIATE_TEST_SUITE_P(Score, FusionEarlyStopping, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& i) { return i.param ? "ValLoss" : "ValMeanAccuracy"; });
