// Simple-cubic arrays of spheres (one sphere per periodic cell) through the whole SEASD mobility
// path (SpectralEwaldFTS far field, NearFieldResistance, StokesianDynamicsSolver) against the
// analytic dilute-array results (the check the guide §13 suggests, "SEASD matches Sierou & Brady
// for simple cubic arrays"):
//   * sedimentation, Hasimoto (J. Fluid Mech. 5, 317 (1959)): U/U₀ = 1 − 2.837297 a/L
//     + (4π/3)(a/L)³ − 1.5593 c² + O(c^{8/3}) for volume fraction c = (4π/3)(a/L)³ (U₀ = F/6πηa;
//     2.837297 = 1.7601 (4π/3)^{1/3}). With one sphere per cell the induced stresslet vanishes by
//     the lattice's inversion symmetry, so SD reduces to the periodic Rotne–Prager mobility, which
//     has the first three terms exactly and lacks the quadrupolar −1.5593 c² (checked: the
//     difference is that term);
//   * the array's sphere does not rotate when sedimenting and is force-free in a pure strain,
//     where its stresslet gives the Einstein viscosity 2.5 c at leading order.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "Interactor/lubrication/NearFieldResistance.h"
#include "Interactor/seasd/StokesianDynamicsSolver.h"
#include "Interactor/spectralewald/SpectralEwaldFTS.h"
#include "core/Box.h"
#include "core/ParticleData.h"
#include "core/System.h"

using namespace stokesian;

namespace {

constexpr bool doublePrecision = sizeof(real) == 8;


struct ArrayResult {
  double velocityRatio;  // U_z / U₀
  double spin;           // |Ω| a / U₀
  double stressletRatio; // S_xy / ((20/3)πηa³ E_xy) in the hydrodynamic sign, pure shear
};

ArrayResult simpleCubicArray(double c) {
  System system;
  ParticleData particles(system, 1);
  const double a = 1, eta = 0.9;
  particles.setRadii(real(a));
  particles.setPositions({{real(0.1), real(-0.2), real(0.3)}});
  const real L = real(std::cbrt(4 * pi * a * a * a / (3 * c)));
  const Box box = Box::periodic(L);
  SpectralEwaldFTS::Parameters fp;
  fp.tolerance = doublePrecision ? 1e-7 : 1e-5;
  SpectralEwaldFTS far(fp);
  far.setConfiguration(particles, box, eta);
  NearFieldResistance near(particles);
  near.assemble(box, eta);
  StokesianDynamicsSolver::Parameters sp;
  sp.tolerance = doublePrecision ? 1e-9 : 2e-5;
  StokesianDynamicsSolver solver(particles, sp);
  const double F = 1;
  DeviceBuffer<Real3> force(std::vector<Real3>{{0, 0, real(F)}}), torque(std::vector<Real3>{{0, 0, 0}}), U, W;
  DeviceBuffer<real> S;
  solver.solve(far, near, eta, force, torque, {}, 0, U, W, S);
  const double u0 = F / (6 * pi * eta * a);
  ArrayResult r;
  r.velocityRatio = U.toHost()[0].z / u0;
  r.spin = norm(W.toHost()[0]) * a / u0;
  // Pure shear E∞ = γ̇/2 (xy + yx): 5-vector γ̇/√2 on e3; S^H_xy = −S_lib,e3/√2.
  const double shear = 1;
  DeviceBuffer<Real3> none(std::vector<Real3>{{0, 0, 0}});
  solver.solve(far, near, eta, none, torque, {0, 0, shear / std::sqrt(2.0), 0, 0}, 0, U, W, S);
  r.stressletRatio = (-S.toHost()[2] / std::sqrt(2.0)) / (20.0 / 3 * pi * eta * a * a * a * shear / 2);
  return r;
}

}  // namespace

TEST(SimpleCubicArray, SedimentationFollowsHasimotosSeries) {
  for (double c : {1e-3, 2.5e-3, 5e-3}) {  // L > 8.8 a: the near-field list (s < 4 plus skin) fits half the box
    const ArrayResult r = simpleCubicArray(c);
    const double aOverL = std::cbrt(3 * c / (4 * pi));
    const double rotnePrager = 1 - 2.837297 * aOverL + c;
    const double quadrupole = -1.5593 * c * c;  // of the exact solution, not of SD
    const double precision = doublePrecision ? 2e-7 : 1.5e-5;
    EXPECT_NEAR(r.velocityRatio, rotnePrager, precision) << "c = " << c;
    if (c > 4e-3 && doublePrecision) EXPECT_NEAR(r.velocityRatio - rotnePrager - quadrupole, -quadrupole, 0.2 * -quadrupole);
    // Without the a/L image term the check would fail: the test resolves the lattice sum.
    EXPECT_GT(std::abs(1 + c - r.velocityRatio), 1000 * precision) << "c = " << c;
    EXPECT_LT(r.spin, doublePrecision ? 1e-8 : 1e-5) << "c = " << c;
  }
}

TEST(SimpleCubicArray, DiluteStressletGivesTheEinsteinViscosity) {
  const double c = 1e-3;
  const ArrayResult r = simpleCubicArray(c);
  // A sphere of a dilute array in a pure strain: S^H = (20/3)πηa³E∞ (1 + O(c)).
  EXPECT_NEAR(r.stressletRatio, 1, 5 * c);
  EXPECT_GT(r.stressletRatio, 0.99);
}
