#include "Integrator/BrownianDynamics.h"

#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Error.h"
#include "utils/Launch.h"
#include "utils/Philox.h"

namespace stokesian {

namespace {
// One Euler–Maruyama step of every particle; `box` is the box at the end of the step (after the
// strain advanced) and strainShift the lattice change its strain wrap made (Box::setStrain).
void eulerMaruyamaStep(ParticleData& particles, const SimulationState& start, const Box& box, int strainShift,
                       std::uint64_t seed, bool rotation) {
  Real3* r = particles.positions().data();
  Int3* image = particles.images().data();
  Real3* velocity = particles.velocities().data();
  Real3* angularVelocity = particles.angularVelocities().data();
  Quaternion* orientation = particles.orientations().data();
  const Real3* force = particles.forces().data();
  const Real3* torque = particles.torques().data();
  const real* radius = particles.radii().data();
  const int* id = particles.ids().data();
  const real dt = start.timeStep, kT = start.temperature, eta = start.viscosity, shearRate = start.shearRate;
  const std::uint64_t step = std::uint64_t(start.step);
  parallelFor(particles.size(), SK_LAMBDA(int i) {
    const real a = radius[i];
    Philox noise(seed, step, std::uint32_t(id[i]), RandomPurpose::BrownianTranslation);
    const real mobility = 1 / (6 * real(pi) * eta * a);
    const Real3 ri = r[i];
    const Real3 u = Real3{shearRate * ri.y, 0, 0} + mobility * force[i];
    const Real4 xi = noise.normal4();
    const real amplitude = sqrt(2 * kT * mobility * dt);
    Int3 n = image[i];
    r[i] = box.wrapFrom(ri + dt * u + amplitude * Real3{xi.x, xi.y, xi.z}, n, strainShift);
    image[i] = n;
    velocity[i] = u;
    if (rotation) {
      const real rotationalMobility = 1 / (8 * real(pi) * eta * a * a * a);
      const Real3 omega = Real3{0, 0, -shearRate / 2} + rotationalMobility * torque[i];
      const Real4 zeta = Philox(seed, step, std::uint32_t(id[i]), RandomPurpose::BrownianRotation).normal4();
      const real rotationalAmplitude = sqrt(2 * kT * rotationalMobility * dt);
      const Real3 phi = dt * omega + rotationalAmplitude * Real3{zeta.x, zeta.y, zeta.z};
      orientation[i] = normalized(rotationQuaternion(phi) * orientation[i]);
      angularVelocity[i] = omega;
    }
  }, particles.system().stream());
}
}  // namespace

BrownianDynamics::BrownianDynamics(ParticleData& particles, const Parameters& parameters)
    : Integrator(particles, initialStateOf(parameters)), parameters_(parameters) {
  require(parameters.sortEvery >= 0, "BrownianDynamics: sortEvery must be >= 0, got ", parameters.sortEvery);
}

void BrownianDynamics::forwardTime() {
  const SimulationState& start = state();
  if (parameters_.sortEvery > 0 && start.step % parameters_.sortEvery == 0)
    particles().sortByCell(start.box, 2 * particles().maxRadius());
  computeInteractions(ComputeForces);
  int strainShift = 0;
  const Box end = boxAfterStep(strainShift);
  eulerMaruyamaStep(particles(), start, end, strainShift, particles().system().seed(), parameters_.rotation);
  completeStep(end);
}

}  // namespace stokesian
