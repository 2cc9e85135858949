// Benchmark: the doubly periodic FCM mobility (Interactor/dpstokes/DoublyPeriodicFCMMobility.h) in
// the microroller geometry of Hashemi et al. (J. Chem. Phys. 158, 154101 (2023), Sec. V A, Fig. 9,
// Table III): a base cell of 2048 blobs of R_h = 1 in L = 126.8 R_h (in-plane packing fraction
// N π R_h² / L² = 0.4) replicated r x r in the plane, above a bottom wall ("bottom_wall") or in a
// slit of height 6 R_h ("slit"), with the two kernels of Table III: forces only with the w = 4
// monopole kernel ("forces"), and forces and torques with w = 6 ("forces_torques", Table I). One
// JSON line per geometry, kernel and N (N = 2048 r², r from {2, 3, 5, 7, 10, 15, 22} within
// [--min-n, --max-n]):
//   {"what":"dpstokes","geometry":...,"kernel":...,"N":...,"time_mf_s":...,"time_sample_s":...,...}
//  * time_mf_s:     one M·[F, T] (spread, grid solve, interpolate);
//  * time_sample_s: one √M·W by Lanczos (lanczos_iterations of M·[F, T] each);
//  * time_step_s:   one BrownianHydrodynamics step (kT = 1, dt = 1e-3): forces (gravity, soft
//                   pair and wall repulsion, and a torque about y with torques), M·[F, T], √M·W,
//                   the RFD drift (one more M·W: DoublyPeriodicFCMMobility::applyWithNoiseAndDrift
//                   shares M(q) with M·F), the update;
//  * memory_bytes:  memory::bytesInUse() after the timed calls (on CUDA the GPU's used memory);
// each the mean over --reps calls after two warm-up calls, synchronised on the System stream.
// Heights: uniform in [1.2, 4] R_h above the wall (the roller layers sit at ~1.5 and ~3 R_h).
//   benchmark_dpstokes [--min-n 8000] [--max-n 1000000] [--lanczos-tolerance 1e-3] [--reps 5]
//                      [--geometry both|bottom_wall|slit] [--kernel both|forces|forces_torques]
//                      [--lanczos-scaling self_mobility|none]
// (--lanczos-scaling none: Lanczos on M itself instead of D^(-1/2) M D^(-1/2), to compare iterations.)
#include <stokesian.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "Interactor/dpstokes/DoublyPeriodicFCMMobility.h"

using namespace stokesian;

namespace {
constexpr int cellParticles = 2048;
constexpr double cellLength = 126.8, slitHeight = 6;

std::vector<Real3> gaussianVectors(long n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  std::vector<Real3> v(n);
  for (auto& x : v) x = {real(g(rng)), real(g(rng)), real(g(rng))};
  return v;
}
}  // namespace

