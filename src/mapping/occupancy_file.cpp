// OccupancyMap's file I/O: the tree as OctoMap's full .ot stream, the
// retention times as packed keys and times, and the check of a tree stream
// before libOctomap parses it.
#include <octomap/AbstractOcTree.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <iterator>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "mapping/occupancy.hpp"
#include "mapping/occupancy_detail.hpp"
#include "mapping/occupancy_workspace.hpp"

namespace roctomap::mapping {

using octomap::OcTreeKey;

void OccupancyMap::write(std::ostream& tree_stream, std::vector<uint64_t>* keys, std::vector<double>* times) const {
  if (!tree_->write(tree_stream)) throw std::runtime_error("OccupancyMap::write: writing the tree failed");
  std::vector<uint64_t> ids;
  ids.reserve(retention_->blocks.size());
  for (const auto& [id, b] : retention_->blocks) ids.push_back(id);
  std::sort(ids.begin(), ids.end());
  keys->clear();
  times->clear();
  keys->reserve(retention_->cells);
  times->reserve(retention_->cells);
  for (uint64_t id : ids) {
    const auto& b = retention_->blocks.at(id);
    const OcTreeKey base = detail::block_base(id);
    size_t r = 0;
    for (int w = 0; w < detail::kWords; ++w)
      for (uint64_t m = b.has[w]; m; m &= m - 1) {
        keys->push_back(pack(detail::cell_key(base, uint32_t(w * 64 + std::countr_zero(m)))));
        times->push_back(b.times[r++]);
      }
  }
}

void check_tree_stream(const std::string& bytes) {
  auto bad = [](const std::string& what) { throw std::runtime_error("not an OcTree stream: " + what); };
  // The header, as AbstractOcTree::readHeader reads it.
  static const std::string kFirst = "# Octomap OcTree file";
  if (bytes.compare(0, kFirst.size(), kFirst) != 0) bad("no '" + kFirst + "' line");
  size_t pos = bytes.find('\n');
  std::string id;
  long long size = -1;
  double res = 0;
  bool data = false;
  while (!data) {
    if (pos == std::string::npos) bad("the header has no 'data' line");
    const size_t end = bytes.find('\n', pos + 1);
    if (end == std::string::npos) bad("the header has no 'data' line");
    std::istringstream line(bytes.substr(pos + 1, end - pos - 1));
    pos = end;
    std::string token;
    if (!(line >> token) || token[0] == '#') continue;
    if (token == "data") data = true;
    else if (token == "id") line >> id;
    else if (token == "size") line >> size;
    else if (token == "res") line >> res;
    else bad("unknown header token '" + token.substr(0, 20) + "'");
    if (!line && !data) bad("the header's '" + token + "' line has no value");
  }
  if (id != "OcTree") bad("tree type '" + id.substr(0, 20) + "', not OcTree");
  if (size < 0) bad("the header has no node count");
  if (!(res > 0) || !std::isfinite(res)) bad("the resolution is not a positive number");
  // The nodes, depth first, as OcTreeBaseImpl::readNodesRecurs reads them: a
  // float log-odds and a byte of child flags each. libOctomap reads past the
  // end (an uninitialised flag byte) and below the leaf depth without a check.
  size_t p = pos + 1;
  long long nodes = 0;
  if (size > 0) {
    std::vector<int> stack{0};  // depths of nodes still to read
    while (!stack.empty()) {
      const int depth = stack.back();
      stack.pop_back();
      if (bytes.size() - p < sizeof(float) + 1) bad("the node data end early");
      float value;
      std::memcpy(&value, bytes.data() + p, sizeof(float));
      if (!std::isfinite(value)) bad("a node's log-odds are not finite");
      const auto children = static_cast<unsigned char>(bytes[p + sizeof(float)]);
      p += sizeof(float) + 1;
      if (++nodes > size) bad("more nodes than the header's " + std::to_string(size));
      if (children != 0 && depth == detail::kTreeDepth) bad("a leaf at depth 16 has children");
      for (int c = 0; c < 8; ++c)
        if (children & (1u << c)) stack.push_back(depth + 1);
    }
  }
  if (nodes != size) bad(std::to_string(nodes) + " nodes, the header says " + std::to_string(size));
  if (p != bytes.size()) bad(std::to_string(bytes.size() - p) + " bytes after the last node");
}

void OccupancyMap::read(std::istream& tree_stream, const std::vector<uint64_t>& keys,
                        const std::vector<double>& times) {
  if (keys.size() != times.size()) throw std::invalid_argument("OccupancyMap::read: keys and times differ in size");
  const std::string bytes{std::istreambuf_iterator<char>(tree_stream), std::istreambuf_iterator<char>()};
  check_tree_stream(bytes);
  std::istringstream in(bytes);
  std::unique_ptr<octomap::AbstractOcTree> t(octomap::AbstractOcTree::read(in));
  auto* tree = dynamic_cast<octomap::OcTree*>(t.get());
  if (!tree) throw std::runtime_error("OccupancyMap::read: the stream holds no OcTree");
  t.release();
  tree_.reset(tree);
  config_.resolution = tree_->getResolution();
  detail::set_parameters(*tree_, config_);  // the .ot stream holds the resolution and the nodes only
  work_ = std::make_unique<detail::Workspace>();
  retention_ = std::make_unique<detail::Retention>();
  // Block by block, each block's cells in order, so times append in rank order.
  std::vector<std::pair<uint64_t, size_t>> order(keys.size());  // (block id << 12 | cell, index)
  for (size_t i = 0; i < keys.size(); ++i) {
    const OcTreeKey k = unpack(keys[i]);
    order[i] = {detail::block_id(k) << 12 | detail::cell_index(k), i};
  }
  std::sort(order.begin(), order.end());
  detail::Retention::Block* b = nullptr;
  uint64_t current = ~uint64_t{0};
  for (size_t j = 0; j < order.size(); ++j) {
    const auto [code, i] = order[j];
    if (j > 0 && order[j - 1].first == code) {  // a repeated key: the later time wins
      b->times.back() = times[i];
      continue;
    }
    if ((code >> 12) != current) b = &retention_->blocks[current = code >> 12];
    const uint32_t c = uint32_t(code & 4095);
    b->has[c >> 6] |= uint64_t{1} << (c & 63);
    b->times.push_back(times[i]);
    ++retention_->cells;
  }
}

}  // namespace roctomap::mapping
