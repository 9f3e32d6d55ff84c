// fp16 / bf16 conversions (core/half.hpp) against a reference that rounds in
// double: every 16-bit pattern widens exactly and narrows back to itself; a
// float between two neighbours goes to the nearer one, a tie to the even one;
// inf, NaN and fp16's subnormals; the array forms (F16C / AVX2 where built)
// give the bits of the scalar ones.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "core/half.hpp"

using namespace roctomap::core;

namespace {

// Reference narrowing: among the finite 16-bit values (given widened), the
// nearest to f in double; ties to the even pattern; beyond the largest finite
// value by half an ulp or more: inf.
uint16_t reference_round(float f, float (*widen)(uint16_t)) {
  const double x = std::fabs(static_cast<double>(f));
  const uint16_t sign = std::signbit(f) ? 0x8000u : 0u;
  // Positive finite patterns ascend with their bits: bisect for the first >= x.
  uint16_t hi = 0x7fff;
  while (!std::isfinite(widen(hi))) --hi;  // the largest finite pattern
  const double top = widen(hi), ulp_top = top - widen(static_cast<uint16_t>(hi - 1));
  if (x >= top + ulp_top / 2) {
    if (x == top + ulp_top / 2 && (hi & 1u) == 0) return sign | hi;
    return sign | static_cast<uint16_t>(hi + 1);  // inf: the pattern after the largest finite one
  }
  if (x >= top) return sign | hi;
  uint16_t a = 0, b = hi;
  while (a < b) {
    const auto mid = static_cast<uint16_t>((a + b) / 2);
    if (widen(mid) < x) a = static_cast<uint16_t>(mid + 1);
    else b = mid;
  }
  if (a == 0 || widen(a) == x) return sign | a;
  const double up = widen(a) - x, down = x - widen(static_cast<uint16_t>(a - 1));
  if (down < up || (down == up && ((a - 1) & 1u) == 0)) return sign | static_cast<uint16_t>(a - 1);
  return sign | a;
}

}  // namespace

TEST(Half, EveryPatternWidensAndNarrowsBack) {
  for (uint32_t p = 0; p <= 0xffff; ++p) {
    const auto h = static_cast<uint16_t>(p);
    const float f = half_to_float(h), b = bf16_to_float(h);
    if (half_is_finite(h)) {
      ASSERT_TRUE(std::isfinite(f)) << std::hex << p;
      ASSERT_EQ(float_to_half(f), h) << std::hex << p;
    } else if ((h & 0x3ffu) == 0) {
      ASSERT_TRUE(std::isinf(f)) << std::hex << p;
      ASSERT_EQ(float_to_half(f), h);
    } else {
      ASSERT_TRUE(std::isnan(f)) << std::hex << p;
      ASSERT_EQ(float_to_half(f), h | 0x200u) << std::hex << p;  // quieted, payload kept
    }
    if (bf16_is_finite(h) || (h & 0x7fu) == 0) ASSERT_EQ(float_to_bf16(b), h) << std::hex << p;
    else ASSERT_TRUE(std::isnan(b) && std::isnan(bf16_to_float(float_to_bf16(b)))) << std::hex << p;
  }
  // Known values.
  EXPECT_EQ(half_to_float(0x3c00), 1.0f);
  EXPECT_EQ(half_to_float(0x7bff), 65504.0f);
  EXPECT_EQ(half_to_float(0x0001), std::ldexp(1.0f, -24));  // the smallest subnormal
  EXPECT_EQ(half_to_float(0x0400), std::ldexp(1.0f, -14));  // the smallest normal
  EXPECT_EQ(bf16_to_float(0x3f80), 1.0f);
  EXPECT_EQ(bf16_to_float(0x7f7f), std::bit_cast<float>(0x7f7f0000u));
}

