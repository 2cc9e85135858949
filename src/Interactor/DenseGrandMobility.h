#pragma once
// DenseGrandMobility: the free-space FTS grand mobility of FreeSpaceFTSMobility (O(N²) pair blocks
// of Interactor/GrandMobilityFTS.h, assembled in double on the host) stored as a dense 11N x 11N
// matrix in the backend's memory and applied by a dense matrix-vector product: the GrandMobility
// of small unbounded systems (two- and three-sphere problems, references for the SD solver).
// Pressure moments (GrandMobility.h): the pressure rows of FreeSpaceFTSMobility::denseWithPressure
// (pf, ps of GrandMobilityFTS.h: the free-space Eq. (31) without Faxén terms, which vanish for the
// harmonic P = r/r³), scaled by -(16/3)πηa_i³ to give 4πa_i³p'(x_i), stored as an N x 11N matrix;
// its pressure-moment column (sourceFlows) as an 11N x N matrix. Memory 143 N² reals: meant for N up to a few hundred.
#include "Interactor/GrandMobility.h"
#include "utils/Buffer.h"

namespace stokesian {

class ParticleData;

class DenseGrandMobility : public GrandMobility {
 public:
  // Assembles 𝔐 for the current positions and radii of `particles` (an unbounded fluid of
  // viscosity > 0; spheres must not overlap: FreeSpaceFTSMobility's InvalidArgument otherwise).
  DenseGrandMobility(ParticleData& particles, double viscosity);
  // Re-assembles for the current positions and radii.
  void setConfiguration(ParticleData& particles, double viscosity);
  // The same; `box` must be unbounded (no periodic axis, no wall: InvalidArgument otherwise).
  void setConfiguration(ParticleData& particles, const Box& box, double viscosity) override;

  int numberOfSpheres() const override { return n_; }
  void applySegments(const real* in, real* out) override;
  std::string name() const override { return "DenseGrandMobility"; }
  bool hasPressure() const override { return true; }
  void pressureMoments(const real* in, real* out) override;
  void sourceFlows(const real* in, real* out) override;

 private:
  ParticleData* particles_;
  int n_ = 0;
  DeviceBuffer<real> matrix_;          // row-major (11N)², rows and columns in segment order
  DeviceBuffer<real> pressureMatrix_;  // row-major N x 11N: 4πa_i³p'(x_i) from the segment-order moments
  DeviceBuffer<real> sourceMatrix_;    // row-major 11N x N: the pressure-moment column (up, ep; Ω rows zero)
};

}  // namespace stokesian
