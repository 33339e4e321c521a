// The dual-system runtime's flags, shared by `play`, `eval` and `table latency` (--mode,
// --time-scale, --fresh, --slow-ms, --fast-pass-ms), and Ctrl-C as a cancel flag for runs
// that must join their threads and leave no partial output.
#pragma once

#include <CLI/CLI.hpp>
#include <atomic>
#include <optional>
#include <string>

#include "agent/runtime/dual_system.h"

namespace fsd::tools {

struct DualFlags {
  std::string mode;  // "" = the command's default
  double time_scale = 0.01;
  bool fresh = false;
  double slow_ms = agent::kDefaultSlowMs;
  double fast_pass_ms = agent::kDefaultFastPassMs;
};

// Adds the flags to `cmd`; `defaultMode` is what --help states for an omitted --mode.
void addDualFlags(CLI::App* cmd, DualFlags& flags, const std::string& defaultMode);
// The runtime's config for the flags; nullopt when --mode was not given.
std::optional<agent::DualSystemConfig> dualConfig(const DualFlags& flags);

// While alive, SIGINT (Ctrl-C) and SIGTERM set flag() instead of killing the process; a second
// Ctrl-C kills as usual.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;
  static const std::atomic<bool>& flag();
};

}  // namespace fsd::tools
