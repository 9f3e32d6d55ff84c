// The frame-level validation split: no source on both sides, at least the
// asked fraction held out, order kept, seeded.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "train/sample_split.hpp"

using namespace roctomap;

namespace {

// Frame f contributes (f % 5) + 1 clusters, labelled by position; a few have no source.
std::vector<ObjectSample> samples() {
  std::vector<ObjectSample> v;
  for (int f = 0; f < 30; ++f)
    for (int k = 0; k <= f % 5; ++k) {
      ObjectSample s;
      s.label = static_cast<int>(v.size());
      s.source = f * 7;
      v.push_back(s);
    }
  for (int k = 0; k < 3; ++k) {
    ObjectSample s;
    s.label = static_cast<int>(v.size());
    v.push_back(s);
  }
  return v;
}

}  // namespace

TEST(SampleSplit, NoSourceOnBothSides) {
  const std::vector<ObjectSample> all = samples();
  for (const double fraction : {0.1, 0.2, 0.5}) {
    const SampleSplit s = split_by_source(all, fraction, 3);
    std::set<int64_t> train_sources, val_sources;
    for (const ObjectSample& x : s.train) train_sources.insert(x.source);
    for (const ObjectSample& x : s.val) val_sources.insert(x.source);
    for (int64_t v : val_sources) EXPECT_EQ(train_sources.count(v), 0u) << "frame " << v << " on both sides";
    EXPECT_EQ(val_sources.count(-1), 0u) << "samples without a source stay in training";
    EXPECT_EQ(s.train.size() + s.val.size(), all.size());
    // At least the fraction, and no more than one frame (at most 5 clusters) beyond it.
    EXPECT_GE(static_cast<double>(s.val.size()), fraction * all.size()) << fraction;
    EXPECT_LT(static_cast<double>(s.val.size()), fraction * all.size() + 5) << fraction;
    // Each side keeps the input order (labels are positions).
    for (const auto* side : {&s.train, &s.val})
      for (size_t i = 1; i < side->size(); ++i) EXPECT_LT((*side)[i - 1].label, (*side)[i].label);
  }
}

TEST(SampleSplit, SeededAndSeedDependent) {
  const std::vector<ObjectSample> all = samples();
  const auto frames = [](const SampleSplit& s) {
    std::set<int64_t> f;
    for (const ObjectSample& x : s.val) f.insert(x.source);
    return f;
  };
  EXPECT_EQ(frames(split_by_source(all, 0.2, 5)), frames(split_by_source(all, 0.2, 5)));
  bool differs = false;
  for (uint64_t seed = 6; seed < 12 && !differs; ++seed)
    differs = frames(split_by_source(all, 0.2, seed)) != frames(split_by_source(all, 0.2, 5));
  EXPECT_TRUE(differs) << "the held-out frames do not depend on the seed";
}

TEST(SampleSplit, NothingHeldOutForFractionZero) {
  const SampleSplit s = split_by_source(samples(), 0.0, 1);
  EXPECT_TRUE(s.val.empty());
}
