#include "agent/slow/vlsf_buffer.h"

#include <stdexcept>
#include <string>

namespace fsd::agent::slow {

VlsfBuffer::VlsfBuffer(int dim, int tokens, int slots) : dim_(dim), tokens_(tokens), slots_(slots) {
  if (dim <= 0 || tokens <= 0 || slots < 2)
    throw std::invalid_argument("VLSF buffer: dim and tokens must be positive, slots >= 2");
  ring_ = std::make_unique<Slot[]>(std::size_t(slots));
  const std::size_t n = std::size_t(dim) * std::size_t(tokens);
  for (int s = 0; s < slots; ++s) {
    ring_[std::size_t(s)].values = std::make_unique<std::atomic<float>[]>(n);
    for (std::size_t i = 0; i < n; ++i)
      ring_[std::size_t(s)].values[i].store(0.0f, std::memory_order_relaxed);
  }
}

std::uint64_t VlsfBuffer::publish(const nn::ConstRef<float>& tokens, std::int64_t step,
                                  double frameTime_s) {
  if (tokens.rows() != dim_ || tokens.cols() != tokens_)
    throw std::invalid_argument("VLSF buffer: tokens of " + std::to_string(tokens.rows()) + "x" +
                                std::to_string(tokens.cols()) + ", the buffer holds " +
                                std::to_string(dim_) + "x" + std::to_string(tokens_));
  if (writing_.exchange(true, std::memory_order_acquire))
    throw std::logic_error("VLSF buffer: two writers at once");
  const std::uint64_t v = latest_.load(std::memory_order_relaxed) + 1;
  Slot& s = ring_[std::size_t(v % std::uint64_t(slots_))];
  const std::uint64_t seq = s.seq.load(std::memory_order_relaxed);
  s.seq.store(seq + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  s.version.store(v, std::memory_order_relaxed);
  s.step.store(step, std::memory_order_relaxed);
  s.time.store(frameTime_s, std::memory_order_relaxed);
  for (Eigen::Index c = 0, i = 0; c < tokens.cols(); ++c)
    for (Eigen::Index r = 0; r < tokens.rows(); ++r, ++i)
      s.values[std::size_t(i)].store(tokens(r, c), std::memory_order_relaxed);
  s.seq.store(seq + 2, std::memory_order_release);
  latest_.store(v, std::memory_order_release);
  writing_.store(false, std::memory_order_release);
  return v;
}

bool VlsfBuffer::read(VlsfSnapshot& out) const {
  out.tokens.resize(dim_, tokens_);
  for (;;) {
    const std::uint64_t v = latest_.load(std::memory_order_acquire);
    if (v == 0) return false;
    const Slot& s = ring_[std::size_t(v % std::uint64_t(slots_))];
    const std::uint64_t seq0 = s.seq.load(std::memory_order_acquire);
    if (seq0 & 1) continue;  // being rewritten with a newer version: take that one next
    const std::uint64_t version = s.version.load(std::memory_order_relaxed);
    const std::int64_t step = s.step.load(std::memory_order_relaxed);
    const double time = s.time.load(std::memory_order_relaxed);
    float* dst = out.tokens.data();
    const std::size_t n = std::size_t(dim_) * std::size_t(tokens_);
    for (std::size_t i = 0; i < n; ++i) dst[i] = s.values[i].load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    // A torn copy, or a slot the writer lapped with a newer version: reading `latest_` again
    // keeps the versions one reader sees in the order the writer published them.
    if (s.seq.load(std::memory_order_relaxed) != seq0 || version != v) continue;
    out.version = version;
    out.step = step;
    out.frame_time_s = time;
    return true;
  }
}

bool VlsfBuffer::readIfNewer(std::uint64_t seen, VlsfSnapshot& out) const {
  if (!hasNewerThan(seen)) return false;
  return read(out);
}

}  // namespace fsd::agent::slow
