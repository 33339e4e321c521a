// The slow system's inference path (text once, frames after) against its training path, its
// inputs, and its sizes.
#include <catch2/catch.hpp>
#include <limits>

#include "agent/nn/param.h"
#include "core/error.h"
#include "slow_test_util.h"

using namespace fsd::agent::slow;

using fsd::nn::Rng;

namespace {

template <typename T>
T relativeError(const Mat<T>& a, const Mat<T>& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(T(1), b.cwiseAbs().maxCoeff());
}

}  // namespace

TEST_CASE("Frames become CHW columns centred in [-1, 1], any row stride", "[slow]") {
  const auto f = test::randomFrame(1, 8, 5);
  const auto col = imageColumn<float>(f.view(), 8);
  REQUIRE(col.size() == 3 * 64);
  const long stride = f.stride;
  // Pixel (x 3, y 5), green: channel 1.
  REQUIRE(col(64 + 5 * 8 + 3) == float(f.bytes[std::size_t(5 * stride + 3 * 3 + 1)]) / 127.5f - 1);
  REQUIRE(col.minCoeff() >= -1.0f);
  REQUIRE(col.maxCoeff() <= 1.0f);
  REQUIRE_THROWS_WITH(imageColumn<float>(f.view(), 16),
                      "frame of 8x8 pixels; the slow system takes 16x16 RGB frames");
}

TEST_CASE("encodeText + encodeFrame equal the training forward pass", "[slow]") {
  for (const Config& c : {test::tinyConfig(), Config{}}) {
    const int vocab = 40;
    SlowSystem<float> slow(c, vocab);
    Rng rng(3);
    slow.init(rng);
    // Random norms and queries as well, so that nothing is an identity by accident.
    fsd::nn::ParamList<float> params;
    slow.addParams("slow", params);
    for (auto& p : params)
      if (p.name.find("norm") != std::string::npos || p.name.find("num_embed") != std::string::npos)
        for (Eigen::Index i = 0; i < p.param->value.size(); ++i)
          p.param->value.data()[i] += float(0.3 * rng.uniform(-1, 1));
    // Every third id a number, so that their value features take both paths too.
    std::vector<double> values(vocab, std::numeric_limits<double>::quiet_NaN());
    for (int id = 5; id < vocab; id += 3) values[std::size_t(id)] = 5.0 * id;
    slow.setTokenValues(values);
    const std::vector<int> ids = test::randomIds(4, std::min(c.max_text_tokens, 30), vocab);
    const TextCache<float> text = slow.encodeText(ids);
    REQUIRE(text.tokens() == int(ids.size()));
    Mat<float> images(3 * c.image_size * c.image_size, 2);
    std::vector<test::TestFrame> frames = {test::randomFrame(5, c.image_size, 3),
                                           test::randomFrame(6, c.image_size)};
    for (int f = 0; f < 2; ++f)
      images.col(f) = imageColumn<float>(frames[std::size_t(f)].view(), c.image_size);
    const Mat<float> ref = slow.forward({ids}, images, {0, 0});
    REQUIRE(ref.rows() == c.dim);
    REQUIRE(ref.cols() == 2 * c.queries);
    for (int f = 0; f < 2; ++f) {
      const Mat<float> vl = slow.encodeFrame(text, frames[std::size_t(f)].view());
      INFO("dim " << c.dim << " frame " << f);
      REQUIRE(vl.rows() == c.dim);
      REQUIRE(vl.cols() == c.queries);
      REQUIRE(relativeError<float>(vl, ref.middleCols(f * c.queries, c.queries)) < 1e-4f);
    }
  }
}

TEST_CASE("The slow system is deterministic and its inference does not depend on history",
          "[slow]") {
  const Config c = test::tinyConfig();
  SlowSystem<float> a(c, 9), b(c, 9);
  Rng ra(11), rb(11);
  a.init(ra);
  b.init(rb);
  const auto frame = test::randomFrame(2, 8);
  const auto other = test::randomFrame(3, 8);
  const auto ta = a.encodeText({2, 4, 3}), tb = b.encodeText({2, 4, 3});
  const Mat<float> first = a.encodeFrame(ta, frame.view());
  a.encodeFrame(ta, other.view());  // an earlier frame leaves nothing behind
  const Mat<float> again = a.encodeFrame(ta, frame.view());
  REQUIRE(first == again);
  REQUIRE(first == b.encodeFrame(tb, frame.view()));
}

TEST_CASE("Bad inputs to the slow system are one-line errors", "[slow]") {
  const Config c = test::tinyConfig();
  SlowSystem<float> slow(c, 9);
  REQUIRE_THROWS_WITH(slow.encodeText({}), Catch::Contains("instruction of 0 tokens"));
  REQUIRE_THROWS_WITH(slow.encodeText(std::vector<int>(9, 2)),
                      Catch::Contains("expected 1 to max_text_tokens (8)"));
  REQUIRE_THROWS_WITH(slow.encodeText({2, 9}),
                      "slow system: token id 9 outside the vocabulary of 9");
  const auto text = slow.encodeText({2, 3});
  const auto big = test::randomFrame(1, 16);
  REQUIRE_THROWS_WITH(slow.encodeFrame(text, big.view()), Catch::Contains("takes 8x8 RGB frames"));
  Config bad = c;
  bad.heads = 3;
  REQUIRE_THROWS_AS(SlowSystem<float>(bad, 9), fsd::Error);
  REQUIRE_THROWS_WITH(SlowSystem<float>(bad, 9),
                      "slow system: heads: expected a divisor of dim (8), got 3");
  bad = c;
  bad.patch = 3;
  REQUIRE_THROWS_WITH(SlowSystem<float>(bad, 9),
                      "slow system: patch: expected a divisor of image_size (8), got 3");
  REQUIRE_THROWS_WITH(SlowSystem<float>(c, 3), Catch::Contains("vocabulary of 3 tokens"));
}

TEST_CASE("Default slow system: 36 patch tokens, 8 query tokens, parameter count", "[slow]") {
  const Config c;
  REQUIRE(c.patches() == 36);
  SlowSystem<float> slow(c, 152);
  fsd::nn::ParamList<float> params;
  slow.addParams("slow", params);
  REQUIRE(fsd::nn::findParam(params, "slow.queries")->shape == std::vector<std::int64_t>{8, 128});
  REQUIRE(fsd::nn::findParam(params, "slow.patch_embed.proj.weight")->shape ==
          std::vector<std::int64_t>{128, 3, 16, 16});
  REQUIRE(fsd::nn::findParam(params, "slow.fusion_blocks.1.cross_attn.k.weight") != nullptr);
  REQUIRE(fsd::nn::findParam(params, "slow.text_blocks.1.attn.q.weight") != nullptr);
  INFO("slow parameters " << fsd::nn::countParams(params));
  REQUIRE(fsd::nn::countParams(params) < 1200000);
}
