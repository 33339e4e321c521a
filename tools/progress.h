// The progress bar of long commands (dataset build, eval) on stderr, redrawn in place:
//   "\rbuilding [#####.........................] 1200/30000   4.0 %    310 ep/s  ETA 1m33s "
// with an optional note after the ETA (eval's running SR, train's loss).
#pragma once

#include <chrono>
#include <string>

namespace fsd::tools {

class ProgressBar {
 public:
  // `unit` names what the rate counts ("ep" -> "310 ep/s").
  explicit ProgressBar(std::string what, std::string unit = "ep");
  // `done` of `total`; `skipped` of the done ones were done before this run started (a resumed
  // evaluation), so the rate and the ETA count only the work this run did. A newline follows
  // the last update (done == total).
  void update(long long done, long long total, long long skipped = 0, const std::string& note = "");
  void operator()(long long done, long long total) { update(done, total); }

 private:
  std::string what_, unit_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace fsd::tools
