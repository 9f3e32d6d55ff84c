#pragma once
// 16-bit floating point storage, computed in fp32: IEEE binary16 (fp16: 5
// exponent bits, 10 mantissa bits, largest finite 65504, subnormals down to
// 2^-24) and bfloat16 (bf16: fp32's 8 exponent bits and range, 7 mantissa
// bits). Narrowing rounds to nearest, ties to even; fp16 overflows to +-inf
// and keeps subnormals; NaN stays a (quiet) NaN with the sign and the top
// mantissa bits of its payload, as F16C's vcvtps2ph does. Widening is exact
// (a signalling fp16 NaN widens to a quiet one, as vcvtph2ps does).
//
// The array forms use F16C (fp16) and AVX2 (bf16) when the build targets a
// CPU that has them (-march=native), else the scalar functions; the choice is
// made at compile time (half_simd_path() names it). Both give the same bits.
#include <cstddef>
#include <cstdint>

namespace roctomap::core {

uint16_t float_to_half(float f);
float half_to_float(uint16_t h);
uint16_t float_to_bf16(float f);
float bf16_to_float(uint16_t b);

// n values; in and out must not overlap.
void floats_to_half(const float* in, uint16_t* out, size_t n);
// The same, but values beyond +-65504 (inf included) become +-65504 instead
// of +-inf (NaN stays NaN): for LSTM cell states, which may grow without
// bound, where an inf would turn into NaN at the next step (0 * inf).
void floats_to_half_saturated(const float* in, uint16_t* out, size_t n);
void half_to_floats(const uint16_t* in, float* out, size_t n);
void floats_to_bf16(const float* in, uint16_t* out, size_t n);
void bf16_to_floats(const uint16_t* in, float* out, size_t n);

// "f16c+avx2", "f16c" or "scalar": what the array forms above were built with.
const char* half_simd_path();

// The bit patterns that are not finite (inf or NaN).
inline bool half_is_finite(uint16_t h) { return (h & 0x7c00u) != 0x7c00u; }
inline bool bf16_is_finite(uint16_t b) { return (b & 0x7f80u) != 0x7f80u; }

}  // namespace roctomap::core
