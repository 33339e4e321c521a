// The VLSF buffer (paper Algorithm 1): the slow system's latest VL_sf for the fast system.
// Latest wins; every publish gets the next version (1, 2, ...) and carries the step and the
// time of its frame. One writer, any number of readers on other threads.
//
// A seqlock over a ring of slots: the writer fills the slot after the newest one and never
// waits for anybody; a reader copies the newest slot and retries only when the writer was
// rewriting that very slot meanwhile (it would have to fall `slots` versions behind). Every
// shared word is an atomic (relaxed for the payload, fenced as in Boehm's seqlock recipe), so a
// reader never sees a torn snapshot, and as it only accepts the slot of the newest version it
// loaded, it never sees a version older than one it saw before.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "agent/nn/tensor.h"

namespace fsd::agent::slow {

struct VlsfSnapshot {
  std::uint64_t version = 0;  // 0: nothing published yet
  std::int64_t step = 0;      // the step of the frame it was computed from
  double frame_time_s = 0;    // that frame's time (simulated or wall, as the writer chose)
  nn::Mat<float> tokens;      // [dim x tokens]
};

class VlsfBuffer {
 public:
  // slots >= 2; more slots make a reader's retry rarer still.
  VlsfBuffer(int dim, int tokens, int slots = 4);
  VlsfBuffer(const VlsfBuffer&) = delete;
  VlsfBuffer& operator=(const VlsfBuffer&) = delete;

  int dim() const { return dim_; }
  int tokens() const { return tokens_; }

  // The writer (one thread at a time; a second concurrent writer is a logic_error). Returns the
  // new version. tokens must be [dim x tokens].
  std::uint64_t publish(const nn::ConstRef<float>& tokens, std::int64_t step, double frameTime_s);

  // Readers. version(): the newest published version, 0 before the first; one atomic load.
  std::uint64_t version() const { return latest_.load(std::memory_order_acquire); }
  bool hasNewerThan(std::uint64_t seen) const { return version() > seen; }
  // Copies the newest snapshot into `out` (reusing its storage); false before the first
  // publish. The copy is consistent and at least as new as version() was at the call.
  bool read(VlsfSnapshot& out) const;
  // read() only when a version newer than `seen` exists; false (out untouched) otherwise.
  bool readIfNewer(std::uint64_t seen, VlsfSnapshot& out) const;

 private:
  struct Slot {
    std::atomic<std::uint64_t> seq{0};  // odd while being written
    std::atomic<std::uint64_t> version{0};
    std::atomic<std::int64_t> step{0};
    std::atomic<double> time{0};
    std::unique_ptr<std::atomic<float>[]> values;
  };
  int dim_, tokens_, slots_;
  std::unique_ptr<Slot[]> ring_;
  std::atomic<std::uint64_t> latest_{0};
  std::atomic<bool> writing_{false};
};

}  // namespace fsd::agent::slow
