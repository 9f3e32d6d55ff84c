// state_precision_error: how much of an fp32 map's LSTM states fp16 and bf16
// keep. Reads a saved map with fp32 states (map.h5 of `roctomap infer
// --state-precision fp32`, or an experiment's maps/nap/map.h5) and its fusion
// weights, rounds every cell's h and c to each 16-bit format (round to
// nearest even, core/half.hpp) and prints one JSON line: the states' range
// (largest |h|, |c|, the 99.9th percentile of |c|), and per format the largest
// and the RMS absolute error of h and c, the largest relative error of the
// values above 1e-3, and the counts that overflow (fp16 beyond 65504) or fall
// into fp16's subnormals (below 2^-14, nonzero).
//
//   state_precision_error --map MAP.h5 --fusion FUSION.h5
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/half.hpp"
#include "mapping/semantic_map.hpp"
#include "nn/models/fusion_lstm.hpp"
#include "nn/params.hpp"
#include "nn/weights_io.hpp"

namespace {

using namespace roctomap;

struct Error {
  double max_h = 0, max_c = 0, sq_h = 0, sq_c = 0, max_rel = 0;
  size_t overflow = 0, subnormal = 0;
};

void add(Error& e, float x, float (*round)(float), bool is_c) {
  const float r = round(x);
  const double d = std::abs(static_cast<double>(r) - x);
  if (!std::isfinite(r)) {
    ++e.overflow;
    return;
  }
  (is_c ? e.max_c : e.max_h) = std::max(is_c ? e.max_c : e.max_h, d);
  (is_c ? e.sq_c : e.sq_h) += d * d;
  if (std::abs(x) > 1e-3f) e.max_rel = std::max(e.max_rel, d / std::abs(x));
  if (x != 0 && std::abs(x) < 0x1p-14f) ++e.subnormal;
}

float via_f16(float x) { return core::half_to_float(core::float_to_half(x)); }
float via_bf16(float x) { return core::bf16_to_float(core::float_to_bf16(x)); }

}  // namespace

int main(int argc, char** argv) {
  std::string map_path, fusion_path;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--map") map_path = argv[i + 1];
    else if (a == "--fusion") fusion_path = argv[i + 1];
  }
  if (map_path.empty() || fusion_path.empty()) {
    std::fprintf(stderr, "usage: state_precision_error --map MAP.h5 --fusion FUSION.h5\n");
    return 2;
  }
  try {
    nn::ParamStore store;
    nn::FusionLstm lstm(store);
    nn::load_weights(fusion_path, store, lstm.architecture());
    const auto map = mapping::SemanticMap::load(map_path, &lstm);
    if (map->config().state_precision != mapping::StatePrecision::kF32) {
      std::fprintf(stderr, "state_precision_error: %s keeps %s states, not fp32\n", map_path.c_str(),
                   mapping::state_precision_name(map->config().state_precision).c_str());
      return 1;
    }
    Error f16, bf16;
    double max_h = 0, max_c = 0;
    std::vector<float> abs_c, h, c;
    size_t n = 0, values = 0;
    for (const mapping::CellView& cell : map->cells()) {
      if (!map->cell_state(cell.key, &h, &c)) continue;
      ++n;
      for (size_t j = 0; j < h.size(); ++j) {
        max_h = std::max(max_h, static_cast<double>(std::abs(h[j])));
        max_c = std::max(max_c, static_cast<double>(std::abs(c[j])));
        abs_c.push_back(std::abs(c[j]));
        add(f16, h[j], via_f16, false), add(f16, c[j], via_f16, true);
        add(bf16, h[j], via_bf16, false), add(bf16, c[j], via_bf16, true);
        ++values;
      }
    }
    std::sort(abs_c.begin(), abs_c.end());
    const double p999 = abs_c.empty() ? 0 : abs_c[static_cast<size_t>(0.999 * (abs_c.size() - 1))];
    auto json = [&](const Error& e) {
      char buf[400];
      std::snprintf(buf, sizeof buf,
                    "{\"max_abs_h\": %.3g, \"rms_h\": %.3g, \"max_abs_c\": %.3g, \"rms_c\": %.3g, "
                    "\"max_rel_above_1e-3\": %.3g, \"overflow\": %zu, \"subnormal\": %zu}",
                    e.max_h, std::sqrt(e.sq_h / std::max<size_t>(values, 1)), e.max_c,
                    std::sqrt(e.sq_c / std::max<size_t>(values, 1)), e.max_rel, e.overflow, e.subnormal);
      return std::string(buf);
    };
    std::printf("{\"map\": \"%s\", \"cells\": %zu, \"values_of_h_and_of_c\": %zu, \"max_h\": %.4g, \"max_c\": %.4g, "
                "\"p999_c\": %.4g, \"fp16\": %s, \"bf16\": %s}\n",
                map_path.c_str(), n, values, max_h, max_c, p999, json(f16).c_str(), json(bf16).c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "state_precision_error: %s\n", e.what());
    return 1;
  }
  return 0;
}
