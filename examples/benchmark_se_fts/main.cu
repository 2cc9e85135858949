// Benchmark: one application of the Spectral Ewald FTS grand mobility (Interactor/spectralewald/
// SpectralEwaldFTS.h; SEASD Secs. 3, 5.3) to random unit-norm F, T, S (Eq. (78)'s test vectors) for a
// bidisperse suspension (λ = 2, y₂ = 0.5, random hard spheres) in a cubic periodic box, one JSON line
// per (N, φ, tolerance), N = 1e3, 3e3, 1e4, … within [--min-n, --max-n]:
//   time_setup_s:   setConfiguration (parameters, neighbour list, real-space matrix assembly);
//   time_apply_s:   one apply (𝔐 [F; T; S]);
//   time_real_s:    its real-space half (the SpMV of the assembled blocks, applyRealSpace);
//   time_wave_s:    its wave-space half (applyWaveSpace), of which
//   time_spread_s and time_gather_s are the particle-grid transfers alone (spread, gatherRealSpace),
//   time_fft_and_scaling_s = time_wave_s − spread − gather (the FFTs and the wave-space kernel: derived);
//   error:          e∞,r of Eq. (78) for U, Ω and E together (max over spheres of the relative error of
//                   the sphere's 11-vector) against the same operator at a 1000x tighter tolerance
//                   (at least 1e-6 in float, 1e-10 in double), for N <= --max-reference-n; -1 otherwise;
//   blocks, stored_blocks, matrix_bytes: the real-space matrix's pattern, its stored (upper) blocks
//                   and the bytes it holds;
// each time the mean over --reps calls after one warm-up, synchronised on the System stream. A case
// that throws (e.g. out of memory at the largest N) prints {"what", "N", "phi", "tolerance",
// "failure": the message} instead, and the next case runs.
//   benchmark_se_fts [--min-n 1000] [--max-n 100000] [--phi 0.1,0.45] [--tolerance 1e-3,1e-4]
//                    [--reps 5] [--max-reference-n 10000] [--transfers warp|portable] [--memory-gb G]
//                    [--r-cut-scale 1]
// --transfers: the particle-grid transfers on CUDA (SpectralEwaldFTS::Parameters::warpTransfers; the
// CPU always runs the portable path); --memory-gb G (CUDA): run as on a card with G GB free (the rest
// is held), for the memory-bound parameter choice at the largest N; 0: all of it. --r-cut-scale
// c1,c2,...: each case also with r_c = c times the automatic one (ξ = s/r_c and M follow: the rules'
// trade between real and wave space, for the cost model's constants), "r_cut_scale" in the line.
#include <stokesian.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

using namespace stokesian;

namespace {


// e∞,r of Eq. (78) over the 11-vectors [U Ω E] of each sphere (segment layout).
double maxRelativeError(const std::vector<real>& got, const std::vector<real>& want, int n) {
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    double d = 0, w = 0;
    for (int c = 0; c < 11; ++c) {
      const int k = c < 3 ? 3 * i + c : c < 6 ? 3 * n + 3 * i + c - 3 : 6 * n + 5 * i + c - 6;
      d += (double(got[k]) - want[k]) * (double(got[k]) - want[k]);
      w += double(want[k]) * want[k];
    }
    worst = std::max(worst, std::sqrt(d / w));
  }
  return worst;
}

