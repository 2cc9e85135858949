// Benchmark: the PSE mobility (Interactor/PSEMobility.h) on spheres of radius a = 1 at volume
// fraction phi in a cubic periodic box, one JSON line per N (N = 1e4, 2e4, 4e4, 1e5, 2e5, ... within
// [--min-n, --max-n]):
//   {"what":"pse","N":...,"time_mf_s":...,"time_sample_s":...,"time_step_s":...,"lanczos_iterations":...,...}
//  * time_mf_s:     one M·F (apply: wave space + real space) at the ξ chosen for a BD step (the
//                   default workload weight realProductsPerWaveProduct = 5, PSEMobility.h);
//  * time_mf_alone_s, xi_mf_alone, grid_mf_alone: one M·F at the ξ the cost model picks for M·F
//                   alone (realProductsPerWaveProduct = 1), what a deterministic user would set;
//  * error:         relative 2-norm error of M·F against PSE at a 100x tighter tolerance (at most
//                   1e-5), for N <= --max-reference-n (default 2e5); -1 where not computed;
//  * time_real_s, time_wave_s: its two halves alone (applyRealSpace, applyWaveSpace); with
//                   cost_real, cost_wave (the cost model's terms) they calibrate realCost : waveCost;
//  * time_sample_s: one Brownian sample (sampleSqrtMobility: wave-space noise + Lanczos real space);
//  * time_mf_and_sample_s: M·F plus the sample in one applyWithNoise call, the product of a BD step
//                   (the wave-space halves share one grid pass, so it is less than the two above);
//  * time_step_s:   one BrownianHydrodynamics step (kT = 1, dt = 1e-4) with PairForces<SoftRepulsion>
//                   (ε = 4 kT, b = 0.1 a): configuration, forces, applyWithNoise, the update;
// each the mean over --reps calls after two warm-up calls, synchronised on the System stream.
// --xi > 0 fixes the splitting parameter (default 0: the cost model's choice).
//   benchmark_pse [--min-n 10000] [--max-n 4000000] [--phi 0.1] [--tolerance 1e-3] [--reps 10] [--xi 0]
//                 [--max-reference-n 200000]
#include <stokesian.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "Interactor/PSEMobility.h"

using namespace stokesian;

