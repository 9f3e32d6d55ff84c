// Class-balanced draws: the class frequencies follow n^(1 - balance), every
// cluster of a class is drawn once before any is drawn twice, absent classes
// and negative labels are never drawn, and the draws depend on the seed only.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "train/class_sampler.hpp"

using namespace roctomap;

namespace {

// 559 / 58 / 18 / 6: the 30 KITTI frames' clusters, plus two unlabelled.
std::vector<int> kitti_like_labels() {
  std::vector<int> labels;
  const int counts[4] = {559, 58, 18, 6};
  for (int c = 0; c < 4; ++c) labels.insert(labels.end(), counts[c], c);
  labels.push_back(-1);
  labels.push_back(-1);
  return labels;
}

std::vector<double> drawn_fractions(const std::vector<int>& labels, const std::vector<size_t>& draws) {
  std::vector<double> f(4, 0.0);
  for (size_t i : draws) f[labels[i]] += 1.0 / draws.size();
  return f;
}

}  // namespace

TEST(ClassSampler, ProbabilitiesByHand) {
  // balance 0.5: sqrt(100) : sqrt(25) : 0 : sqrt(4) = 10 : 5 : 0 : 2.
  const auto p = class_draw_probabilities({100, 25, 0, 4}, 0.5f);
  EXPECT_NEAR(p[0], 10.0 / 17, 1e-12);
  EXPECT_NEAR(p[1], 5.0 / 17, 1e-12);
  EXPECT_EQ(p[2], 0.0);
  EXPECT_NEAR(p[3], 2.0 / 17, 1e-12);
  const auto uniform = class_draw_probabilities({100, 25, 0, 4}, 1.0f);
  for (int c : {0, 1, 3}) EXPECT_NEAR(uniform[c], 1.0 / 3, 1e-12);
}

TEST(ClassSampler, FrequenciesFollowTheBalance) {
  const auto labels = kitti_like_labels();
  for (float balance : {0.0f, 0.5f, 1.0f}) {
    nn::Rng rng(7);
    const auto draws = balanced_draws(labels, 4, balance, 40000, rng);
    ASSERT_EQ(draws.size(), 40000u);
    const auto want = class_draw_probabilities({559, 58, 18, 6}, balance);
    const auto got = drawn_fractions(labels, draws);
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[c], want[c], 0.01) << "balance " << balance << " class " << c;
    for (size_t i : draws) ASSERT_GE(labels[i], 0) << "an unlabelled cluster was drawn";
  }
}

TEST(ClassSampler, EveryClusterOfAClassBeforeARepeat) {
  const auto labels = kitti_like_labels();
  nn::Rng rng(3);
  const auto draws = balanced_draws(labels, 4, 1.0f, 4000, rng);
  // Per class, each consecutive block of n_c draws of that class is a permutation.
  std::map<int, std::vector<size_t>> per_class;
  for (size_t i : draws) per_class[labels[i]].push_back(i);
  const std::map<int, size_t> n = {{0, 559}, {1, 58}, {2, 18}, {3, 6}};
  for (const auto& [c, seq] : per_class)
    for (size_t start = 0; start + n.at(c) <= seq.size(); start += n.at(c)) {
      const std::set<size_t> block(seq.begin() + start, seq.begin() + start + n.at(c));
      EXPECT_EQ(block.size(), n.at(c)) << "class " << c << " block at " << start;
    }
}

TEST(ClassSampler, AbsentClassesAndSeeds) {
  std::vector<int> labels = {0, 0, 0, 2, 2};
  nn::Rng a(11), b(11), c(12);
  const auto da = balanced_draws(labels, 4, 1.0f, 100, a);
  for (size_t i : da) EXPECT_TRUE(labels[i] == 0 || labels[i] == 2);
  EXPECT_EQ(da, balanced_draws(labels, 4, 1.0f, 100, b));
  EXPECT_NE(da, balanced_draws(labels, 4, 1.0f, 100, c));
  nn::Rng d(1);
  EXPECT_TRUE(balanced_draws({-1, -1}, 4, 1.0f, 10, d).empty());
  EXPECT_THROW(balanced_draws(labels, 4, 1.5f, 10, d), std::invalid_argument);
}
