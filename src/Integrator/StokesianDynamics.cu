// SEASD / SEASD-nf time step (see StokesianDynamics.h for the scheme and its derivation).
#include "Integrator/StokesianDynamics.h"

#include <cmath>

#include "Interactor/seasd/MeanFieldGrandMobility.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

namespace {

// F^B = F^{B,nf} + F^{B,ff} (69), in place in the near-field buffers.
struct AddFarFieldNoise {
  Real3* force;
  Real3* torque;
  const Real3* farForce;
  const Real3* farTorque;
  SK_HD void operator()(int i) const {
    force[i] += farForce[i];
    torque[i] += farTorque[i];
  }
};

// The intermediate configuration X' = X⁰ + (Δt/2n) U⁰, wrapped into the box of X⁰.
struct MidpointPositions {
  const Real3* r0;
  const Int3* image0;
  const Real3* u0;
  real halfStep;  // Δt / 2n
  Box box;
  Real3* r;
  Int3* image;
  SK_HD void operator()(int i) const {
    Int3 n = image0[i];
    r[i] = box.wrapFrom(r0[i] + halfStep * u0[i], n, 0);
    image[i] = n;
  }
};

// The drift velocity D = n (U' − U⁰) (and its angular part), U^B = U⁰ + D in place in U⁰, and
// S^B = n (S' − S⁰) in place in S⁰ (5 per sphere, and the pressure moments when present).
struct MidpointCombination {
  Real3* u0;
  Real3* w0;
  const Real3* uMid;
  const Real3* wMid;
  real* s0;
  const real* sMid;
  real* p0;
  const real* pMid;
  real divisor;  // n
  Real3* drift;
  Real3* angularDrift;
  SK_HD void operator()(int i) const {
    drift[i] = divisor * (uMid[i] - u0[i]);
    angularDrift[i] = divisor * (wMid[i] - w0[i]);
    u0[i] += drift[i];
    w0[i] += angularDrift[i];
    for (int c = 0; c < 5; ++c) s0[5 * i + c] = divisor * (sMid[5 * i + c] - s0[5 * i + c]);
    if (p0) p0[i] = divisor * (pMid[i] - p0[i]);
  }
};

// X¹ = X⁰ + Δt [u∞(ȳ) + U^D + U^B], ȳ = y⁰ + ½ Δt (U^D + U^B)_y (the imposed flow at the mean
// height of the step), wrapped into the end-of-step box; orientations from Ω∞ + Ω^D + Ω^B
// (Ω∞ = −γ̇/2 e_z). The particle velocities U − U∞ are left in the particles' velocity arrays.
struct FinalStep {
  const Real3* r0;
  const Int3* image0;
  const Real3* uD;
  const Real3* wD;
  const Real3* uB;  // null at kT = 0
  const Real3* wB;
  real dt, shearRate;
  Box box;
  int strainShift;
  Real3* r;
  Int3* image;
  Quaternion* orientation;
  Real3* velocity;
  Real3* angularVelocity;
  SK_HD void operator()(int i) const {
    Real3 u = uD[i], w = wD[i];
    if (uB) {
      u += uB[i];
      w += wB[i];
    }
    velocity[i] = u;
    angularVelocity[i] = w;
    const Real3 ri = r0[i];
    const Real3 flow{shearRate * (ri.y + real(0.5) * dt * u.y), 0, 0};
    Int3 n = image0[i];
    r[i] = box.wrapFrom(ri + dt * (flow + u), n, strainShift);
    image[i] = n;
    orientation[i] = normalized(rotationQuaternion(dt * (Real3{0, 0, -shearRate / 2} + w)) * orientation[i]);
  }
};

}  // namespace

StokesianDynamics::StokesianDynamics(ParticleData& particles, std::shared_ptr<GrandMobility> farField,
                                     const Parameters& parameters)
    : Integrator(particles, initialStateOf(parameters)),
      parameters_(parameters),
      farField_(std::move(farField)),
      nearField_(particles, parameters.nearField),
      solver_(particles, parameters.solver),
      nearBrownian_(particles),
      farBrownian_(particles, parameters.brownianFarField) {
  require(farField_ != nullptr, "StokesianDynamics: null far field");
  require(parameters.midpointDivisor >= 1, "StokesianDynamics: midpointDivisor = ", parameters.midpointDivisor,
          " (must be >= 1)");
  require(parameters.excludedVolume >= 0, "StokesianDynamics: excludedVolume = ", parameters.excludedVolume,
          " (delta of Eq. (89), must be >= 0)");
  require(parameters.meanFieldVolumeFraction >= 0, "StokesianDynamics: meanFieldVolumeFraction = ",
          parameters.meanFieldVolumeFraction, " (must be >= 0; 0 takes that of the box)");
  if (parameters.brownian == BrownianModel::meanField)
    meanFieldFarField_ = std::make_unique<MeanFieldGrandMobility>(
        particles, parameters.meanField.empty() ? seasd::bidisperseTable1Species(particles.minRadius())
                                                : parameters.meanField);
  if (parameters.excludedVolume > 0) {
    cores_ = std::make_unique<HardCoreOverlaps>(particles, HardCoreOverlaps::Parameters{parameters.excludedVolume});
    cores_->resolve(state().box);
  }
  configure(state().box);  // validates the box and the configuration for the far field now
}

