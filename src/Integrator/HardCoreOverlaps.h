#pragma once
// HardCoreOverlaps: the excluded-volume hard cores of SEASD (Wang & Brady 2016, Eq. (89): δ = 1 −
// a_i/b_i, b_i the excluded-volume radius, δ = 5e-4 in Sec. 6.3) enforced by the potential-free
// overlap correction of Heyes & Melrose (J. Non-Newtonian Fluid Mech. 46, 1 (1993); the algorithm
// Foss & Brady used for Brownian SD, [72]): after a move, every pair whose cores overlap,
// r < b_i + b_j, is pushed apart along its line of centres, each sphere by half the overlap (plus
// a relative 1e-6 and a few units in the last place of the coordinates, so that pushed pairs end
// strictly apart at any position in float), in Jacobi sweeps until no pair
// overlaps. The paper leaves the enforcement open (guide §13.3, [gap]); a steep repulsion would need
// a time step resolving its stiffness, the correction does not. Its contribution to the stress is
// not computed (the paper finds the interparticle stress negligible).
//
// Per sweep: one pass over a Verlet list of cutoff b_i + b_j (skin 0.1 a_max, rebuilt when the
// particles moved), one position update, one reduction (a scalar to the host).
#include "core/NeighbourList.h"
#include "utils/Buffer.h"

namespace stokesian {

class Box;
class ParticleData;

class HardCoreOverlaps {
 public:
  struct Parameters {
    double excludedVolume = 5e-4;  // δ of Eq. (89), in [0, 0.5): b = a / (1 − δ)
    int maxSweeps = 200;           // InvalidArgument if overlaps remain after these
  };
  HardCoreOverlaps(ParticleData& particles, const Parameters& parameters);

  // Removes all core overlaps of the particles' current positions in `box` (positions stay
  // wrapped, images counted). Returns the number of sweeps that moved particles (0: none overlapped).
  int resolve(const Box& box);
  double coreFactor() const { return coreFactor_; }  // b / a = 1 / (1 − δ)

 private:
  ParticleData* particles_;
  Parameters parameters_;
  double coreFactor_;
  NeighbourList list_;
  DeviceBuffer<Real3> push_;
};

}  // namespace stokesian
