#include "tools/dual_flags.h"

#include <signal.h>

#include "tools/parse_args.h"

namespace fsd::tools {

void addDualFlags(CLI::App* cmd, DualFlags& f, const std::string& defaultMode) {
  cmd->add_option("--mode", f.mode,
                  "dual-system runtime (policy fsd): async, lockstep or virtual (default " +
                      defaultMode + ")")
      ->check(oneOf({"async", "lockstep", "virtual"}));
  cmd->add_option("--time-scale", f.time_scale,
                  "async: wall seconds per simulated second of flight (1 = a real UAV)")
      ->check(positiveNumber())
      ->capture_default_str();
  cmd->add_flag("--fresh", f.fresh,
                "async, virtual: wait for the waypoint's own VL_sf before the last pass");
  cmd->add_option("--slow-ms", f.slow_ms, "virtual: declared slow-system time per frame")
      ->capture_default_str();
  cmd->add_option("--fast-pass-ms", f.fast_pass_ms,
                  "virtual: declared fast-system time per denoising pass")
      ->capture_default_str();
}

std::optional<agent::DualSystemConfig> dualConfig(const DualFlags& f) {
  if (f.mode.empty()) return std::nullopt;
  agent::DualSystemConfig c;
  c.mode = *agent::parseDualMode(f.mode);
  c.time_scale = f.time_scale;
  c.fresh = f.fresh;
  c.slow_ms = f.slow_ms;
  c.fast_pass_ms = f.fast_pass_ms;
  fieldsAsFlags({{"dual-system runtime: time_scale", "--time-scale"},
                 {"dual-system runtime: slow_ms", "--slow-ms"},
                 {"dual-system runtime: fast_pass_ms", "--fast-pass-ms"}},
                [&] {
                  agent::checkDualSystemConfig(c);
                  return 0;
                });
  return c;
}

namespace {
std::atomic<bool> gInterrupted{false};
struct sigaction gOldInt, gOldTerm;
extern "C" void onInterrupt(int sig) {
  if (gInterrupted.load()) {
    // The second one: as if no one had asked.
    ::signal(sig, SIG_DFL);
    ::raise(sig);
    return;
  }
  gInterrupted.store(true);
}
}  // namespace

InterruptGuard::InterruptGuard() {
  struct sigaction sa {};
  sa.sa_handler = onInterrupt;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, &gOldInt);
  ::sigaction(SIGTERM, &sa, &gOldTerm);
}

InterruptGuard::~InterruptGuard() {
  ::sigaction(SIGINT, &gOldInt, nullptr);
  ::sigaction(SIGTERM, &gOldTerm, nullptr);
}

const std::atomic<bool>& InterruptGuard::flag() {
  return gInterrupted;
}

}  // namespace fsd::tools
