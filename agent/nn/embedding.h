// Layers that turn inputs into tokens: token ids, learned positions, the sinusoidal embedding
// of a scalar (the diffusion step) and patches of an image. Outputs follow tensor.h's
// [features x tokens] layout.
#pragma once

#include <string>
#include <vector>

#include "agent/nn/param.h"

namespace fsd::nn {

// nn.Embedding: weight [vocab, dim], token i -> row i.
template <typename T>
class TokenEmbedding {
 public:
  TokenEmbedding() = default;
  TokenEmbedding(int vocab, int dim);
  void init(Rng& rng, double stddev = 0.02);
  Mat<T> forward(const std::vector<int>& ids);
  void backward(const Mat<T>& dy);  // accumulates weight.grad
  void addParams(const std::string& prefix, ParamList<T>& out);

  Parameter<T> weight;

 private:
  std::vector<int> ids_;
};

// Learned absolute positions: weight [maxLength, dim]; token j of every sample gets row j.
template <typename T>
class PositionEmbedding {
 public:
  PositionEmbedding() = default;
  PositionEmbedding(int maxLength, int dim);
  void init(Rng& rng, double stddev = 0.02);
  Mat<T> forward(const Mat<T>& x, const Layout& layout);  // x + positions
  Mat<T> backward(const Mat<T>& dy);                      // dx = dy; accumulates weight.grad
  void addParams(const std::string& prefix, ParamList<T>& out);

  Parameter<T> weight;

 private:
  Layout layout_;
};

// DiT's timestep embedding: [cos(t f_i); sin(t f_i)] with f_i = maxPeriod^(-i/half), one
// column per scalar. dim must be even.
template <typename T>
Mat<T> sinusoidalEmbedding(const std::vector<T>& t, int dim, double maxPeriod = 10000.0);
// d loss / d t for each scalar, given d loss / d embedding.
template <typename T>
std::vector<T> sinusoidalEmbeddingBackward(const std::vector<T>& t, const Mat<T>& dy,
                                           double maxPeriod = 10000.0);

// ViT patch embedding: a Conv2d with kernel = stride = patch, i.e. a Linear over each flattened
// patch. weight [dim, channels, patch, patch] (PyTorch's Conv2d shape), bias [dim]. Images are
// columns of a [channels*height*width x samples] matrix in CHW order; patches come out
// row-major (left to right, then top to bottom), height/patch * width/patch tokens per image.
template <typename T>
class PatchEmbedding {
 public:
  struct Config {
    int channels = 3, height = 224, width = 224, patch = 16, dim = 256;
  };
  PatchEmbedding() = default;
  explicit PatchEmbedding(const Config& config);
  void init(Rng& rng);
  int patchesPerImage() const {
    return (config_.height / config_.patch) * (config_.width / config_.patch);
  }
  Mat<T> forward(const Mat<T>& images);
  Mat<T> backward(const Mat<T>& dy);  // returns d loss / d images
  void addParams(const std::string& prefix, ParamList<T>& out);

  Parameter<T> weight, bias;

 private:
  Mat<T> im2col(const Mat<T>& images) const;
  Config config_;
  Mat<T> cols_;
  int samples_ = 0;
};

}  // namespace fsd::nn
