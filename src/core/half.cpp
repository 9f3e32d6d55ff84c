#include "core/half.hpp"

#include <bit>

#if defined(__F16C__) || defined(__AVX2__)
#include <immintrin.h>
#endif

namespace roctomap::core {

// ---------------------------------------------------------------- scalar

uint16_t float_to_half(float f) {
  uint32_t x = std::bit_cast<uint32_t>(f);
  const auto sign = static_cast<uint16_t>((x >> 16) & 0x8000u);
  x &= 0x7fffffffu;
  if (x > 0x7f800000u) return sign | 0x7e00u | ((x >> 13) & 0x3ffu);  // NaN: quiet, top payload bits
  if (x >= 0x47800000u) return sign | 0x7c00u;                        // >= 2^16 (and inf): inf
  if (x < 0x38800000u) {
    // Below 2^-14, fp16's smallest normal: a subnormal m * 2^-24. The float is
    // mant * 2^(e - 150) with its 24-bit significand, so m = mant * 2^(e - 126),
    // rounded to nearest even; a carry into 0x400 is the smallest normal.
    const uint32_t e = x >> 23;
    if (e < 102) return sign;  // below 2^-25 (float subnormals too): rounds to zero
    const uint32_t mant = (x & 0x7fffffu) | 0x800000u;
    const uint32_t shift = 126 - e;  // 14 .. 24
    uint32_t m = mant >> shift;
    const uint32_t rem = mant & ((1u << shift) - 1), half = 1u << (shift - 1);
    if (rem > half || (rem == half && (m & 1u))) ++m;
    return sign | static_cast<uint16_t>(m);
  }
  // Normal: rebias the exponent and round the 13 dropped bits to nearest even;
  // a carry out of the mantissa bumps the exponent (65520 and up give inf).
  x += (static_cast<uint32_t>(15 - 127) << 23) + 0xfffu + ((x >> 13) & 1u);
  return sign | static_cast<uint16_t>(x >> 13);
}

float half_to_float(uint16_t h) {
  const uint32_t sign = static_cast<uint32_t>(h & 0x8000u) << 16;
  const uint32_t em = h & 0x7fffu;
  if (em == 0x7c00u) return std::bit_cast<float>(sign | 0x7f800000u);  // inf
  if (em > 0x7c00u) return std::bit_cast<float>(sign | 0x7fc00000u | ((em & 0x3ffu) << 13));  // NaN, quiet as in F16C
  if (em >= 0x0400u) return std::bit_cast<float>(sign | ((em << 13) + (static_cast<uint32_t>(127 - 15) << 23)));
  // Zero and subnormals: em * 2^-24, exact in fp32.
  return std::bit_cast<float>(sign | std::bit_cast<uint32_t>(static_cast<float>(em) * 0x1p-24f));
}

uint16_t float_to_bf16(float f) {
  const uint32_t x = std::bit_cast<uint32_t>(f);
  if ((x & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((x >> 16) | 0x40u);  // NaN stays NaN
  // Round the low 16 bits to nearest even; a carry can reach the exponent (and inf).
  return static_cast<uint16_t>((x + 0x7fffu + ((x >> 16) & 1u)) >> 16);
}

float bf16_to_float(uint16_t b) { return std::bit_cast<float>(static_cast<uint32_t>(b) << 16); }

// ---------------------------------------------------------------- arrays

const char* half_simd_path() {
#if defined(__F16C__) && defined(__AVX2__)
  return "f16c+avx2";
#elif defined(__F16C__)
  return "f16c";
#else
  return "scalar";
#endif
}

void floats_to_half(const float* in, uint16_t* out, size_t n) {
  size_t i = 0;
#if defined(__F16C__)
  for (; i + 8 <= n; i += 8)
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i),
                     _mm256_cvtps_ph(_mm256_loadu_ps(in + i), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC));
#endif
  for (; i < n; ++i) out[i] = float_to_half(in[i]);
}

void floats_to_half_saturated(const float* in, uint16_t* out, size_t n) {
  constexpr float kMax = 65504.0f;
  size_t i = 0;
#if defined(__F16C__)
  // min/max return their second operand when either is NaN: NaN passes.
  const __m256 hi = _mm256_set1_ps(kMax), lo = _mm256_set1_ps(-kMax);
  for (; i + 8 <= n; i += 8) {
    const __m256 v = _mm256_max_ps(lo, _mm256_min_ps(hi, _mm256_loadu_ps(in + i)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm256_cvtps_ph(v, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC));
  }
#endif
  for (; i < n; ++i) out[i] = float_to_half(in[i] > kMax ? kMax : in[i] < -kMax ? -kMax : in[i]);
}

void half_to_floats(const uint16_t* in, float* out, size_t n) {
  size_t i = 0;
#if defined(__F16C__)
  for (; i + 8 <= n; i += 8)
    _mm256_storeu_ps(out + i, _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i))));
#endif
  for (; i < n; ++i) out[i] = half_to_float(in[i]);
}

#if defined(__AVX2__)
namespace {
// 8 floats to bf16 in the low 16 bits of each 32-bit lane (float_to_bf16).
__m256i bf16_lanes(__m256 v) {
  const __m256i x = _mm256_castps_si256(v);
  const __m256i lsb = _mm256_and_si256(_mm256_srli_epi32(x, 16), _mm256_set1_epi32(1));
  const __m256i rounded = _mm256_srli_epi32(_mm256_add_epi32(x, _mm256_add_epi32(_mm256_set1_epi32(0x7fff), lsb)), 16);
  const __m256i quiet = _mm256_or_si256(_mm256_srli_epi32(x, 16), _mm256_set1_epi32(0x40));
  const __m256 nan = _mm256_cmp_ps(v, v, _CMP_UNORD_Q);
  return _mm256_blendv_epi8(rounded, quiet, _mm256_castps_si256(nan));
}
}  // namespace
#endif

void floats_to_bf16(const float* in, uint16_t* out, size_t n) {
  size_t i = 0;
#if defined(__AVX2__)
  for (; i + 16 <= n; i += 16) {
    // packus works per 128-bit lane: [a0-3 b0-3 | a4-7 b4-7], reordered to a then b.
    const __m256i packed = _mm256_packus_epi32(bf16_lanes(_mm256_loadu_ps(in + i)), bf16_lanes(_mm256_loadu_ps(in + i + 8)));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + i), _mm256_permute4x64_epi64(packed, 0xd8));
  }
#endif
  for (; i < n; ++i) out[i] = float_to_bf16(in[i]);
}

void bf16_to_floats(const uint16_t* in, float* out, size_t n) {
  size_t i = 0;
#if defined(__AVX2__)
  for (; i + 8 <= n; i += 8) {
    const __m256i x = _mm256_cvtepu16_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i)));
    _mm256_storeu_ps(out + i, _mm256_castsi256_ps(_mm256_slli_epi32(x, 16)));
  }
#endif
  for (; i < n; ++i) out[i] = bf16_to_float(in[i]);
}

}  // namespace roctomap::core