// s with the characters JSON escapes (quote, backslash, control characters) replaced, for an
// exception's message in a JSON string.
std::string jsonEscaped(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += (static_cast<unsigned char>(ch) < 0x20) ? ' ' : ch;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  System system(argc, argv);
  system.requireOnlyOptions(
      {"--min-n", "--max-n", "--phi", "--tolerance", "--reps", "--max-reference-n", "--transfers", "--memory-gb",
       "--r-cut-scale"});
  const std::string transfers = system.option("--transfers", "warp", {"warp", "portable"});
  // A smaller card's memory: what is free beyond --memory-gb is held for the whole run, so that
  // the parameter choice (which budgets the free memory) sees what that card would have.
  const double memoryGB = system.option("--memory-gb", 0.0);
  require(memoryGB >= 0, "benchmark_se_fts: --memory-gb must be non-negative, got ", memoryGB);
  require(memoryGB == 0 || backendIsCuda, "benchmark_se_fts: --memory-gb ", memoryGB,
          " needs the CUDA backend (untouched host memory still counts as available)");
  const double freeBytes = double(memory::bytesAvailable());
  require(memoryGB == 0 || memoryGB * 1e9 <= freeBytes, "benchmark_se_fts: --memory-gb ", memoryGB,
          " exceeds the free memory of ", freeBytes / 1e9, " GB");
  const DeviceBuffer<real> held(memoryGB > 0 ? std::size_t((freeBytes - memoryGB * 1e9) / sizeof(real)) : 0);
  const long minN = system.option("--min-n", 1000L), maxN = system.option("--max-n", 100000L);
  const std::vector<double> phis = system.option("--phi", std::vector<double>{0.1, 0.45});
  const std::vector<double> tolerances = system.option("--tolerance", std::vector<double>{1e-3, 1e-4});
  const std::vector<double> cutoffScales = system.option("--r-cut-scale", std::vector<double>{1});
  for (double c : cutoffScales)
    require(std::isfinite(c) && c > 0, "benchmark_se_fts: --r-cut-scale must be positive and finite, got ", c);
  std::vector<std::pair<double, double>> cases;  // (tolerance, r_c scale)
  for (double tolerance : tolerances)
    for (double c : cutoffScales) cases.emplace_back(tolerance, c);
  const int reps = system.option("--reps", 5);
  const long maxReferenceN = system.option("--max-reference-n", 10000L);
  require(reps > 0, "benchmark_se_fts: --reps must be positive, got ", reps);
  const double eta = 1, referenceFloor = sizeof(real) == 8 ? 1e-10 : 1e-6;
  for (long requested : {1000L, 3000L, 10000L, 30000L, 100000L, 300000L, 1000000L}) {
    if (requested < minN || requested > maxN) continue;
    for (double phi : phis) {
      // The timing does not depend on how equilibrated the structure is: no Monte Carlo at full
      // size, and beyond 3000 spheres copies of a 3000-sphere cell (N within 0.1% of the request).
      const TiledSuspension t = tiledBidisperseHardSpheres(int(requested), phi, 2, 0.5, system.seed(), 0, 1.001);
      const BidisperseSuspension& s = t.suspension;
      const long n = long(t.positions.size());
      const Box box = Box::periodic(s.boxLength);
      ParticleData particles(system, int(n));
      particles.setRadii(s.radii);
      particles.setPositions(t.positions);
      // Eq. (78)'s test vectors: ‖F_i‖ = ‖T_i‖ = ‖S_i‖ = 1 in random directions.
      std::mt19937_64 gen(system.seed());
      std::normal_distribution<double> normal;
      const GrandMobilitySegments seg{int(n)};
      std::vector<real> in(seg.size());
      for (int i = 0; i < n; ++i) {
        const int offsets[3] = {3 * i, seg.torque() + 3 * i, seg.stresslet() + 5 * i};
        const int sizes[3] = {3, 3, 5};
        for (int b = 0; b < 3; ++b) {
          double v[5], norm2 = 0;
          for (int c = 0; c < sizes[b]; ++c) norm2 += (v[c] = normal(gen)) * v[c];
          for (int c = 0; c < sizes[b]; ++c) in[offsets[b] + c] = real(v[c] / std::sqrt(norm2));
        }
      }
      const std::vector<Real3> F(reinterpret_cast<const Real3*>(in.data()), reinterpret_cast<const Real3*>(in.data()) + n);
      const std::vector<Real3> T(reinterpret_cast<const Real3*>(in.data() + seg.torque()),
                                 reinterpret_cast<const Real3*>(in.data() + seg.torque()) + n);
      const DeviceBuffer<Real3> dF(F), dT(T);
      const DeviceBuffer<real> dS(std::vector<real>(in.begin() + seg.stresslet(), in.end()));
      const DeviceBuffer<real> dIn(in);
      for (const auto& [tolerance, cutoffScale] : cases) {
        try {
          SpectralEwaldFTS::Parameters p;
          p.tolerance = tolerance;
          p.warpTransfers = transfers == "warp";
          if (cutoffScale != 1) p.rCut = cutoffScale * SpectralEwaldFTS(p).chooseParameters(box, int(n), particles.maxRadius()).rCut;
          SpectralEwaldFTS far(p);
          Timer timer(system.stream());
          far.setConfiguration(particles, box, eta);
          const double setup = timer.seconds();
          DeviceBuffer<Real3> U, W;
          DeviceBuffer<real> E, grid, out(seg.size());
          const auto average = [&](auto&& call) {
            call();  // warm-up
            timer.restart();
            for (int k = 0; k < reps; ++k) call();
            return timer.seconds() / reps;
          };
          const double apply = average([&] { far.applySegments(dIn.data(), out.data()); });
          const double realSpace = average([&] { far.applyRealSpace(dF, dT, dS, U, W, E); });
          const double waveSpace = average([&] { far.applyWaveSpace(dF, dT, dS, U, W, E); });
          const double spread = average([&] { far.spread(dF, dT, dS, grid); });
          const double gather = average([&] { far.gatherRealSpace(grid, U, W, E); });
          double error = -1;
          if (n <= maxReferenceN) {
            SpectralEwaldFTS::Parameters rp;
            rp.tolerance = std::max(referenceFloor, tolerance * 1e-3);
            SpectralEwaldFTS reference(rp);
            reference.setConfiguration(particles, box, eta);
            DeviceBuffer<real> want(seg.size());
            reference.applySegments(dIn.data(), want.data());
            error = maxRelativeError(out.toHost(), want.toHost(), int(n));
          }
          const SpectralEwaldFTS::Chosen& c = far.chosen();
          std::printf("{\"what\": \"se_fts\", \"N\": %ld, \"phi\": %g, \"lambda\": 2, \"y2\": 0.5, \"tolerance\": %g, \"r_cut_scale\": %g, "
                      "\"time_setup_s\": %.5g, \"time_apply_s\": %.5g, \"time_real_s\": %.5g, \"time_wave_s\": %.5g, "
                      "\"time_spread_s\": %.5g, \"time_gather_s\": %.5g, \"time_fft_and_scaling_s\": %.5g, \"error\": %.3g, "
                      "\"xi\": %.5g, \"r_cut\": %.5g, \"grid\": %d, \"support\": %d, \"shape\": %.4g, \"blocks\": %lld, "
                      "\"stored_blocks\": %lld, \"matrix_bytes\": %.4g, \"image_sum\": %s, \"transfers\": \"%s\", \"memory_gb\": %.4g, "
                      "\"real\": \"%s\", \"device\": \"%s\"}\n",
                      n, phi, tolerance, cutoffScale, setup, apply, realSpace, waveSpace, spread, gather,
                      std::max(0.0, waveSpace - spread - gather), error, c.xi, c.rCut, c.grid, c.support, c.shape,
                      c.blocks, c.storedBlocks, c.matrixBytes, c.imageSum ? "true" : "false", backendIsCuda ? transfers.c_str() : "portable", memoryGB > 0 ? memoryGB : freeBytes / 1e9, sizeof(real) == 8 ? "double" : "float",
                      system.deviceName().c_str());
          std::fflush(stdout);
        } catch (const std::exception& e) {  // e.g. out of memory at the largest N: say so, go on
          std::printf("{\"what\": \"se_fts\", \"N\": %ld, \"phi\": %g, \"tolerance\": %g, \"failure\": \"%s\", "
                      "\"device\": \"%s\"}\n", n, phi, tolerance, jsonEscaped(e.what()).c_str(), system.deviceName().c_str());
          std::fflush(stdout);
        }
      }
    }
  }
}
