#include "data/lzf.hpp"

#include <cstring>

namespace roctomap::data {

bool lzf_decompress(const uint8_t* in, size_t in_size, uint8_t* out, size_t out_size) {
  const uint8_t* ip = in;
  const uint8_t* const in_end = in + in_size;
  uint8_t* op = out;
  uint8_t* const out_end = out + out_size;
  while (ip < in_end) {
    const unsigned ctrl = *ip++;
    if (ctrl < 32) {  // a run of ctrl + 1 literal bytes
      const size_t len = ctrl + 1;
      if (static_cast<size_t>(in_end - ip) < len || static_cast<size_t>(out_end - op) < len) return false;
      std::memcpy(op, ip, len);
      op += len;
      ip += len;
    } else {  // a back reference
      size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_end) return false;
        len += *ip++;
      }
      if (ip >= in_end) return false;
      const size_t back = ((ctrl & 0x1f) << 8) + *ip++ + 1;
      len += 2;
      if (static_cast<size_t>(op - out) < back || static_cast<size_t>(out_end - op) < len) return false;
      const uint8_t* ref = op - back;
      for (size_t k = 0; k < len; ++k) *op++ = *ref++;  // may overlap: byte by byte
    }
  }
  return op == out_end;
}

}  // namespace roctomap::data
