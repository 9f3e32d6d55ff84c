// The map-side PLY readers: predicted cells (read_cells_ply: data's PLY
// vertex table plus the cells file's checks) and per-day ground truth
// (load_ground_truth: a labelled cloud through data/point_cloud_parse plus its
// cell checks), each with its JSON
// side file. The first byte picks the reader and whether the side file holds
// a valid resolution or one the fuzzer chose; the rest is the PLY file.
#include <fuzzer/FuzzedDataProvider.h>

#include <cstdio>
#include <nlohmann/json.hpp>

#include "fuzz_common.hpp"
#include "mapping/ground_truth.hpp"
#include "mapping/map_export.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace roctomap;
  if (size < 1) return 0;
  const uint8_t mode = data[0];
  FuzzedDataProvider fdp(data + 1, size - 1);
  const double res = mode & 2 ? fdp.ConsumeFloatingPoint<double>() : (mode & 4 ? 0.2 : 0.4);
  const std::vector<uint8_t> ply = fdp.ConsumeRemainingBytes<uint8_t>();
  const std::string& path = fuzz::write_input(ply.data(), ply.size(), ".ply");
  {
    std::FILE* f = std::fopen((path + ".json").c_str(), "wb");
    if (f == nullptr) std::abort();
    const std::string side = nlohmann::json{{"resolution", res}}.dump();
    std::fwrite(side.data(), 1, side.size(), f);
    std::fclose(f);
  }
  if (mode & 1) {
    fuzz::expect_refusal_only<>([&] { (void)mapping::load_ground_truth(path, mode & 8 ? 0.4 : 0.0); });
  } else {
    double r = 0;
    fuzz::expect_refusal_only<>([&] { (void)mapping::read_cells_ply(path, &r); });
  }
  return 0;
}