StokesianDynamics::~StokesianDynamics() = default;

StokesianDynamicsSolver::StrainRate StokesianDynamics::strainRate() const {
  return {0, 0, double(state().shearRate) / std::sqrt(2.0), 0, 0};
}

void StokesianDynamics::configure(const Box& box) {
  ParticleData& p = particles();
  const double eta = state().viscosity;
  farField_->setConfiguration(p, box, eta);
  if (meanFieldFarField_) {
    if (parameters_.meanFieldVolumeFraction > 0)
      meanFieldFarField_->setConfiguration(p, eta, parameters_.meanFieldVolumeFraction);
    else
      meanFieldFarField_->setConfiguration(p, box, eta);
  }
  nearField_.assemble(box, eta);
}

void StokesianDynamics::brownianSolves(const Box& box) {
  ParticleData& p = particles();
  const Stream& stream = p.system().stream();
  const SimulationState& s = state();
  const std::uint64_t seed = p.system().seed(), step = std::uint64_t(s.step);
  const double eta = s.viscosity;
  const double amplitude = std::sqrt(2 * double(s.temperature) / double(s.timeStep));
  GrandMobility& brownianFar = meanFieldFarField_ ? *meanFieldFarField_ : *farField_;
  const bool pressure = brownianFar.hasPressure();
  const int n = p.size();

  // F^B at X⁰ (69)–(73).
  brownianForce_.resize(n);
  brownianTorque_.resize(n);
  nearBrownian_.compute(nearField_, seed, step, amplitude, brownianForce_, brownianTorque_);
  report_.farFieldNoise =
      farBrownian_.compute(brownianFar, eta, seed, step, amplitude, farForce_, farTorque_, farStresslet_);
  parallelFor(n, AddFarFieldNoise{brownianForce_.data(), brownianTorque_.data(), farForce_.data(), farTorque_.data()},
              stream);

  // U⁰, S⁰ at X⁰; U', S' at X' with the same F^B.
  const StokesianDynamicsSolver::StrainRate none{};
  report_.brownianStart =
      solver_.solve(brownianFar, nearField_, eta, brownianForce_, brownianTorque_, none, 0, brownianVelocity_,
                    brownianAngular_, stresslets_.brownian, pressure ? &stresslets_.brownianPressure : nullptr);
  const int divisor = parameters_.midpointDivisor;
  drift_.resize(n);
  angularDrift_.resize(n);
  parallelFor(n,
              MidpointPositions{startPosition_.data(), startImage_.data(), brownianVelocity_.data(),
                                real(s.timeStep / (2 * divisor)), box, p.positions().data(), p.images().data()},
              stream);
  if (cores_) cores_->resolve(box);
  if (!meanFieldFarField_) farField_->setConfiguration(p, box, eta);  // the mean field depends on radii only
  nearField_.assemble(box, eta);
  report_.brownianMidpoint = solver_.solve(brownianFar, nearField_, eta, brownianForce_, brownianTorque_, none, 0,
                                           midVelocity_, midAngular_, midStresslet_,
                                           pressure ? &midPressure_ : nullptr);
  parallelFor(n,
              MidpointCombination{brownianVelocity_.data(), brownianAngular_.data(), midVelocity_.data(),
                                  midAngular_.data(), stresslets_.brownian.data(), midStresslet_.data(),
                                  pressure ? stresslets_.brownianPressure.data() : nullptr,
                                  pressure ? midPressure_.data() : nullptr, real(divisor), drift_.data(),
                                  angularDrift_.data()},
              stream);
  p.positions().copyFrom(startPosition_, stream);
  p.images().copyFrom(startImage_, stream);
}

void StokesianDynamics::forwardTime() {
  ParticleData& p = particles();
  const Stream& stream = p.system().stream();
  const SimulationState start = state();
  const Box& box = start.box;
  const bool brownian = start.temperature > 0;

  computeInteractions(ComputeForces | ComputeVirial);  // the virial: −r F^P of Eq. (66)
  configure(box);
  report_.deterministic = solver_.solve(*farField_, nearField_, start.viscosity, p.forces(), p.torques(), strainRate(), 0,
                                        velocity_, angularVelocity_, stresslets_.flow,
                                        farField_->hasPressure() ? &stresslets_.flowPressure : nullptr);
  startPosition_.copyFrom(p.positions(), stream);
  startImage_.copyFrom(p.images(), stream);
  if (brownian) {
    brownianSolves(box);
  } else {
    stresslets_.brownian.resize(5 * p.size());
    stresslets_.brownian.fillZero(stream);
    if (farField_->hasPressure()) {
      stresslets_.brownianPressure.resize(p.size());
      stresslets_.brownianPressure.fillZero(stream);
    }
  }
  int strainShift = 0;
  const Box end = boxAfterStep(strainShift);
  parallelFor(p.size(),
              FinalStep{startPosition_.data(), startImage_.data(), velocity_.data(), angularVelocity_.data(),
                        brownian ? brownianVelocity_.data() : nullptr, brownian ? brownianAngular_.data() : nullptr,
                        start.timeStep, start.shearRate, end, strainShift, p.positions().data(), p.images().data(),
                        p.orientations().data(), p.velocities().data(), p.angularVelocities().data()},
              stream);
  if (cores_) cores_->resolve(end);
  completeStep(end);
}

}  // namespace stokesian
