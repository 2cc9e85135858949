#include "Integrator/BrownianHydrodynamics.h"

#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

namespace {
// r += dt (u∞ + U), U = M F + sqrt(2 kT / dt) M^{1/2} W + kT ∇·M from applyWithNoiseAndDrift, then
// wrap into `box` (the box at the end of the step); orientations likewise from Ω (which includes kT
// times the rotational Itô drift Σ_j ∂_{r_j}·M^{ΩF}_{ij}) when `rotation`.
void eulerMaruyamaHydrodynamicStep(ParticleData& particles, const SimulationState& start, const Box& box,
                                   int strainShift, bool rotation) {
  Real3* r = particles.positions().data();
  Int3* image = particles.images().data();
  const Real3* velocity = particles.velocities().data();
  const Real3* angularVelocity = particles.angularVelocities().data();
  Quaternion* orientation = particles.orientations().data();
  const real dt = start.timeStep, shearRate = start.shearRate;
  parallelFor(particles.size(), SK_LAMBDA(int i) {
    const Real3 ri = r[i];
    Real3 u = Real3{shearRate * ri.y, 0, 0} + velocity[i];
    Int3 n = image[i];
    r[i] = box.wrapFrom(ri + dt * u, n, strainShift);
    image[i] = n;
    if (rotation) {
      Real3 w = Real3{0, 0, -shearRate / 2} + angularVelocity[i];
      const Real3 phi = dt * w;
      orientation[i] = normalized(rotationQuaternion(phi) * orientation[i]);
    }
  }, particles.system().stream());
}
}  // namespace

BrownianHydrodynamics::BrownianHydrodynamics(ParticleData& particles, std::shared_ptr<Mobility> mobility,
                                             const Parameters& parameters)
    : Integrator(particles, initialStateOf(parameters)), mobility_(std::move(mobility)) {
  require(mobility_ != nullptr, "BrownianHydrodynamics: null mobility");
  mobility_->setConfiguration(particles, state());  // validates the box for the solver now
}

void BrownianHydrodynamics::forwardTime() {
  ParticleData& p = particles();
  const SimulationState& start = state();
  const bool rotation = mobility_->hasTorques();
  computeInteractions(ComputeForces);
  mobility_->setConfiguration(p, start);
  const real noiseAmplitude = start.temperature > 0 ? sqrt(2 * start.temperature / start.timeStep) : real(0);
  mobility_->applyWithNoiseAndDrift(p.forces(), rotation ? &p.torques() : nullptr, noiseAmplitude, start.temperature,
                                    p.system().seed(), std::uint64_t(start.step), p.velocities(),
                                    rotation ? &p.angularVelocities() : nullptr);
  int strainShift = 0;
  const Box end = boxAfterStep(strainShift);
  eulerMaruyamaHydrodynamicStep(p, start, end, strainShift, rotation);
  completeStep(end);
}

}  // namespace stokesian
