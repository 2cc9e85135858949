#include "Interactor/seasd/MeanFieldGrandMobility.h"

#include <utility>

#include "core/Box.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

namespace {
struct ElementwiseProduct {  // out = diagonal ∘ in
  const real* diagonal;
  const real* in;
  real* out;
  SK_HD void operator()(int k) const { out[k] = diagonal[k] * in[k]; }
};
}  // namespace

MeanFieldGrandMobility::MeanFieldGrandMobility(ParticleData& particles, std::vector<seasd::MeanFieldSpecies> species)
    : particles_(&particles), species_(std::move(species)) {
  require(!species_.empty(), "MeanFieldGrandMobility: no species given");
}

MeanFieldGrandMobility::MeanFieldGrandMobility(ParticleData& particles, std::vector<seasd::MeanFieldSpecies> species,
                                               double viscosity, double volumeFraction)
    : MeanFieldGrandMobility(particles, std::move(species)) {
  setConfiguration(particles, viscosity, volumeFraction);
}

void MeanFieldGrandMobility::setConfiguration(ParticleData& particles, double viscosity, double volumeFraction) {
  require(viscosity > 0, "MeanFieldGrandMobility: viscosity ", viscosity, " must be positive");
  particles_ = &particles;
  viscosity_ = viscosity;
  volumeFraction_ = volumeFraction;
  n_ = particles.size();
  assemble();
}

void MeanFieldGrandMobility::setConfiguration(ParticleData& particles, const Box& box, double viscosity) {
  require(box.isPeriodic(0) && box.isPeriodic(1) && box.isPeriodic(2),
          "MeanFieldGrandMobility: the volume fraction needs a box periodic in x, y and z");
  const Real3 l = box.lengths();
  double sphereVolume = 0;
  for (real a : particles.getRadii()) sphereVolume += 4 * pi * double(a) * a * a / 3;
  setConfiguration(particles, viscosity, sphereVolume / (double(l.x) * l.y * l.z));
}

void MeanFieldGrandMobility::assemble() {
  const std::vector<real> radii = particles_->radii().toHost();
  const GrandMobilitySegments segments{n_};
  std::vector<real> diagonal(segments.size());
  for (int i = 0; i < n_; ++i) {
    const seasd::MeanFieldSpecies& s = seasd::speciesOfRadius(species_, radii[i]);
    const seasd::MeanFieldSelfMobility m =
        seasd::meanFieldSelfMobility(s.diffusivities, radii[i], viscosity_, volumeFraction_);
    // A fit evaluated in range can still be <= 0 for a user-supplied fit: 𝔐 would not be SPD.
    require(m.translation > 0 && m.rotation > 0, "MeanFieldGrandMobility: the fits of radius ", s.radius,
            " give a non-positive self mobility at volume fraction ", volumeFraction_, " (translation ",
            m.translation, ", rotation ", m.rotation, ")");
    for (int c = 0; c < 3; ++c) {
      diagonal[segments.force() + 3 * i + c] = real(m.translation);
      diagonal[segments.torque() + 3 * i + c] = real(m.rotation);
    }
    for (int c = 0; c < 5; ++c) diagonal[segments.stresslet() + 5 * i + c] = real(m.strain);
  }
  diagonal_.copyFromHost(diagonal);
  assembledStorageVersion_ = particles_->storageVersion();
}

const DeviceBuffer<real>& MeanFieldGrandMobility::diagonal() {
  if (n_ > 0 && particles_->storageVersion() != assembledStorageVersion_) assemble();
  return diagonal_;
}

void MeanFieldGrandMobility::applySegments(const real* in, real* out) {
  require(n_ > 0, "MeanFieldGrandMobility::applySegments: not configured (call setConfiguration)");
  const real* d = diagonal().data();
  parallelFor(GrandMobilitySegments{n_}.size(), ElementwiseProduct{d, in, out}, particles_->system().stream());
}

void MeanFieldGrandMobility::pressureMoments(const real* /*in*/, real* out) {
  require(n_ > 0, "MeanFieldGrandMobility::pressureMoments: not configured (call setConfiguration)");
  memory::fillZero(out, std::size_t(n_) * sizeof(real), particles_->system().stream());
}

void MeanFieldGrandMobility::sourceFlows(const real* /*in*/, real* out) {
  require(n_ > 0, "MeanFieldGrandMobility::sourceFlows: not configured (call setConfiguration)");
  memory::fillZero(out, 11 * std::size_t(n_) * sizeof(real), particles_->system().stream());
}

}  // namespace stokesian
