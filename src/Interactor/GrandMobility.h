#pragma once
// GrandMobility: the one interface of the far-field grand mobility 𝔐 at force-torque-stresslet
// level that the Stokesian-dynamics solver (seasd/StokesianDynamicsSolver.h) iterates on, applied
// matrix-free (SEASD, Wang & Brady, J. Comput. Phys. 2016, Eq. (11) with F = -F^H):
//     [U - U∞; Ω - Ω∞; -E∞] = 𝔐 [F; T; S]
// in the conventions of Interactor/GrandMobilityFTS.h (F, T, S exerted ON the fluid, S and E as
// 5-vectors of utils/SymmetricTraceless.h). Implemented by SpectralEwaldFTS (periodic, sheared)
// and DenseGrandMobility (free space, small N).
//
// Vectors are device arrays of 11N reals in segment layout, particles in storage order:
//     [F (3N: Real3 per particle) | T (3N) | S (5N: 5 per particle)],  likewise [U | Ω | E],
// so that the force and torque segments are Real3 arrays without a copy.
#include "utils/Backend.h"

namespace stokesian {

class GrandMobility {
 public:
  virtual ~GrandMobility() = default;
  // Number of spheres N of the configuration last set.
  virtual int numberOfSpheres() const = 0;
  // out = 𝔐 in (11N reals each, segment layout above; in and out distinct), queued on the
  // stream of the particles the operator was configured with.
  virtual void applySegments(const real* in, real* out) = 0;
};

// Offsets of the segments in an 11N vector of N spheres.
struct GrandMobilitySegments {
  int n;
  int force() const { return 0; }
  int torque() const { return 3 * n; }
  int stresslet() const { return 6 * n; }
  int size() const { return 11 * n; }
};

}  // namespace stokesian
