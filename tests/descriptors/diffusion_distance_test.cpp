#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "polychrome/descriptors/diffusion_distance.h"

using namespace polychrome;

namespace {

SpinImage random_histogram(std::mt19937& rng) {
  std::normal_distribution<float> g(0, 1);
  SpinImage h;
  for (float& x : h) x = g(rng);
  return h;
}

SpinImage delta(int row, int col, float value = 1) {
  SpinImage h{};
  h[row * 8 + col] = value;
  return h;
}

}  // namespace

TEST(DiffusionDistance, ZeroOnEqualHistogramsAndSymmetric) {
  std::mt19937 rng(3);
  for (int i = 0; i < 50; ++i) {
    SpinImage a = random_histogram(rng), b = random_histogram(rng);
    EXPECT_EQ(diffusion_distance(a, a), 0.0);
    EXPECT_DOUBLE_EQ(diffusion_distance(a, b), diffusion_distance(b, a));
    EXPECT_GT(diffusion_distance(a, b), 0.0);
  }
}

TEST(DiffusionDistance, TriangleInequality) {
  std::mt19937 rng(5);
  for (int i = 0; i < 200; ++i) {
    SpinImage a = random_histogram(rng), b = random_histogram(rng), c = random_histogram(rng);
    EXPECT_LE(diffusion_distance(a, c), diffusion_distance(a, b) + diffusion_distance(b, c) + 1e-9);
  }
}

TEST(DiffusionDistance, CrossBinNearShiftCostsLessThanFarShift) {
  // Moving one unit of mass by one bin is cheaper than moving it across the image; a bin-to-bin
  // distance (plain L1) would charge both the same.
  const SpinImage h = delta(3, 3);
  const double near = diffusion_distance(h, delta(3, 4));
  const double far = diffusion_distance(h, delta(3, 7));
  const double farther = diffusion_distance(delta(0, 0), delta(7, 7));
  EXPECT_LT(near, far);
  EXPECT_LT(far, farther);
  // Layer 0 alone gives 2 for any shift; the coarse layers agree more when the shift is small.
  EXPECT_GT(near, 2.0);
}

TEST(DiffusionDistance, PyramidFormEqualsDirectForm) {
  std::mt19937 rng(7);
  for (int i = 0; i < 100; ++i) {
    SpinImage a = random_histogram(rng), b = random_histogram(rng);
    const double direct = diffusion_distance(a, b);
    const double fast = pyramid_distance(diffusion_pyramid(a), diffusion_pyramid(b));
    EXPECT_NEAR(fast, direct, 1e-5 * direct);
  }
}

TEST(DiffusionDistance, KernelAndBorderRenormalization) {
  // A unit delta in the corner: after smoothing, the 2×2 corner block holds
  // (c/(c+s) + s)² of the mass (c, s the kernel's centre and side weights, the corner cell's
  // weights renormalized by c + s along each axis, its inner neighbour's by 1).
  const double e = std::exp(-2.0), s = e / (1 + 2 * e), c = 1 / (1 + 2 * e);
  EXPECT_NEAR(s, 0.1065, 1e-4);
  EXPECT_NEAR(c, 0.7870, 1e-4);
  DiffusionPyramid p = diffusion_pyramid(delta(0, 0));
  EXPECT_FLOAT_EQ(p[0], 1.0f);
  const double corner_block = std::pow(c / (c + s) + s, 2);
  EXPECT_NEAR(p[64], corner_block, 1e-6);
  double rest = 0;
  for (int k = 65; k < 80; ++k) rest += p[k];
  EXPECT_NEAR(rest, 0.0, 1e-12);  // the kernel reaches one bin: nothing leaves the 2×2 block
  // A constant histogram stays constant (renormalized kernel) and block sums multiply by 4.
  SpinImage one;
  one.fill(1.0f);
  p = diffusion_pyramid(one);
  for (int k = 64; k < 80; ++k) EXPECT_NEAR(p[k], 4.0, 1e-5);
  for (int k = 80; k < 84; ++k) EXPECT_NEAR(p[k], 16.0, 1e-5);
  EXPECT_NEAR(p[84], 64.0, 1e-4);
  // Hence D(1, 0) = 64 + 64 + 64 + 64.
  EXPECT_NEAR(diffusion_distance(one, SpinImage{}), 256.0, 1e-4);
}

TEST(DiffusionDistance, Linearity) {
  std::mt19937 rng(11);
  SpinImage a = random_histogram(rng), b = random_histogram(rng), sum;
  for (int k = 0; k < 64; ++k) sum[k] = a[k] + 2 * b[k];
  auto pa = diffusion_pyramid(a), pb = diffusion_pyramid(b), ps = diffusion_pyramid(sum);
  for (int k = 0; k < kPyramidSize; ++k) EXPECT_NEAR(ps[k], pa[k] + 2 * pb[k], 1e-4);
}
