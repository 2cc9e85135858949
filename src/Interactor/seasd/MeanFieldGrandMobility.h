#pragma once
// MeanFieldGrandMobility: the diagonal far-field grand mobility of SEASD-nf (Wang & Brady,
// J. Comput. Phys. 2016, Sec. 4.4, after Banchio & Brady 2003), the 𝔐 that replaces the full one in
// the Brownian quantities (the far-field Brownian force of FarFieldBrownianForce, the drift, the
// Brownian stresslet) while flow quantities keep the full hydrodynamic interactions. Per sphere i of
// radius a_i (conventions of GrandMobility.h, segment layout [F | T | S]):
//     U–F block   (d^{t,ff}_s/d₀^t)(φ) / (6πηa_i) · I₃
//     Ω–T block   (d^{r,ff}_s/d₀^r)(φ) / (8πηa_i³) · I₃
//     E–S block   3/(20πηa_i³) · I₅          (the isolated sphere: selfBlocksFTS of GrandMobilityFTS.h)
// with the far-field self-diffusivity fits d/d₀ = 1 + c₁φ + c₂φ² + c₃φ³ of the sphere's species at
// the volume fraction φ (seasd/MeanFieldDiffusivities.h: meanFieldSelfMobility; Table 1 for λ = 2,
// y₂ = 0.5 via bidisperseTable1Species). A sphere's species is the one of its radius
// (speciesOfRadius: relative match 1e-5; InvalidArgument naming the radius if none or several).
//
// φ is given, or taken from a periodic box as Σ_i (4π/3) a_i³ / V. The diagonal (11N reals,
// segment layout, storage order) is assembled on the host by setConfiguration and follows the
// storage order by itself (re-assembled when ParticleData::storageVersion changes); after a change
// of radii, viscosity or φ call setConfiguration again. applySegments is an elementwise product;
// diagonal() lets FarFieldBrownianForce take 𝔐^(-1/2) elementwise instead of by Lanczos.
#include <cstdint>
#include <string>
#include <vector>

#include "Interactor/GrandMobility.h"
#include "Interactor/seasd/MeanFieldDiffusivities.h"
#include "utils/Buffer.h"

namespace stokesian {

class Box;
class ParticleData;

class MeanFieldGrandMobility : public GrandMobility {
 public:
  // Not yet configured (numberOfSpheres() 0, applySegments refused) until setConfiguration.
  MeanFieldGrandMobility(ParticleData& particles, std::vector<seasd::MeanFieldSpecies> species);
  MeanFieldGrandMobility(ParticleData& particles, std::vector<seasd::MeanFieldSpecies> species, double viscosity,
                         double volumeFraction);
  // Assembles for the current radii: viscosity > 0; volumeFraction within every species' fit range;
  // every radius matching exactly one species; the self mobilities positive (InvalidArgument
  // naming the value otherwise).
  void setConfiguration(ParticleData& particles, double viscosity, double volumeFraction);
  // The same with φ of the spheres in `box`, which must be periodic in x, y and z (sheared or not).
  void setConfiguration(ParticleData& particles, const Box& box, double viscosity) override;

  int numberOfSpheres() const override { return n_; }
  void applySegments(const real* in, real* out) override;  // out = diagonal ∘ in
  std::string name() const override { return "MeanFieldGrandMobility"; }
  // A diagonal 𝔐 couples no two spheres: the interaction pressure moments and the source flows are
  // zero (the pressure moments of SEASD-nf's Brownian solves are the near-field ones alone).
  bool hasPressure() const override { return true; }
  void pressureMoments(const real* in, real* out) override;
  void sourceFlows(const real* in, real* out) override;

  // The diagonal of 𝔐, 11N reals in segment layout and the current storage order.
  const DeviceBuffer<real>& diagonal();
  const real* diagonalEntries() override { return diagonal().data(); }
  double viscosity() const { return viscosity_; }
  double volumeFraction() const { return volumeFraction_; }
  const std::vector<seasd::MeanFieldSpecies>& species() const { return species_; }

 private:
  void assemble();

  ParticleData* particles_;
  std::vector<seasd::MeanFieldSpecies> species_;
  double viscosity_ = 0, volumeFraction_ = 0;
  int n_ = 0;
  std::uint64_t assembledStorageVersion_ = 0;
  DeviceBuffer<real> diagonal_;
};

}  // namespace stokesian
