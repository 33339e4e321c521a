#include "tools/progress.h"

#include <cstdio>

#include "core/cluster.h"

namespace fsd::tools {

ProgressBar::ProgressBar(std::string what, std::string unit)
    : what_(std::move(what)), unit_(std::move(unit)), start_(std::chrono::steady_clock::now()) {}

void ProgressBar::update(long long done, long long total, long long skipped,
                         const std::string& note) {
  // Under mpirun, rank 0 draws the job's bar.
  if (!cluster::isRoot()) return;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = s > 0 ? static_cast<double>(done - skipped) / s : 0;
  const double frac = total > 0 ? static_cast<double>(done) / static_cast<double>(total) : 1;
  const int filled = static_cast<int>(frac * 30);
  const long long eta =
      rate > 0 ? static_cast<long long>(static_cast<double>(total - done) / rate) : 0;
  std::fprintf(stderr, "\r%s [%s%s] %lld/%lld %5.1f %% %6.0f %s/s  ETA %lldm%02llds %s",
               what_.c_str(), std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(30 - filled), '.').c_str(), done, total,
               100 * frac, rate, unit_.c_str(), eta / 60, eta % 60, note.c_str());
  if (done >= total) std::fprintf(stderr, "\n");
  std::fflush(stderr);
}

}  // namespace fsd::tools
