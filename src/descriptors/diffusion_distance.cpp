// polychrome — diffusion distance (Ling & Okada 2006), as the authors' dd_dist::dd2D
// (docs/algorithm.md §3): fixed 3×3 Gaussian of σ = 0.5 renormalized at the borders, 2×2 block
// sums, one L1 term per layer down to 1×1.
#include "polychrome/descriptors/diffusion_distance.h"

#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace polychrome {

namespace {

constexpr int W = kSpinBins;

/// 1-D sampled Gaussian of σ = 0.5 at offsets −1, 0, 1, normalized: [g, 1 − 2g, g].
struct Kernel {
  double side, centre;
  Kernel() {
    const double e = std::exp(-1.0 / (2 * 0.25));
    side = e / (1 + 2 * e);
    centre = 1 / (1 + 2 * e);
  }
};
const Kernel kKernel;

/// One diffusion step on an n×n layer (row-major): smooth with the truncated, renormalized
/// kernel (separable: the 2-D renormalization is the product of the 1-D ones), then sum 2×2
/// blocks into an (n/2)×(n/2) layer.
void smooth_and_downsample(const double* in, int n, double* out) {
  double tmp[W * W], sm[W * W];
  auto weight = [](int d) { return d == 0 ? kKernel.centre : kKernel.side; };
  for (int r = 0; r < n; ++r)  // along columns
    for (int c = 0; c < n; ++c) {
      double s = 0, w = 0;
      for (int d = -1; d <= 1; ++d)
        if (c + d >= 0 && c + d < n) s += weight(d) * in[r * n + c + d], w += weight(d);
      tmp[r * n + c] = s / w;
    }
  for (int r = 0; r < n; ++r)  // along rows
    for (int c = 0; c < n; ++c) {
      double s = 0, w = 0;
      for (int d = -1; d <= 1; ++d)
        if (r + d >= 0 && r + d < n) s += weight(d) * tmp[(r + d) * n + c], w += weight(d);
      sm[r * n + c] = s / w;
    }
  const int m = n / 2;
  for (int r = 0; r < m; ++r)
    for (int c = 0; c < m; ++c)
      out[r * m + c] = sm[2 * r * n + 2 * c] + sm[2 * r * n + 2 * c + 1] + sm[(2 * r + 1) * n + 2 * c] +
                       sm[(2 * r + 1) * n + 2 * c + 1];
}

}  // namespace

double diffusion_distance(const SpinImage& a, const SpinImage& b) {
  double layer[W * W], next[W * W];
  for (int k = 0; k < W * W; ++k) layer[k] = double(a[k]) - double(b[k]);
  double D = 0;
  for (int n = W;; n /= 2) {
    for (int k = 0; k < n * n; ++k) D += std::abs(layer[k]);
    if (n == 1) break;
    smooth_and_downsample(layer, n, next);
    for (int k = 0; k < (n / 2) * (n / 2); ++k) layer[k] = next[k];
  }
  return D;
}

/// One diffusion step as a matrix: smoothing (truncated, renormalized kernel) then 2×2 block sums
/// are separable, layer_{l+1} = S X Sᵀ with S = (pair sums) · (smoothing), (n/2) × n.
template <int N>
struct Step {
  double S[N / 2][N] = {};
  Step() {
    double K[N][N] = {};
    for (int r = 0; r < N; ++r) {
      double w = 0;
      for (int d = -1; d <= 1; ++d)
        if (r + d >= 0 && r + d < N) w += d == 0 ? kKernel.centre : kKernel.side;
      for (int d = -1; d <= 1; ++d)
        if (r + d >= 0 && r + d < N) K[r][r + d] = (d == 0 ? kKernel.centre : kKernel.side) / w;
    }
    for (int i = 0; i < N / 2; ++i)
      for (int c = 0; c < N; ++c) S[i][c] = K[2 * i][c] + K[2 * i + 1][c];
  }
  /// out (N/2 × N/2) = S X Sᵀ for X (N × N), both row-major.
  void apply(const double* X, double* out) const {
    double T[N][N / 2];  // X Sᵀ
    for (int r = 0; r < N; ++r)
      for (int j = 0; j < N / 2; ++j) {
        double acc = 0;
        for (int c = 0; c < N; ++c) acc += X[r * N + c] * S[j][c];
        T[r][j] = acc;
      }
    for (int i = 0; i < N / 2; ++i)
      for (int j = 0; j < N / 2; ++j) {
        double acc = 0;
        for (int r = 0; r < N; ++r) acc += S[i][r] * T[r][j];
        out[i * (N / 2) + j] = acc;
      }
  }
};
const Step<8> kStep8;
const Step<4> kStep4;
const Step<2> kStep2;

DiffusionPyramid diffusion_pyramid(const SpinImage& h) {
  // The same layers as diffusion_distance(), computed with the step matrices (≈250 multiply-adds).
  double p[kPyramidSize];
  for (int k = 0; k < W * W; ++k) p[k] = h[k];
  kStep8.apply(p, p + 64);
  kStep4.apply(p + 64, p + 80);
  kStep2.apply(p + 80, p + 84);
  DiffusionPyramid out;
  for (int k = 0; k < kPyramidSize; ++k) out[k] = static_cast<float>(p[k]);
  return out;
}

std::vector<DiffusionPyramid> diffusion_pyramids(const std::vector<SpinImage>& descriptors) {
  std::vector<DiffusionPyramid> out(descriptors.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, descriptors.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t v = r.begin(); v != r.end(); ++v) out[v] = diffusion_pyramid(descriptors[v]);
  });
  return out;
}

double pyramid_distance(const DiffusionPyramid& a, const DiffusionPyramid& b) {
  float s = 0;  // 85 terms: float accumulation keeps ~1e-6 relative accuracy and vectorizes
  for (int k = 0; k < kPyramidSize; ++k) s += std::abs(a[k] - b[k]);
  return s;
}

}  // namespace polychrome
