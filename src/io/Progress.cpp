#include "io/Progress.h"

#include <cstdio>

namespace stokesian {

Progress::Progress(std::int64_t totalSteps, double seconds, std::int64_t firstStep)
    : total_(totalSteps), first_(firstStep), interval_(seconds), start_(std::chrono::steady_clock::now()), last_(start_) {}

void Progress::operator()(std::int64_t step) {
  const auto now = std::chrono::steady_clock::now();
  const bool finished = step + 1 == total_;
  if (!finished && std::chrono::duration<double>(now - last_).count() < interval_) return;
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double done = double(step + 1), rate = elapsed > 0 ? (done - first_) / elapsed : 0;
  std::fprintf(stderr, "[stokesian] step %lld/%lld (%.1f%%)  %.3g steps/s  ETA %.1f s\n", (long long)(step + 1),
               (long long)total_, 100.0 * done / double(total_), rate, rate > 0 ? (total_ - done) / rate : 0.0);
}

}  // namespace stokesian
