#include "Integrator/BrownianHydrodynamics.h"

#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

namespace {
// r += dt (u∞ + U + kT drift), U = M F + sqrt(2 kT / dt) M^{1/2} W from applyWithNoise, then wrap
// into `box` (the box at the end of the step); orientations likewise from Ω (+ kT angularDrift,
// the rotational Itô drift Σ_j ∂_{r_j}·M^{ΩF}_{ij}, where given) when `rotation`.
void eulerMaruyamaHydrodynamicStep(ParticleData& particles, const SimulationState& start, const Box& box,
                                   int strainShift, const Real3* drift, const Real3* angularDrift, bool rotation) {
  Real3* r = particles.positions().data();
  Int3* image = particles.images().data();
  const Real3* velocity = particles.velocities().data();
  const Real3* angularVelocity = particles.angularVelocities().data();
  Quaternion* orientation = particles.orientations().data();
  const real dt = start.timeStep, kT = start.temperature, shearRate = start.shearRate;
  parallelFor(particles.size(), SK_LAMBDA(int i) {
    const Real3 ri = r[i];
    Real3 u = Real3{shearRate * ri.y, 0, 0} + velocity[i];
    if (drift) u += kT * drift[i];
    Int3 n = image[i];
    r[i] = box.wrapFrom(ri + dt * u, n, strainShift);
    image[i] = n;
    if (rotation) {
      Real3 w = Real3{0, 0, -shearRate / 2} + angularVelocity[i];
      if (angularDrift) w += kT * angularDrift[i];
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
  if (mobility_->hasDivergence()) {
    drift_.resize(particles.size());
    if (mobility_->hasTorques()) angularDrift_.resize(particles.size());
  }
}

void BrownianHydrodynamics::forwardTime() {
  ParticleData& p = particles();
  const SimulationState& start = state();
  const bool rotation = mobility_->hasTorques();
  computeInteractions(ComputeForces);
  mobility_->setConfiguration(p, start);
  const real noiseAmplitude = start.temperature > 0 ? sqrt(2 * start.temperature / start.timeStep) : real(0);
  mobility_->applyWithNoise(p.forces(), rotation ? &p.torques() : nullptr, noiseAmplitude, p.system().seed(),
                            std::uint64_t(start.step), p.velocities(), rotation ? &p.angularVelocities() : nullptr);
  if (mobility_->hasDivergence()) {
    drift_.fillZero(p.system().stream());
    if (rotation) angularDrift_.fillZero(p.system().stream());
    mobility_->addDivergence(p.system().seed(), std::uint64_t(start.step), drift_, rotation ? &angularDrift_ : nullptr);
  }
  int strainShift = 0;
  const Box end = boxAfterStep(strainShift);
  const bool divergence = mobility_->hasDivergence();
  eulerMaruyamaHydrodynamicStep(p, start, end, strainShift, divergence ? drift_.data() : nullptr,
                                divergence && rotation ? angularDrift_.data() : nullptr, rotation);
  completeStep(end);
}

}  // namespace stokesian
