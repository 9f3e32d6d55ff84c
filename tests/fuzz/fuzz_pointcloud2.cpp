// PointCloud2 field decoding (data/pointcloud2_decode.hpp), the part of the
// bag importer that is our own code: the input's first bytes are the layout
// (height, width, point_step, row_step as uint16, endianness, field count,
// then per field a name index, offset, datatype and count), the rest is the
// data. Names come from a table of the ones the decoder looks for.
#include <cstring>

#include "data/pointcloud2_decode.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace roctomap;
  static const char* names[] = {"x", "y", "z", "intensity", "ring", "time", "t", "timestamp", "rgb", ""};
  size_t pos = 0;
  auto u8 = [&]() -> uint8_t { return pos < size ? data[pos++] : 0; };
  auto u16 = [&]() -> uint16_t { const uint16_t lo = u8(); return static_cast<uint16_t>(lo | u8() << 8); };
  data::CloudLayout l;
  l.height = u16() % 64;
  l.width = u16();
  l.point_step = u16() % 512;
  l.row_step = u16();
  l.is_bigendian = u8() & 1;
  const int fields = u8() % 12;
  for (int k = 0; k < fields; ++k) {
    data::CloudField f;
    f.name = names[u8() % 10];
    f.offset = u8();
    f.datatype = u8() % 10;
    f.count = u8() % 3;
    l.fields.push_back(f);
  }
  static data::DecodedCloud out;  // reused, as the reader does
  fuzz::expect_refusal_only<>([&] { data::decode_pointcloud2(l, data + pos, size - pos, "fuzz", out); });
  return 0;
}
