#pragma once
// A progress line on long runs, to stderr at most every `seconds`:
//   [stokesian] step 12000/100000 (12.0%)  3410 steps/s  ETA 25.8 s
#include <chrono>
#include <cstdint>

namespace stokesian {

class Progress {
 public:
  // Steps firstStep … totalSteps − 1 are to run (firstStep > 0 for a resumed run: the rate and
  // ETA count only this run's steps).
  explicit Progress(std::int64_t totalSteps, double seconds = 2.0, std::int64_t firstStep = 0);
  void operator()(std::int64_t step);  // call once per step (cheap: reads the clock)

 private:
  std::int64_t total_, first_;
  double interval_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace stokesian