int main(int argc, char** argv) {
  System system(argc, argv);
  system.requireOnlyOptions(
      {"--min-n", "--max-n", "--lanczos-tolerance", "--reps", "--geometry", "--kernel", "--lanczos-scaling"});
  const std::string geometries = system.option("--geometry", "both", {"both", "bottom_wall", "slit"});
  const std::string kernels = system.option("--kernel", "both", {"both", "forces", "forces_torques"});
  const long minN = system.option("--min-n", 8000L), maxN = system.option("--max-n", 1000000L);
  const double lanczosTolerance = system.option("--lanczos-tolerance", 1e-3);
  const int reps = system.option("--reps", 5);
  const std::string scaling = system.option("--lanczos-scaling", "self_mobility", {"self_mobility", "none"});
  for (const std::string geometry : {"bottom_wall", "slit"}) {
    if (geometries != "both" && geometries != geometry) continue;
    for (const bool torques : {false, true}) {
      const std::string kernel = torques ? "forces_torques" : "forces";
      if (kernels != "both" && kernels != kernel) continue;
      for (const int replicas : {2, 3, 5, 7, 10, 15, 22}) {
        const long n = long(cellParticles) * replicas * replicas;
        if (n < minN || n > maxN) continue;
        try {
          const real L = real(replicas * cellLength);
          const Box plane = Box::periodicXY(L, L);
          const Box box = geometry == "slit" ? plane.slit(0, real(slitHeight)) : plane.bottomWall(0);
          ParticleData particles(system, int(n));
          particles.setRadii(1);
          // r x r cells of 2048 sites (a square lattice of spacing 2.76 R_h, jittered by ±15%): no
          // two blobs closer than 2 R_h in the plane.
          particles.setPositions(
              squareLayer(box, int(n), real(1.2), real(4), real(0.15 * cellLength / 46), system.seed()));
          DoublyPeriodicFCMMobility::Parameters mp;
          mp.support = torques ? 6 : 4;  // Table III
          mp.torques = torques;
          mp.lanczosTolerance = lanczosTolerance;
          mp.scaleLanczosBySelfMobility = scaling == "self_mobility";
          BrownianHydrodynamics bd(particles, DoublyPeriodicFCMMobility(mp), {box, real(1e-3), real(1), real(1)});
          SoftRepulsion::Parameters sp;
          sp.strength = 8;  // 8 kT, b = 0.04 R_h: the rollers' steric repulsion (reading guide §6)
          sp.range = real(0.04);
          bd.add(PairForces<SoftRepulsion>(particles, SoftRepulsion(sp)));
          WallRepulsion::Parameters wp;
          wp.strength = 8;
          wp.range = real(0.04);
          bd.add(WallRepulsion(particles, wp));
          bd.add(ConstantForce(particles, Real3{0, 0, real(-7.4)}));  // buoyant weight, kT/(mg) = 0.134 R_h
          if (torques) bd.add(ConstantTorque(particles, Real3{0, real(10), 0}));
          for (int k = 0; k < 2; ++k) bd.forwardTime();
          Timer timer(system.stream());
          for (int k = 0; k < reps; ++k) bd.forwardTime();
          const double step = timer.seconds() / reps;

          auto& dp = dynamic_cast<DoublyPeriodicFCMMobility&>(bd.mobility());  // configured by the last step
          DeviceBuffer<Real3> forces(gaussianVectors(n, 1)), torque(gaussianVectors(n, 2)), velocities, spins;
          const DeviceBuffer<Real3>* t = torques ? &torque : nullptr;
          DeviceBuffer<Real3>* w = torques ? &spins : nullptr;
          for (int k = 0; k < 2; ++k) dp.apply(forces, t, velocities, w);
          timer.restart();
          for (int k = 0; k < reps; ++k) dp.apply(forces, t, velocities, w);
          const double mf = timer.seconds() / reps;
          double iterations = 0;
          timer.restart();
          for (int k = 0; k < reps; ++k) {
            dp.sampleSqrtMobility(7, std::uint64_t(100 + k), velocities, w);
            iterations += dp.report().lanczosIterations;
          }
          const double sample = timer.seconds() / reps;
          const DoublyPeriodicFCMMobility::Chosen& c = dp.chosen();
          std::printf("{\"what\":\"dpstokes\",\"geometry\":\"%s\",\"kernel\":\"%s\",\"N\":%ld,\"L\":%.2f,\"H\":%.4f,"
                      "\"lanczos_tolerance\":%.1e,\"lanczos_scaling\":\"%s\",\"reps\":%d,\"time_mf_s\":%.6e,\"time_sample_s\":%.6e,"
                      "\"time_step_s\":%.6e,\"lanczos_iterations\":%.2f,\"grid\":[%d,%d,%d],\"support\":%d,"
                      "\"beta_over_m\":%.4f,\"memory_bytes\":%.4e,\"backend\":\"%s\",\"real\":\"%s\",\"gpu\":\"%s\"}\n",
                      geometry.c_str(), kernel.c_str(), n, double(L), c.height, lanczosTolerance, scaling.c_str(), reps, mf, sample, step,
                      iterations / reps, c.grid.x, c.grid.y, c.grid.z, c.support, c.betaX / c.support,
                      double(memory::bytesInUse()), backendName, sizeof(real) == 4 ? "float" : "double",
                      system.deviceName().c_str());
          std::fflush(stdout);
        } catch (const std::exception& e) {
          std::printf("{\"what\":\"dpstokes\",\"geometry\":\"%s\",\"kernel\":\"%s\",\"N\":%ld,\"error\":\"%s\"}\n",
                      geometry.c_str(), kernel.c_str(), n, e.what());
          std::fflush(stdout);
          break;
        }
      }
    }
  }
}
