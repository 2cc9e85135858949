// A polydisperse WCA suspension in a periodic box: Brownian dynamics without hydrodynamics.
// Writes the trajectory (extended XYZ, for OVITO/VMD) and the mean-square displacement against
// the free-diffusion line 6 D0 t of the mean radius.
//   brownian_spheres [--particles N] [--steps S] [--phi F] [--seed K]
#include <stokesian.h>

#include <cmath>
#include <cstdio>
#include <random>

using namespace stokesian;

int main(int argc, char** argv) {
  System system(argc, argv);
  system.requireOnlyOptions({"--particles", "--steps", "--phi"});
  const int n = system.option("--particles", 4000);
  const long steps = system.option("--steps", 2000L);
  const double phi = system.option("--phi", 0.2);

  // Radii uniform in [0.8, 1.2]: the box holds volume fraction phi.
  std::mt19937 gen(system.seed());
  std::uniform_real_distribution<real> radius(real(0.8), real(1.2));
  std::vector<real> radii(n);
  double sphereVolume = 0;
  for (real& a : radii) {
    a = radius(gen);
    sphereVolume += 4.0 / 3.0 * M_PI * a * a * a;
  }
  const Box box = Box::periodic(real(std::cbrt(sphereVolume / phi)));
  ParticleData particles(system, n);
  particles.setRadii(radii);
  particles.setPositions(cubicLattice(box, n, real(0.05), system.seed()));

  const real kT = 1, eta = 1, dt = real(2e-3);
  BrownianDynamics bd(particles, {box, dt, kT, eta});
  bd.add(PairForces<WCA>(particles, WCA{}));

  Trajectory trajectory("brownian_spheres.xyz", 200);
  ObservablesLog observables("brownian_spheres_thermo.dat", 100);
  std::FILE* msdFile = std::fopen("brownian_spheres_msd.dat", "w");
  std::fprintf(msdFile, "# time msd free_diffusion_6D0t (D0 = kT/(6 pi eta <a>))\n");
  const MeanSquareDisplacement displacements(particles, box);
  const double D0 = kT / (6 * M_PI * eta * 1.0);
  Progress progress(steps);
  for (long step = 0; step < steps; ++step) {
    bd.forwardTime();
    trajectory.write(particles, bd.state().box, bd.state().step, bd.state().time);
    observables.record(bd);
    if (bd.state().step % 100 == 0) {
      const double msd = displacements.measure(particles, bd.state().box)[0].total();
      std::fprintf(msdFile, "%.6g %.6g %.6g\n", bd.state().time, msd, 6 * D0 * bd.state().time);
    }
    progress(step);
  }
  std::fclose(msdFile);
  std::printf("brownian_spheres: %d particles, phi = %.3f, %ld steps; wrote brownian_spheres.xyz, "
              "brownian_spheres_msd.dat, brownian_spheres_thermo.dat\n", n, phi, steps);
}
