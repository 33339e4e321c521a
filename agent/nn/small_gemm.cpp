#include "agent/nn/small_gemm.h"

#include <algorithm>
#include <cstring>

namespace fsd::nn {

namespace {

// 16 floats: one AVX-512 register, two AVX2 ones; the compiler picks with -march.
typedef float V16 __attribute__((vector_size(64)));

// Loads and stores by memcpy inside the kernel: no function passes a V16 by value, so the
// portable build (no AVX-512) has no vector-ABI concerns.

// R x 16 rows of Y, TN columns, accumulators in registers for the whole depth.
template <int R, int TN>
void kernel(const float* A, long lda, int depth, const float* X, long ldx, float* Y, long ldy,
            bool accumulate) {
  V16 acc[R][TN];
  for (int r = 0; r < R; ++r)
    for (int t = 0; t < TN; ++t) acc[r][t] = V16{};
  for (int i = 0; i < depth; ++i) {
    const float* a = A + long(i) * lda;
    V16 w[R];
    for (int r = 0; r < R; ++r) std::memcpy(&w[r], a + 16 * r, sizeof(V16));
    for (int t = 0; t < TN; ++t) {
      const float x = X[long(t) * ldx + i];
      for (int r = 0; r < R; ++r) acc[r][t] += w[r] * x;
    }
  }
  for (int t = 0; t < TN; ++t)
    for (int r = 0; r < R; ++r) {
      float* y = Y + long(t) * ldy + 16 * r;
      V16 v = acc[r][t];
      if (accumulate) {
        V16 old;
        std::memcpy(&old, y, sizeof old);
        v += old;
      }
      std::memcpy(y, &v, sizeof v);
    }
}

template <int R>
void kernelColumns(const float* A, long lda, int depth, const float* X, long ldx, int n, float* Y,
                   long ldy, bool accumulate) {
  int t = 0;
  for (; t + 6 <= n; t += 6)
    kernel<R, 6>(A, lda, depth, X + t * ldx, ldx, Y + t * ldy, ldy, accumulate);
  switch (n - t) {
    case 5: kernel<R, 5>(A, lda, depth, X + t * ldx, ldx, Y + t * ldy, ldy, accumulate); break;
    case 4: kernel<R, 4>(A, lda, depth, X + t * ldx, ldx, Y + t * ldy, ldy, accumulate); break;
    case 3: kernel<R, 3>(A, lda, depth, X + t * ldx, ldx, Y + t * ldy, ldy, accumulate); break;
    case 2: kernel<R, 2>(A, lda, depth, X + t * ldx, ldx, Y + t * ldy, ldy, accumulate); break;
    case 1: kernel<R, 1>(A, lda, depth, X + t * ldx, ldx, Y + t * ldy, ldy, accumulate); break;
    default: break;
  }
}

}  // namespace

void smallGemm(const float* A, long lda, int rows, int depth, const float* X, long ldx, int n,
               float* Y, long ldy, bool accumulate) {
  int r = 0;
  for (; r + 64 <= rows; r += 64)
    kernelColumns<4>(A + r, lda, depth, X, ldx, n, Y + r, ldy, accumulate);
  if (r + 32 <= rows) {
    kernelColumns<2>(A + r, lda, depth, X, ldx, n, Y + r, ldy, accumulate);
    r += 32;
  }
  if (r + 16 <= rows) {
    kernelColumns<1>(A + r, lda, depth, X, ldx, n, Y + r, ldy, accumulate);
    r += 16;
  }
  for (; r < rows; ++r)  // fewer than 16 rows left
    for (int t = 0; t < n; ++t) {
      float s = 0;
      for (int i = 0; i < depth; ++i) s += A[long(i) * lda + r] * X[long(t) * ldx + i];
      float& y = Y[long(t) * ldy + r];
      y = accumulate ? y + s : s;
    }
}

PackedWeights packWeights(const float* w, int rows, int cols) {
  PackedWeights p;
  p.rows = rows;
  p.cols = cols;
  const int panels = (rows + 63) / 64;
  p.panels.assign(std::size_t(panels) * std::size_t(cols) * 64, 0.0f);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      p.panels[(std::size_t(r / 64) * std::size_t(cols) + std::size_t(c)) * 64 +
               std::size_t(r % 64)] = w[std::size_t(r) * std::size_t(cols) + std::size_t(c)];
  return p;
}

void packedGemm(const PackedWeights& W, const float* X, long ldx, int n, float* Y, long ldy,
                bool accumulate) {
  const int panels = (W.rows + 63) / 64;
  for (int p = 0; p < panels; ++p) {
    const float* A = W.panels.data() + std::size_t(p) * std::size_t(W.cols) * 64;
    const int rows = std::min(64, W.rows - 64 * p);
    smallGemm(A, 64, rows, W.cols, X, ldx, n, Y + 64 * p, ldy, accumulate);
  }
}

}  // namespace fsd::nn

// ---------------------------------------------------------------- bfloat16

#if defined(__AVX512BF16__) && defined(__AVX512F__)
#include <immintrin.h>
#define FSD_NN_HAVE_BF16 1
#endif

