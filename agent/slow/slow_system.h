// The slow system of FSD-VLN (paper Sec. 3.2, Algorithm 1 "Slow System Workflow"): TTM (token
// embeddings of the instruction) -> text encoder blocks; VED (patch embedding of the RGB frame,
// rendered at the model's input size) + positions; the VLM's fusion blocks, in which M learned
// query tokens and the frame's patches attend to each other and cross-attend to the text; the M
// query tokens, normalised, are VL_sf.
//
// Two paths over the same weights: forward/backward for training (batches, every layer caching
// what its backward pass needs), and the const inference path split as the paper splits it:
// encodeText once per episode (the text encoder and every fusion block's text keys/values),
// encodeFrame per frame (patches, fusion, the last block for the query tokens only). The two
// agree to float rounding (tested).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "agent/nn/attention.h"
#include "agent/nn/blocks.h"
#include "agent/nn/embedding.h"
#include "agent/slow/config.h"

namespace fsd::agent::slow {

template <typename T>
using Mat = nn::Mat<T>;

// An RGB frame as bytes: `height` rows of `width` pixels of 3 bytes (R, G, B), rows `stride`
// bytes apart (0 = 3 * width). A cv::Mat CV_8UC3 RGB frame is {m.data, m.cols, m.rows, m.step}.
struct RgbView {
  const std::uint8_t* data = nullptr;
  int width = 0, height = 0;
  long stride = 0;
};

// A frame as the training path's image column: channel-major (CHW) floats, each byte v mapped
// to v / 127.5 - 1 so that pixels are centred in [-1, 1]. The frame must be size x size.
template <typename T>
nn::Vec<T> imageColumn(const RgbView& frame, int size);

// A number's features: 1, v / 100, and sin, cos of 2 pi v / lambda for lambda = 20, 50, 200
// (the instructions' distances are 5-150 m in steps of 5, altitudes 10-40 m).
inline constexpr int kNumberFeatures = 8;
template <typename T>
nn::Vec<T> numberFeatures(double value);

// What encodeText computes once per episode for encodeFrame.
template <typename T>
struct TextCache {
  Mat<T> text;                       // [dim x L]: the text encoder's normalised output
  std::vector<Mat<T>> keys, values;  // per fusion block: its cross-attention keys, values
  int tokens() const { return int(text.cols()); }
};

// Pre-norm fusion block: x + self_attn(norm1(x)); + cross_attn(norm2(x), text); + mlp(norm3(x)).
template <typename T>
class FusionBlock {
 public:
  FusionBlock() = default;
  FusionBlock(int dim, int heads, int mlpHidden);
  void init(nn::Rng& rng);
  Mat<T> forward(const Mat<T>& x, const nn::Layout& layout, const Mat<T>& text,
                 const nn::Layout& textLayout);
  struct Grads {
    Mat<T> dx, dtext;
  };
  Grads backward(const Mat<T>& dy);
  void addParams(const std::string& prefix, nn::ParamList<T>& out);

  nn::LayerNorm<T> norm1, norm2, norm3;
  nn::MultiHeadAttention<T> selfAttn, crossAttn;
  nn::Mlp<T> mlp;
};

template <typename T>
class SlowSystem {
 public:
  // Throws fsd::Error on an impossible config (checkConfig) or vocabulary size.
  SlowSystem(const Config& config, int vocabSize);
  void init(nn::Rng& rng);

  // Training. texts: token ids of each instruction (1 to max_text_tokens ids); images: one
  // imageColumn per frame, [3 S S x F]; textOf[f]: the instruction of frame f, so that frames
  // of one episode share one text encoding. Returns VL_sf of every frame, [dim x M F], frame f
  // in columns [f M, (f + 1) M).
  Mat<T> forward(const std::vector<std::vector<int>>& texts, const Mat<T>& images,
                 const std::vector<int>& textOf);
  // Accumulates parameter gradients from d loss / d VL_sf; returns d loss / d images.
  Mat<T> backward(const Mat<T>& dvl);

  // Inference, const and allocation-light, safe to call from any thread.
  TextCache<T> encodeText(const std::vector<int>& ids) const;
  Mat<T> encodeFrame(const TextCache<T>& text, const RgbView& frame) const;  // [dim x M]

  // PyTorch-style names under `prefix`: tok_embed, text_pos, text_blocks.N, text_norm,
  // patch_embed.proj, image_pos, queries, fusion_blocks.N, out_norm.
  void addParams(const std::string& prefix, nn::ParamList<T>& out);
  const Config& config() const { return config_; }
  int vocabSize() const { return vocabSize_; }

  // The values of the vocabulary's number tokens (Tokenizer::tokenValues: one per id, NaN for a
  // word). A number's embedding is its token's plus num_embed of numberFeatures(value), so
  // that "20" and "25 metres" start out near each other and a number the training split never
  // had still reads as a size. Without values (the default) no token is a number.
  void setTokenValues(const std::vector<double>& values);

  nn::TokenEmbedding<T> tokEmbed;
  nn::PositionEmbedding<T> textPos, imagePos;
  std::vector<nn::TransformerBlock<T>> textBlocks;
  nn::LayerNorm<T> textNorm, outNorm;
  nn::PatchEmbedding<T> patchEmbed;
  nn::Parameter<T> queries;  // [M, dim]: row j is query token j
  std::vector<FusionBlock<T>> fusionBlocks;
  nn::Linear<T> numEmbed;  // [dim, kNumberFeatures], no bias, zeros at init

 private:
  Mat<T> numberColumns(const std::vector<int>& ids) const;
  Mat<T> tokenFeatures_;  // [kNumberFeatures x vocab]; zero columns for words
  void checkIds(const std::vector<int>& ids) const;
  Config config_;
  int vocabSize_ = 0;
  // Training caches.
  nn::Layout textLayout_, contextLayout_, tokenLayout_;
  std::vector<int> textOf_;
  int frames_ = 0;
};

}  // namespace fsd::agent::slow
