// Microrollers: magnetic colloids sedimented above a bottom wall (or in a slit), driven by a
// constant torque about +y, roll along +x through their hydrodynamic coupling to the wall
// (Sprinkle et al., Soft Matter 16, 7982 (2020); Hashemi et al., J. Chem. Phys. 158, 154101 (2023),
// Sec. V C; parameters from shared/papers/notes/dp-stokes-reading-guide.md §6). Doubly periodic FCM
// hydrodynamics with rotations, gravity, soft pair and wall repulsion, Brownian motion with the
// thermal drift; in-plane packing fraction 0.4. Units: μm, s, pN.
//   microrollers [--particles 2048] [--geometry wall|slit] [--steps 1000] [--dt 0.002]
//                [--torque 1.42] [--integrator trapezoidal|euler] [--output-every 50] [--seed K]
// Writes microrollers.xyz (trajectory), microrollers_velocity.dat (time, mean rolling velocity
// <v_x> over the last interval, mean height, fraction of the slow layer h < 2a) and, at the end,
// microrollers_heights.dat (the height distribution over the second half of the run).
// The time step: the papers' 0.01 s relies on lubrication-corrected mobilities; with the bare FCM
// mobility the linear core of the repulsion (force 8 kT / 0.04 a = 0.8 pN) moves a sphere by up to
// F M dt ≈ 0.4 μm per 0.01 s step, so the default is 0.002 s. Integrator: the stochastic
// trapezoidal scheme of the papers' code (Integrator/StochasticTrapezoidal.h; default) or
// Euler–Maruyama (BrownianHydrodynamics), both with the thermal drift by random finite differences.
#include <stokesian.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "Interactor/dpstokes/DoublyPeriodicFCMMobility.h"

using namespace stokesian;

int main(int argc, char** argv) {
  System system(argc, argv);
  system.requireOnlyOptions({"--particles", "--geometry", "--steps", "--dt", "--torque", "--integrator", "--output-every"});
  const int n = system.option("--particles", 2048);
  const std::string geometry = system.option("--geometry", "wall", {"wall", "slit"});
  const long steps = system.option("--steps", 1000L);
  const real dt = real(system.option("--dt", 0.002));
  const long every = system.option("--output-every", 50L);
  const std::string scheme = system.option("--integrator", "trapezoidal", {"trapezoidal", "euler"});
  require(n > 0, "microrollers: --particles must be positive, got ", n);
  require(steps >= 0, "microrollers: --steps must be >= 0, got ", steps);
  require(every > 0, "microrollers: --output-every must be positive, got ", every);

  // The rollers of the reading guide §6 (μm, s, pN): radius, viscosity, kT, buoyant weight,
  // repulsion strength 8 kT and range 0.04 a. Default torque: that of a free sphere spinning at
  // 2π·9 Hz, 8πηa³Ω (the experiments' field frequency).
  const real a = real(1.0155), eta = real(0.957e-3), kT = real(0.0040749841), weight = real(0.0303);
  const real torque = real(system.option("--torque", 8 * M_PI * eta * a * a * a * 2 * M_PI * 9));
  require(std::isfinite(torque), "microrollers: --torque must be finite, got ", torque);
  const real L = real(std::sqrt(M_PI * a * a * n / 0.4));
  const Box plane = Box::periodicXY(L, L);
  const Box box = geometry == "slit" ? plane.slit(0, 6 * a) : plane.bottomWall(0);

  ParticleData particles(system, n);
  particles.setRadii(a);
  particles.setPositions(squareLayer(box, n, real(1.1) * a, real(2) * a, real(0.1) * a, system.seed()));

  DoublyPeriodicFCMMobility::Parameters hydro;
  hydro.torques = true;
  hydro.support = 6;  // Table I, w = 6 for forces and torques
  std::unique_ptr<Integrator> integrator;
  if (scheme == "trapezoidal")
    integrator = std::make_unique<StochasticTrapezoidal>(particles, DoublyPeriodicFCMMobility(hydro), DynamicsParameters{box, dt, kT, eta});
  else
    integrator = std::make_unique<BrownianHydrodynamics>(particles, DoublyPeriodicFCMMobility(hydro), DynamicsParameters{box, dt, kT, eta});
  Integrator& dynamics = *integrator;
  SoftRepulsion::Parameters pair;
  pair.strength = 8 * kT;
  pair.range = real(0.04) * a;
  dynamics.add(PairForces<SoftRepulsion>(particles, SoftRepulsion(pair)));
  dynamics.add(WallRepulsion(particles, {8 * kT, real(0.04) * a}));
  dynamics.add(ConstantForce(particles, Real3{0, 0, -weight}));
  dynamics.add(ConstantTorque(particles, Real3{0, torque, 0}));

  Trajectory trajectory("microrollers.xyz", every);
  std::FILE* velocityFile = std::fopen("microrollers_velocity.dat", "w");
  std::fprintf(velocityFile, "# time_s mean_vx_um_per_s mean_height_um slow_fraction(h<2a)\n");
  const double binWidth = 0.05 * a, top = geometry == "slit" ? 6 * a : 8 * a;
  std::vector<double> histogram(std::size_t(std::ceil(top / binWidth)), 0);
  long samples = 0;
  std::vector<Real3> last = particles.getUnwrappedPositions(box);
  Progress progress(steps);
  for (long step = 0; step < steps; ++step) {
    dynamics.forwardTime();
    trajectory.write(particles, dynamics.state().box, dynamics.state().step, dynamics.state().time);
    if (dynamics.state().step % every == 0) {
      const std::vector<Real3> now = particles.getUnwrappedPositions(box);
      double vx = 0, height = 0, slow = 0;
      for (int i = 0; i < n; ++i) {
        vx += (now[i].x - last[i].x) / (every * dt);
        height += now[i].z;
        slow += now[i].z < 2 * a;
        if (2 * step >= steps) {
          const std::size_t bin = std::size_t(now[i].z / binWidth);
          if (bin < histogram.size()) histogram[bin] += 1;
          ++samples;
        }
      }
      std::fprintf(velocityFile, "%.6g %.6g %.6g %.6g\n", double(dynamics.state().time), vx / n, height / n, slow / n);
      std::fflush(velocityFile);
      last = now;
    }
    progress(step);
  }
  std::fclose(velocityFile);
  std::FILE* heightFile = std::fopen("microrollers_heights.dat", "w");
  std::fprintf(heightFile, "# height_um probability_density_per_um (second half of the run)\n");
  for (std::size_t b = 0; b < histogram.size(); ++b)
    std::fprintf(heightFile, "%.6g %.6g\n", (b + 0.5) * binWidth, samples ? histogram[b] / (samples * binWidth) : 0.0);
  std::fclose(heightFile);
  std::printf("microrollers: %d particles (%s, L = %.1f um), %ld %s steps of %.3g s, torque %.3g pN um; wrote "
              "microrollers.xyz, microrollers_velocity.dat, microrollers_heights.dat\n",
              n, geometry.c_str(), double(L), steps, scheme.c_str(), double(dt), double(torque));
}