namespace fsd::nn {

namespace {

std::uint32_t toBf16(float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  u += 0x7FFFu + ((u >> 16) & 1u);  // round to nearest, ties to even
  return u >> 16;
}

#ifdef FSD_NN_HAVE_BF16
template <int TN>
void kernelBf16(const std::uint32_t* A, int pairs, const std::uint32_t* Xp, int ldxp, float* Y,
                long ldy, int rows, bool accumulate) {
  __m512 acc[4][TN];
  for (int r = 0; r < 4; ++r)
    for (int t = 0; t < TN; ++t) acc[r][t] = _mm512_setzero_ps();
  for (int p = 0; p < pairs; ++p) {
    const std::uint32_t* a = A + std::size_t(p) * 64;
    __m512bh w[4];
    for (int r = 0; r < 4; ++r) w[r] = (__m512bh)_mm512_loadu_si512(a + 16 * r);
    for (int t = 0; t < TN; ++t) {
      const __m512bh x = (__m512bh)_mm512_set1_epi32(int(Xp[std::size_t(t) * ldxp + p]));
      for (int r = 0; r < 4; ++r) acc[r][t] = _mm512_dpbf16_ps(acc[r][t], w[r], x);
    }
  }
  for (int t = 0; t < TN; ++t) {
    float tmp[64];
    for (int r = 0; r < 4; ++r) _mm512_storeu_ps(tmp + 16 * r, acc[r][t]);
    float* y = Y + long(t) * ldy;
    for (int r = 0; r < rows; ++r) y[r] = accumulate ? y[r] + tmp[r] : tmp[r];
  }
}
#endif

}  // namespace

bool bf16Supported() {
#ifdef FSD_NN_HAVE_BF16
  return true;
#else
  return false;
#endif
}

PackedWeightsBf16 packWeightsBf16(const float* w, int rows, int cols) {
  PackedWeightsBf16 p;
  p.rows = rows;
  p.cols = cols;
  const int panels = (rows + 63) / 64, pairs = (cols + 1) / 2;
  p.panels.assign(std::size_t(panels) * std::size_t(pairs) * 64, 0u);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const std::size_t at = (std::size_t(r / 64) * std::size_t(pairs) + std::size_t(c / 2)) * 64 +
                             std::size_t(r % 64);
      p.panels[at] |= toBf16(w[std::size_t(r) * std::size_t(cols) + std::size_t(c)])
                      << (16 * (c % 2));
    }
  return p;
}

void packedGemmBf16(const PackedWeightsBf16& W, const float* X, long ldx, int n, float* Y, long ldy,
                    bool accumulate, std::uint32_t* scratch) {
  const int pairs = (W.cols + 1) / 2;
  for (int t = 0; t < n; ++t)
    for (int p = 0; p < pairs; ++p) {
      const float* x = X + long(t) * ldx;
      const std::uint32_t lo = toBf16(x[2 * p]);
      const std::uint32_t hi = 2 * p + 1 < W.cols ? toBf16(x[2 * p + 1]) : 0u;
      scratch[std::size_t(t) * std::size_t(pairs) + std::size_t(p)] = lo | (hi << 16);
    }
#ifdef FSD_NN_HAVE_BF16
  const int panels = (W.rows + 63) / 64;
  for (int panel = 0; panel < panels; ++panel) {
    const std::uint32_t* A = W.panels.data() + std::size_t(panel) * std::size_t(pairs) * 64;
    const int rows = std::min(64, W.rows - 64 * panel);
    float* Yp = Y + 64 * panel;
    int t = 0;
    for (; t + 6 <= n; t += 6)
      kernelBf16<6>(A, pairs, scratch + std::size_t(t) * pairs, pairs, Yp + t * ldy, ldy, rows,
                    accumulate);
    const std::uint32_t* Xr = scratch + std::size_t(t) * pairs;
    float* Yr = Yp + t * ldy;
    switch (n - t) {
      case 5: kernelBf16<5>(A, pairs, Xr, pairs, Yr, ldy, rows, accumulate); break;
      case 4: kernelBf16<4>(A, pairs, Xr, pairs, Yr, ldy, rows, accumulate); break;
      case 3: kernelBf16<3>(A, pairs, Xr, pairs, Yr, ldy, rows, accumulate); break;
      case 2: kernelBf16<2>(A, pairs, Xr, pairs, Yr, ldy, rows, accumulate); break;
      case 1: kernelBf16<1>(A, pairs, Xr, pairs, Yr, ldy, rows, accumulate); break;
      default: break;
    }
  }
#else
  // Portable fallback with the same rounding: slow, for correctness only.
  auto bf = [](std::uint32_t h) {
    const std::uint32_t u = h << 16;
    float f;
    std::memcpy(&f, &u, sizeof f);
    return f;
  };
  for (int t = 0; t < n; ++t)
    for (int r = 0; r < W.rows; ++r) {
      float s = 0;
      for (int p = 0; p < pairs; ++p) {
        const std::uint32_t w =
            W.panels[(std::size_t(r / 64) * pairs + p) * 64 + std::size_t(r % 64)];
        const std::uint32_t x = scratch[std::size_t(t) * pairs + p];
        s += bf(w & 0xFFFFu) * bf(x & 0xFFFFu) + bf(w >> 16) * bf(x >> 16);
      }
      float& y = Y[long(t) * ldy + r];
      y = accumulate ? y + s : s;
    }
#endif
}

}  // namespace fsd::nn
