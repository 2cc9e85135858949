// Benchmark: batched 2D real-to-complex and complex-to-real transforms of FFTPlan (utils/FFT.h) on
// n x n planes, the shape of the DP-Stokes solver's x-y transforms (DoublyPeriodicStokesSolver:
// one batch of nz planes per velocity component). How the time per point depends on the prime
// factors of n decides which of two nearly equal FFT-friendly grid sizes DP-FCM should pick (e.g.
// 4802 = 2·7⁴ and 4800 = 2⁶·3·5² for the w = 6 roller layer at 10⁶ particles). One JSON line per n:
//   {"what":"fft2d","n":...,"batch":...,"time_r2c_s":...,"time_c2r_s":...,"ns_per_point":...}
// (ns_per_point: (r2c + c2r) / (n² batch)), each time the mean over --reps calls after one warm-up.
//   benchmark_fft [--sizes 3360,3375,3456,4800,4802,4860] [--batch 19] [--reps 5]
#include <stokesian.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "utils/FFT.h"

using namespace stokesian;

int main(int argc, char** argv) {
  System system(argc, argv);
  system.requireOnlyOptions({"--sizes", "--batch", "--reps"});
  const std::vector<double> sizes =
      system.option("--sizes", std::vector<double>{3360, 3375, 3456, 4800, 4802, 4860});
  const int batch = system.option("--batch", 19), reps = system.option("--reps", 5);
  require(batch >= 1, "benchmark_fft: --batch must be >= 1, got ", batch);
  require(reps >= 1, "benchmark_fft: --reps must be >= 1, got ", reps);
  for (const double size : sizes)
    require(size >= 1 && size == std::floor(size), "benchmark_fft: --sizes must be positive integers, got ", size);
  for (const double size : sizes) {
    const int n = int(size);
    try {
      const Stream& stream = system.stream();
      FFTPlan<real> forward(FFTDescription{FFTKind::R2C, {n, n}, batch}, stream);
      FFTPlan<real> inverse(FFTDescription{FFTKind::C2R, {n, n}, batch}, stream);
      DeviceBuffer<real> field(forward.realSpaceSize());
      DeviceBuffer<Complex<real>> spectrum(forward.fourierSpaceSize());
      field.fillZero(stream);
      forward.forward(field.data(), spectrum.data());
      inverse.inverse(spectrum.data(), field.data());
      Timer timer(stream);
      for (int k = 0; k < reps; ++k) forward.forward(field.data(), spectrum.data());
      const double r2c = timer.seconds() / reps;
      timer.restart();
      for (int k = 0; k < reps; ++k) inverse.inverse(spectrum.data(), field.data());
      const double c2r = timer.seconds() / reps;
      std::printf("{\"what\":\"fft2d\",\"n\":%d,\"batch\":%d,\"reps\":%d,\"time_r2c_s\":%.6e,\"time_c2r_s\":%.6e,"
                  "\"ns_per_point\":%.4f,\"backend\":\"%s\",\"real\":\"%s\",\"gpu\":\"%s\"}\n",
                  n, batch, reps, r2c, c2r, 1e9 * (r2c + c2r) / (double(n) * n * batch), backendName,
                  sizeof(real) == 4 ? "float" : "double", system.deviceName().c_str());
      std::fflush(stdout);
    } catch (const std::exception& e) {
      std::printf("{\"what\":\"fft2d\",\"n\":%d,\"error\":\"%s\"}\n", n, e.what());
      std::fflush(stdout);
    }
  }
}
