// Small configs and seeded inputs shared by the slow system's tests.
#pragma once

#include <cstdint>
#include <vector>

#include "agent/slow/slow_system.h"
#include "core/random.h"

namespace fsd::agent::slow::test {

// dim 8, 2 heads, one text block, two fusion blocks, 2 queries, 8x8 frames of 4x4 patches.
inline Config tinyConfig() {
  Config c;
  c.dim = 8;
  c.heads = 2;
  c.mlp_hidden = 12;
  c.text_blocks = 1;
  c.fusion_blocks = 2;
  c.queries = 2;
  c.image_size = 8;
  c.patch = 4;
  c.max_text_tokens = 8;
  return c;
}

// A frame of seeded bytes, stored with `pad` extra bytes per row to exercise the stride.
struct TestFrame {
  std::vector<std::uint8_t> bytes;
  int size = 0;
  long stride = 0;
  RgbView view() const { return {bytes.data(), size, size, stride}; }
};
inline TestFrame randomFrame(std::uint64_t seed, int size, int pad = 0) {
  TestFrame f;
  f.size = size;
  f.stride = 3L * size + pad;
  f.bytes.resize(std::size_t(f.stride * size));
  Rng rng(seed);
  for (auto& b : f.bytes) b = std::uint8_t(rng.integer(0, 255));
  return f;
}

inline std::vector<int> randomIds(std::uint64_t seed, int n, int vocab) {
  Rng rng(seed);
  std::vector<int> ids;
  for (int i = 0; i < n; ++i) ids.push_back(rng.integer(0, vocab - 1));
  return ids;
}

}  // namespace fsd::agent::slow::test
