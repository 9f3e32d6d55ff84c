#include "train/sample_split.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "nn/rng.hpp"

namespace roctomap {

SampleSplit split_by_source(const std::vector<ObjectSample>& all, double fraction, uint64_t seed) {
  std::map<int64_t, size_t> per_source;  // ordered: the shuffle below depends on the seed alone
  for (const ObjectSample& s : all)
    if (s.source >= 0) ++per_source[s.source];
  std::vector<int64_t> sources;
  for (const auto& [source, n] : per_source) sources.push_back(source);
  nn::Rng rng(seed);
  for (size_t i = sources.size(); i > 1; --i) std::swap(sources[i - 1], sources[rng.below(i)]);

  const double want = fraction * static_cast<double>(all.size());
  std::set<int64_t> held_out;
  size_t held = 0;
  for (int64_t source : sources) {
    if (static_cast<double>(held) >= want) break;
    held_out.insert(source);
    held += per_source[source];
  }
  SampleSplit split;
  for (const ObjectSample& s : all) (held_out.count(s.source) ? split.val : split.train).push_back(s);
  return split;
}

}  // namespace roctomap