int main(int argc, char** argv) {
  System system(argc, argv);
  system.requireOnlyOptions({"--min-n", "--max-n", "--phi", "--tolerance", "--reps", "--xi", "--max-reference-n"});
  const long minN = system.option("--min-n", 10000L), maxN = system.option("--max-n", 4000000L);
  const double phi = system.option("--phi", 0.1), tolerance = system.option("--tolerance", 1e-3);
  const int reps = system.option("--reps", 10);
  const double xi = system.option("--xi", 0.0);  // 0: the automatic (cost-model) splitting parameter
  const long maxReferenceN = system.option("--max-reference-n", 200000L);
  std::vector<long> sizes;
  for (long decade = 1; decade <= maxN; decade *= 10)
    for (long m : {1L, 2L, 4L})
      if (m * decade >= minN && m * decade <= maxN) sizes.push_back(m * decade);
  for (const long n : sizes) {
    try {
      const real L = real(std::cbrt(n * 4.0 / 3.0 * M_PI / phi));
      const Box box = Box::periodic(L);
      ParticleData particles(system, int(n));
      particles.setRadii(1);
      particles.setPositions(cubicLattice(box, int(n), real(0.05), system.seed()));
      PSEMobility::Parameters pp;
      pp.tolerance = tolerance;
      pp.xi = xi;
      BrownianHydrodynamics bd(particles, PSEMobility(pp), {box, real(1e-4), real(1), real(1)});
      SoftRepulsion::Parameters sp;
      sp.strength = 4;
      bd.add(PairForces<SoftRepulsion>(particles, SoftRepulsion(sp)));
      for (int k = 0; k < 2; ++k) bd.forwardTime();  // warm-up: lists, plans, the Lanczos basis
      Timer timer(system.stream());
      for (int k = 0; k < reps; ++k) bd.forwardTime();
      const double step = timer.seconds() / reps;

      PSEMobility& pse = dynamic_cast<PSEMobility&>(bd.mobility());  // configured by the last step
      std::mt19937 rng(1);
      std::normal_distribution<double> g;
      std::vector<Real3> F(n);
      for (auto& f : F) f = {real(g(rng)), real(g(rng)), real(g(rng))};
      DeviceBuffer<Real3> forces(F), velocities;
      for (int k = 0; k < 2; ++k) pse.apply(forces, nullptr, velocities, nullptr);
      timer.restart();
      for (int k = 0; k < reps; ++k) pse.apply(forces, nullptr, velocities, nullptr);
      const double mf = timer.seconds() / reps;
      for (int k = 0; k < 2; ++k) pse.sampleSqrtMobility(3, std::uint64_t(k), velocities, nullptr);
      timer.restart();
      double iterations = 0;
      for (int k = 0; k < reps; ++k) {
        pse.sampleSqrtMobility(3, std::uint64_t(100 + k), velocities, nullptr);
        iterations += pse.report().lanczosIterations;
      }
      const double sample = timer.seconds() / reps;
      // What a BD step asks of the solver: M·F plus the scaled sample in one applyWithNoise call
      // (the wave-space parts share one grid pass).
      timer.restart();
      for (int k = 0; k < reps; ++k) pse.applyWithNoise(forces, nullptr, real(1), 3, std::uint64_t(200 + k), velocities, nullptr);
      const double mfAndSample = timer.seconds() / reps;
      SimulationState state;  // for the solvers configured directly below (viscosity 1, as the BD run)
      state.box = box;
      state.viscosity = 1;
      // Accuracy where affordable (N <= --max-reference-n): against PSE at a 100x tighter tolerance
      // (at most 1e-5, near the float floor; test_pse validates PSE itself against the Ewald sum).
      double error = -1;
      if (n <= maxReferenceN) {
        PSEMobility::Parameters rp = pp;
        rp.tolerance = std::max(1e-5, tolerance / 100);
        rp.xi = 0;
        PSEMobility reference(rp);
        reference.setConfiguration(particles, state);
        pse.setConfiguration(particles, state);  // both see the same particle order
        DeviceBuffer<Real3> want;
        reference.apply(forces, nullptr, want, nullptr);
        pse.apply(forces, nullptr, velocities, nullptr);
        const std::vector<Real3> u = velocities.toHost(), w = want.toHost();
        double diff = 0, norm = 0;
        for (long i = 0; i < n; ++i) {
          const Real3 d = u[i] - w[i];
          diff += double(d.x) * d.x + double(d.y) * d.y + double(d.z) * d.z;
          norm += double(w[i].x) * w[i].x + double(w[i].y) * w[i].y + double(w[i].z) * w[i].z;
        }
        error = std::sqrt(diff / norm);
      }
      // The two halves of M·F, for calibrating the cost model's constants.
      timer.restart();
      for (int k = 0; k < reps; ++k) pse.applyRealSpace(forces, velocities);
      const double realPart = timer.seconds() / reps;
      timer.restart();
      for (int k = 0; k < reps; ++k) pse.applyWaveSpace(forces, velocities);
      const double wavePart = timer.seconds() / reps;
      // M·F at the splitting parameter chosen for M·F alone (last: its set-up may reorder the particles).
      PSEMobility::Parameters mfp = pp;
      mfp.realProductsPerWaveProduct = 1;
      PSEMobility alone(mfp);
      alone.setConfiguration(particles, state);
      for (int k = 0; k < 2; ++k) alone.apply(forces, nullptr, velocities, nullptr);
      timer.restart();
      for (int k = 0; k < reps; ++k) alone.apply(forces, nullptr, velocities, nullptr);
      const double mfAlone = timer.seconds() / reps;
      const PSEMobility::Chosen c = pse.chosen();
      std::printf("{\"what\":\"pse\",\"N\":%ld,\"phi\":%.3f,\"L\":%.4f,\"tolerance\":%.1e,\"reps\":%d,"
                  "\"error\":%.3e,\"time_mf_s\":%.6e,\"time_mf_alone_s\":%.6e,\"xi_mf_alone\":%.5f,\"grid_mf_alone\":[%d,%d,%d],\"time_real_s\":%.6e,\"time_wave_s\":%.6e,\"time_sample_s\":%.6e,\"time_mf_and_sample_s\":%.6e,\"time_step_s\":%.6e,"
                  "\"lanczos_iterations\":%.2f,\"lanczos_relative_change\":%.3e,"
                  "\"xi\":%.5f,\"r_c\":%.5f,\"k_cut\":%.5f,\"grid\":[%d,%d,%d],\"support\":[%d,%d,%d],"
                  "\"m\":%.4f,\"sigma\":%.5f,\"eta_SE\":%.4f,\"skin\":%.4f,\"cost_real\":%.4e,\"cost_wave\":%.4e,"
                  "\"forces\":\"SoftRepulsion\","
                  "\"backend\":\"%s\",\"real\":\"%s\",\"gpu\":\"%s\"}\n",
                  n, phi, double(L), tolerance, reps, error, mf, mfAlone, alone.chosen().xi, alone.chosen().grid.x,
                  alone.chosen().grid.y, alone.chosen().grid.z, realPart, wavePart, sample, mfAndSample, step, iterations / reps,
                  pse.report().lanczosRelativeChange, c.xi, c.rCut, c.kCut, c.grid.x, c.grid.y, c.grid.z,
                  c.support.x, c.support.y, c.support.z, c.m, c.sigma, c.etaSE, c.skin, c.costReal, c.costWave, backendName,
                  sizeof(real) == 4 ? "float" : "double", system.deviceName().c_str());
      std::fflush(stdout);
    } catch (const std::exception& e) {
      std::printf("{\"what\":\"pse\",\"N\":%ld,\"error\":\"%s\"}\n", n, e.what());
      std::fflush(stdout);
      break;
    }
  }
}
