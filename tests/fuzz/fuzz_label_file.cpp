// SemanticKITTI .label files (the expected count comes from the first byte, so
// both matching and mismatched counts are reached).
#include "data/semantickitti.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const size_t expected = data[0];
  const std::string& path = roctomap::fuzz::write_input(data + 1, size - 1, ".label");
  roctomap::fuzz::expect_refusal_only<>([&] { (void)roctomap::data::read_label_file(path, expected); });
  return 0;
}
