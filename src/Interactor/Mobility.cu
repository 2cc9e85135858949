#include "Interactor/Mobility.h"

#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Algorithms.h"
#include "utils/Error.h"

namespace stokesian {

void Mobility::applyWithNoise(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>* torques,
                              real noiseAmplitude, std::uint64_t seed, std::uint64_t step,
                              DeviceBuffer<Real3>& velocities, DeviceBuffer<Real3>* angularVelocities) {
  apply(forces, torques, velocities, angularVelocities);
  if (noiseAmplitude == 0) return;
  require(particles_ != nullptr, name(), "::applyWithNoise before setConfiguration");
  const Stream& stream = particles_->system().stream();
  const bool rotation = hasTorques() && angularVelocities != nullptr;
  sampleSqrtMobility(seed, step, noise_, rotation ? &angularNoise_ : nullptr);
  const int n = int(velocities.size());
  require(noise_.size() == velocities.size(), name(), ": sample of ", noise_.size(), " velocities for ", n);
  algorithms::addScaled(velocities.data(), noise_.data(), noiseAmplitude, n, stream);
  if (rotation) algorithms::addScaled(angularVelocities->data(), angularNoise_.data(), noiseAmplitude, n, stream);
}

void Mobility::applyWithNoiseAndDrift(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>* torques,
                                      real noiseAmplitude, real driftScale, std::uint64_t seed, std::uint64_t step,
                                      DeviceBuffer<Real3>& velocities, DeviceBuffer<Real3>* angularVelocities) {
  applyWithNoise(forces, torques, noiseAmplitude, seed, step, velocities, angularVelocities);
  if (driftScale == 0 || !hasDivergence()) return;
  const Stream& stream = particles_->system().stream();
  const bool rotation = hasTorques() && angularVelocities != nullptr;
  const int n = int(velocities.size());
  drift_.resize(n);
  drift_.fillZero(stream);
  if (rotation) {
    angularDrift_.resize(n);
    angularDrift_.fillZero(stream);
  }
  addDivergence(seed, step, drift_, rotation ? &angularDrift_ : nullptr);
  algorithms::addScaled(velocities.data(), drift_.data(), driftScale, n, stream);
  if (rotation) algorithms::addScaled(angularVelocities->data(), angularDrift_.data(), driftScale, n, stream);
}

}  // namespace stokesian
