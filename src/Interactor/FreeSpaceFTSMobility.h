#pragma once
// FreeSpaceFTSMobility: the Stokesian-dynamics grand mobility 𝔐 at force-torque-stresslet level
// for N spheres of any radii in an unbounded fluid, on the host in double precision, O(N²):
//
//     [U - U∞; Ω - Ω∞; -E∞] = 𝔐 [F; T; S]          (SEASD Eq. (11) with F = -F^H)
//
// with the pair and self blocks of Interactor/GrandMobilityFTS.h (Faxén laws Eqs. (13)-(15) on
// the multipole field Eq. (17), Oseen tensor Eq. (18)); F, T, S are exerted by the spheres ON the
// fluid and S, E are 5-vectors in the orthonormal basis of utils/SymmetricTraceless.h. It is the
// reference for the lubrication and Spectral Ewald parts and a solver for small systems; 𝔐 is
// symmetric and positive definite for non-overlapping spheres (test_grand_mobility).
//
// dense() layout: row-major 11N x 11N, particle blocks of 11: rows 11i + [U(3), Ω(3), E(5)],
// columns 11j + [F(3), T(3), S(5)], so that (dense · [F_0 T_0 S_0 F_1 ...])_11i+p = apply(...).
//
//   FreeSpaceFTSMobility mobility(positions, radii, eta);       // throws InvalidArgument on bad input
//   const auto v = mobility.apply(F, T, S);                      // v.U, v.W, v.E
//
// Compressible solvent (SEASD Sec. 2.3; definitions, signs and the ordering rule in
// Interactor/GrandMobilityFTS.h): applyWithPressure adds the scalar pressure moments s (one per
// sphere, on the fluid) as a 4th input and the pressure row -E∞ (Eq. (28) solved for it) as a 4th
// output, P_i = 3 s_i/(16πηa_i³) - (3/4η) p'(x_i); the FTS rows gain the Q-field of the s_j. The
// 12N operator is NOT symmetric (pf_ij = 3 up_ji^T, ps_ij = 3 ep_ji^T); denseWithPressure() is
// row-major 12N x 12N, particle blocks of 12: rows [U(3), Ω(3), E(5), P], columns [F, T, S, s].
#include <array>
#include <vector>

#include "utils/Vector.h"

namespace stokesian {

class FreeSpaceFTSMobility {
 public:
  using Stresslet = std::array<double, 5>;  // also a rate of strain: the basis of utils/SymmetricTraceless.h
  static constexpr int blockSize = 11;      // U(3), Ω(3), E(5) per sphere (columns F(3), T(3), S(5))
  static constexpr int pressureBlockSize = 12;  // ... and the pressure row P (column s)

  struct Velocities {
    std::vector<Double3> U;    // U - U∞
    std::vector<Double3> W;    // Ω - Ω∞
    std::vector<Stresslet> E;  // -E∞ (the strain-rate row)
    std::vector<double> P;     // -E∞ (the pressure row; applyWithPressure only, else empty)
  };

  // positions: finite; radii: > 0 and finite, one per position; viscosity: > 0 and finite; no two
  // spheres may overlap or touch (|x_i - x_j| > a_i + a_j). InvalidArgument names the culprit.
  FreeSpaceFTSMobility(std::vector<Double3> positions, std::vector<double> radii, double viscosity);

  // 𝔐 [F; T; S]; each argument has one entry per sphere.
  Velocities apply(const std::vector<Double3>& forces, const std::vector<Double3>& torques,
                   const std::vector<Stresslet>& stresslets) const;

  // 𝔐 [F; T; S; s] with the pressure moments s (one per sphere); also fills P.
  Velocities applyWithPressure(const std::vector<Double3>& forces, const std::vector<Double3>& torques,
                               const std::vector<Stresslet>& stresslets, const std::vector<double>& pressureMoments) const;

  // 𝔐 as a row-major (11N)² matrix (layout above).
  std::vector<double> dense() const;
  // The compressible 𝔐 as a row-major (12N)² matrix (layout above).
  std::vector<double> denseWithPressure() const;

  int size() const { return int(positions_.size()); }

 private:
  std::vector<Double3> positions_;
  std::vector<double> radii_;
  double viscosity_;
};

}  // namespace stokesian
