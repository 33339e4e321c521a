// Y (+)= A X for a column-major A and few columns in X (the fast system's ~6 tokens): a
// register-blocked kernel that streams A once with no packing and no allocation, where a
// general GEMM would repack A on every call. Used by the inference path only.
#pragma once

#include <cstdint>
#include <vector>

namespace fsd::nn {

// A: rows x depth, column-major with leading dimension lda. X: depth x n, column-major, ldx.
// Y: rows x n, column-major, ldy. accumulate: Y += A X, else Y = A X.
void smallGemm(const float* A, long lda, int rows, int depth, const float* X, long ldx, int n,
               float* Y, long ldy, bool accumulate);

// A weight matrix [out x in] repacked for smallGemm-style streaming: panels of 64 rows, each
// panel's columns contiguous, so that a product reads the weights strictly sequentially.
struct PackedWeights {
  int rows = 0, cols = 0;
  std::vector<float> panels;  // ceil(rows / 64) panels of [cols x 64]; padding rows are zero
};
PackedWeights packWeights(const float* rowMajorOutIn, int rows, int cols);
// Y (+)= W X with packed W.
void packedGemm(const PackedWeights& W, const float* X, long ldx, int n, float* Y, long ldy,
                bool accumulate);

// Reduced precision (opt-in, DiTInference::Config::bf16): weights and inputs rounded to
// bfloat16 (round to nearest even), products accumulated in float by AVX512-BF16 dot products.
// Exact only to ~3 significant digits; see the accuracy figures of `fsdvln bench nn`.
bool bf16Supported();  // compiled with AVX512-BF16 (-march=native on such a CPU)
struct PackedWeightsBf16 {
  int rows = 0, cols = 0;
  std::vector<std::uint32_t> panels;  // per 64-row panel: [ceil(cols/2)][64] pairs of bf16
};
PackedWeightsBf16 packWeightsBf16(const float* rowMajorOutIn, int rows, int cols);
// Y (+)= W X; scratch holds ceil(cols/2) * n words (X converted to bf16 pairs).
void packedGemmBf16(const PackedWeightsBf16& W, const float* X, long ldx, int n, float* Y, long ldy,
                    bool accumulate, std::uint32_t* scratch);

}  // namespace fsd::nn