TEST(Half, RoundsToNearestEvenLikeTheReference) {
  std::mt19937 rng(15);
  std::vector<float> xs;
  // Random bit patterns over the whole float range, values near fp16's
  // range edges, and the exact midpoints between neighbours (the ties).
  std::uniform_int_distribution<uint32_t> bits;
  for (int i = 0; i < 20000; ++i) {
    const float f = std::bit_cast<float>(bits(rng));
    if (std::isfinite(f)) xs.push_back(f);
  }
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  for (int e = -27; e <= 17; ++e)
    for (int i = 0; i < 200; ++i) xs.push_back(std::ldexp(unit(rng), e));
  for (uint32_t p = 0; p < 0x7bff; p += 7) {
    xs.push_back(static_cast<float>((static_cast<double>(half_to_float(static_cast<uint16_t>(p))) +
                                     half_to_float(static_cast<uint16_t>(p + 1))) / 2));
    xs.push_back(static_cast<float>((static_cast<double>(bf16_to_float(static_cast<uint16_t>(p))) +
                                     bf16_to_float(static_cast<uint16_t>(p + 1))) / 2));
  }
  xs.insert(xs.end(), {65504.0f, 65519.99f, 65520.0f, 65536.0f, 1e10f, std::ldexp(1.0f, -25),
                       std::ldexp(1.5f, -25), std::ldexp(1.0f, -26), std::numeric_limits<float>::max(),
                       std::numeric_limits<float>::denorm_min(), -0.0f});
  for (const float f : xs) {
    ASSERT_EQ(float_to_half(f), reference_round(f, half_to_float)) << "f = " << f << " bits " << std::hex
                                                                     << std::bit_cast<uint32_t>(f);
    ASSERT_EQ(float_to_bf16(f), reference_round(f, bf16_to_float)) << "f = " << f << " bits " << std::hex
                                                                     << std::bit_cast<uint32_t>(f);
  }
  // Ties by hand: 1 + 2^-11 lies halfway between 1 and 1 + 2^-10 (even: 1);
  // 1 + 3 * 2^-11 between 1 + 2^-10 and 1 + 2^-9 (even: the upper one).
  EXPECT_EQ(float_to_half(1.0f + std::ldexp(1.0f, -11)), 0x3c00);
  EXPECT_EQ(float_to_half(1.0f + 3 * std::ldexp(1.0f, -11)), 0x3c02);
  EXPECT_EQ(float_to_bf16(1.0f + std::ldexp(1.0f, -8)), 0x3f80);
  EXPECT_EQ(float_to_bf16(1.0f + 3 * std::ldexp(1.0f, -8)), 0x3f82);
}

TEST(Half, InfNanAndSubnormals) {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(float_to_half(inf), 0x7c00);
  EXPECT_EQ(float_to_half(-inf), 0xfc00);
  EXPECT_EQ(float_to_half(70000.0f), 0x7c00);  // overflow
  EXPECT_EQ(float_to_half(65520.0f), 0x7c00);  // the tie above 65504 goes to the even pattern: inf
  EXPECT_EQ(float_to_half(65519.0f), 0x7bff);
  EXPECT_TRUE(std::isnan(half_to_float(float_to_half(nan))));
  EXPECT_TRUE(std::isnan(half_to_float(float_to_half(-nan))));
  EXPECT_EQ(float_to_bf16(inf), 0x7f80);
  EXPECT_EQ(float_to_bf16(std::numeric_limits<float>::max()), 0x7f80);  // rounds up to inf
  EXPECT_TRUE(std::isnan(bf16_to_float(float_to_bf16(nan))));
  // A signalling NaN whose payload sits in the dropped bits stays NaN.
  EXPECT_TRUE(std::isnan(half_to_float(float_to_half(std::bit_cast<float>(0x7f800001u)))));
  EXPECT_TRUE(std::isnan(bf16_to_float(float_to_bf16(std::bit_cast<float>(0x7f800001u)))));
  // fp16 subnormals: 2^-24 and 3 * 2^-24 exactly; half of 2^-24 ties to 0;
  // 1.5 * 2^-24 ties to the even 2 * 2^-24.
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -24)), 0x0001);
  EXPECT_EQ(float_to_half(std::ldexp(3.0f, -24)), 0x0003);
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -25)), 0x0000);
  EXPECT_EQ(float_to_half(-std::ldexp(1.0f, -25)), 0x8000);
  EXPECT_EQ(float_to_half(std::ldexp(1.5f, -24)), 0x0002);
  EXPECT_EQ(float_to_half(std::ldexp(1.0f, -14) - std::ldexp(1.0f, -25)), 0x0400);  // carries into the normals
  // bf16 keeps fp32's subnormals.
  EXPECT_EQ(float_to_bf16(std::bit_cast<float>(0x00010000u)), 0x0001);
}

