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
//
// Optional pressure capability (SEASD Sec. 2.3; definitions and signs in GrandMobilityFTS.h):
// pressureMoments gives the far-field INTERACTION pressure moment of Eq. (28),
//     out_i = 4π a_i³ p'(x_i),   p'(x) = (1/4π) Σ'_j [P·F_j - ∇P:S_j](x - x_j)   (Eq. (31), P = r/r³)
// (N reals, the same "on the fluid" sense as F, S: an isolated sphere in an expansion E_c would
// add -(16/3)πηa_i³E_c, which is not part of it), from the far-field moments [F | T | S] of all
// spheres (periodic: and their images, the k = 0 mode of the potential dropped as for the
// velocities, SEASD Eqs. (19), (34); T makes no pressure). It is a row applied AFTER F, T, S are
// known, never part of what 𝔐 is inverted on (the ordering rule, GrandMobilityFTS.h). In terms of
// the 12th ("pressure") row of GrandMobilityFTS.h with zero pressure-moment input,
// P_i = -(3/4η) p'(x_i), so out_i = -(16/3)πηa_i³ P_i.
#include <string>

#include "utils/Backend.h"
#include "utils/Error.h"

namespace stokesian {

class Box;
class ParticleData;

class GrandMobility {
 public:
  virtual ~GrandMobility() = default;
  // (Re)configures 𝔐 for the particles' current positions and radii in `box` (viscosity > 0);
  // what the integrator calls for every configuration a step visits. Each implementation states
  // which boxes it accepts (InvalidArgument otherwise).
  virtual void setConfiguration(ParticleData& particles, const Box& box, double viscosity) = 0;
  // Number of spheres N of the configuration last set.
  virtual int numberOfSpheres() const = 0;
  // out = 𝔐 in (11N reals each, segment layout above; in and out distinct), queued on the
  // stream of the particles the operator was configured with.
  virtual void applySegments(const real* in, real* out) = 0;
  // 𝔐's entries (11N, segment layout) when 𝔐 is diagonal (MeanFieldGrandMobility), else null: lets
  // callers replace Krylov methods on 𝔐 by elementwise operations.
  virtual const real* diagonalEntries() { return nullptr; }
  // For messages ("SpectralEwaldFTS", ...).
  virtual std::string name() const { return "GrandMobility (unnamed)"; }
  // Whether pressureMoments is available (SpectralEwaldFTS: only with Parameters::pressure).
  virtual bool hasPressure() const { return false; }
  // out = the interaction pressure moments (N reals, see the top) of in = [F | T | S] (11N reals,
  // segment layout; in and out distinct), queued like applySegments.
  virtual void pressureMoments(const real* in, real* out) {
    (void)in, (void)out;
    require(false, name(), " has no pressure moments (GrandMobility::hasPressure() is false)");
  }
  // out = the rows [U | Ω | E] (11N reals, segment layout, the same sense as applySegments' output;
  // Ω = 0) that point sources of pressure-moment strengths s = in (N reals, on the fluid) drive at
  // the OTHER spheres: 𝔐's pressure-moment column (up, ep of GrandMobilityFTS.h; Eq. (27), v'_c =
  // v' + Σ'_j Q(r - r_j) s_j in the Faxén laws (13), (15)). The SD solver feeds it the isolated
  // pressure moments -(16/3)πηa³E_c of an imposed expansion E_c, the only sources the ordering rule
  // lets into the incompressible problem. Needs hasPressure(); queued like applySegments.
  virtual void sourceFlows(const real* in, real* out) {
    (void)in, (void)out;
    require(false, name(), " has no pressure moments (GrandMobility::hasPressure() is false)");
  }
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