TEST(Half, ArraysMatchTheScalarFunctions) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<uint32_t> bits;
  std::normal_distribution<float> normal(0.0f, 2.0f);
  for (const size_t n : {0u, 1u, 7u, 8u, 15u, 16u, 17u, 33u, 1000u}) {
    std::vector<float> in(n), back(n);
    for (size_t i = 0; i < n; ++i) in[i] = i % 3 == 0 ? std::bit_cast<float>(bits(rng)) : normal(rng);
    if (n > 5) in[5] = std::numeric_limits<float>::quiet_NaN();
    std::vector<uint16_t> h(n), b(n);
    floats_to_half(in.data(), h.data(), n);
    floats_to_bf16(in.data(), b.data(), n);
    for (size_t i = 0; i < n; ++i) {
      ASSERT_EQ(h[i], float_to_half(in[i])) << half_simd_path() << " n " << n << " i " << i;
      ASSERT_EQ(b[i], float_to_bf16(in[i])) << half_simd_path() << " n " << n << " i " << i;
    }
    half_to_floats(h.data(), back.data(), n);
    for (size_t i = 0; i < n; ++i)
      ASSERT_EQ(std::bit_cast<uint32_t>(back[i]), std::bit_cast<uint32_t>(half_to_float(h[i]))) << i;
    bf16_to_floats(b.data(), back.data(), n);
    for (size_t i = 0; i < n; ++i)
      ASSERT_EQ(std::bit_cast<uint32_t>(back[i]), std::bit_cast<uint32_t>(bf16_to_float(b[i]))) << i;
  }
  // Saturated: beyond +-65504 (inf too) the largest finite value, NaN kept,
  // everything else as floats_to_half.
  {
    const float inf = std::numeric_limits<float>::infinity();
    std::vector<float> in = {1.0f, 65504.0f, 65520.0f, 1e9f, inf, -70000.0f, -inf, 0.5f, -3.25f, 2e-8f,
                             std::numeric_limits<float>::quiet_NaN(), 65519.0f, -65520.0f, 7.0f, 8.0f, 9.0f, 1e6f};
    std::vector<uint16_t> h(in.size());
    floats_to_half_saturated(in.data(), h.data(), in.size());
    const uint16_t want[] = {0x3c00, 0x7bff, 0x7bff, 0x7bff, 0x7bff, 0xfbff, 0xfbff, 0x3800, 0xc280,
                             float_to_half(2e-8f), 0, 0x7bff, 0xfbff, 0x4700, 0x4800, 0x4880, 0x7bff};
    for (size_t i = 0; i < in.size(); ++i) {
      if (i == 10) ASSERT_TRUE(std::isnan(half_to_float(h[i])));  // both the vector (first 16) and scalar paths
      else ASSERT_EQ(h[i], want[i]) << i;
    }
  }
  // Every fp16 pattern through the array widening.
  std::vector<uint16_t> all(65536);
  for (uint32_t p = 0; p < all.size(); ++p) all[p] = static_cast<uint16_t>(p);
  std::vector<float> wide(all.size());
  half_to_floats(all.data(), wide.data(), all.size());
  for (uint32_t p = 0; p < all.size(); ++p)
    ASSERT_EQ(std::bit_cast<uint32_t>(wide[p]), std::bit_cast<uint32_t>(half_to_float(all[p]))) << std::hex << p;
}
