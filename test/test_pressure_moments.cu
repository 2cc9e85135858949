// Two-sphere pressure-moment scalars (Interactor/lubrication/PressureMomentFunctions), host-side
// double precision. The papers that tabulate these functions (Jeffrey, Morris & Brady, Phys.
// Fluids A 5, 2317 (1993); Khair, Swaroop & Brady, Phys. Fluids 18, 043102 (2006)) were not
// available, so there are NO published values here. The references are independent of the series:
//  * a numerical axisymmetric multipole solution (test/reference/AxisymmetricSpheres.h: Lamb's
//    singular solutions about each sphere, boundary data projected on Legendre modes by Gauss
//    quadrature, dense linear solve), itself checked against JO84's X^A_11 / X^A_12 from ResistanceFunctions;
//  * the definition: the trace moment -oint x.sigma.n dS integrated over the sphere surface with
//    the full two-sphere stress (finite-difference velocity gradient), which checks the exact
//    identity S_a = -(16/3) pi mu a^3 E + 4 pi a^3 p_b(x_a) behind the series (SEASD Eq. 28);
//  * the Faxen far field (SEASD Eq. 28 with Eq. 31) and the isolated-sphere value -(16/3) pi mu a^3 E;
//  * reciprocity: force in the expansion problem <-> pressure moment of the translation problem;
//  * lambda <-> 1/lambda relations for sphere 2 (S_2 from the solver against the series at 1/lambda);
//  * the lubrication g1 against the large-m limit of the series coefficients.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <vector>

#include "Interactor/lubrication/PressureMomentFunctions.h"
#include "Interactor/lubrication/ResistanceFunctions.h"
#include "reference/AxisymmetricSpheres.h"

using namespace stokesian::lubrication;

namespace {

constexpr double pi = 3.14159265358979323846;
constexpr double mu = 1.0;

using stokesian::reference::AxisymmetricSpheres;

enum class Data { Translation, Strain, Expansion };

// Solve with unit data on sphere `on` (U = +z; d.E.d = 1 with E = diag(-1/2, -1/2, 1); div v = 1).
AxisymmetricSpheres solveProblem(double lambda, double s, int N, Data data, int on) {
  const double a1 = 1, a2 = lambda, r = s * (a1 + a2) / 2;
  AxisymmetricSpheres sol({a1, a2}, {0, r}, N);
  std::function<void(int, double, double, double&, double&)> target;
  if (data == Data::Translation) {
    target = [on](int k, double, double, double& vr, double& vz) { vr = 0; vz = (k == on) ? 1.0 : 0.0; };
  } else if (data == Data::Strain) {
    target = [on](int k, double rho, double z, double& vr, double& vz) {
      vr = (k == on) ? rho / 2 : 0.0; vz = (k == on) ? -z : 0.0;
    };
  } else {
    const double E = 1, q = -(E / 3) * std::pow(sol.a[on], 3);
    sol.source[on] = q;
    const double zon = sol.zc[on];
    target = [on, q, zon, &sol](int k, double rho, double z, double& vr, double& vz) {
      vr = vz = 0;
      if (k == on) return;
      const double zl = z + sol.zc[k] - zon, r3 = std::pow(std::hypot(rho, zl), 3);
      vr = -q * rho / r3; vz = -q * zl / r3;
    };
  }
  sol.solve(target);
  return sol;
}

// The scalar of sphere 1 that a problem gives, in the header's normalisation.
double scalarFromSolver(const AxisymmetricSpheres& sol, Data data, int on, int sphere) {
  const double S = sol.pressureMomentViaIdentity(sphere, (data == Data::Expansion && on == sphere) ? 1.0 : 0.0);
  const double L = sol.a[sphere] + sol.a[on];
  switch (data) {
    case Data::Translation: return S / (pi * mu * L * L);
    case Data::Strain: return S / (5.0 / 3 * pi * mu * L * L * L);
    default: return S / (-2.0 / 3 * pi * mu * L * L * L);
  }
}

PressureScalar scalarFor(Data data, bool cross) {
  switch (data) {
    case Data::Translation: return cross ? PressureScalar::XP12 : PressureScalar::XP11;
    case Data::Strain: return cross ? PressureScalar::XQ12 : PressureScalar::XQ11;
    default: return cross ? PressureScalar::XT12 : PressureScalar::XT11;
  }
}

}  // namespace

TEST(PressureMoments, IndependentSolverReproducesJeffreyOnishiForces) {
  for (double lam : {1.0, 2.0, 0.5}) {
    TwoSphereResistance R(lam, 120);
    for (double s : {2.5, 3.0, 4.0}) {
      const AxisymmetricSpheres sol = solveProblem(lam, s, 40, Data::Translation, 0);
      const double a1 = 1, a2 = lam;
      // JO84: force on the fluid F_1 = 6 pi mu a1 X^A_11 U1, F_2 = 3 pi mu (a1+a2) X^A_21 U1.
      EXPECT_NEAR(-sol.force(0) / (6 * pi * mu * a1), R.value(Scalar::XA11, s), 1e-7) << lam << " " << s;
      const double XA21 = TwoSphereResistance(1 / lam, 120).value(Scalar::XA12, s);  // F_21(l) = F_12(1/l)
      EXPECT_NEAR(-sol.force(1) / (3 * pi * mu * (a1 + a2)), XA21, 1e-7) << lam << " " << s;
    }
  }
}

TEST(PressureMoments, ExactIdentityMatchesSurfaceIntegralOfTraction) {
  // S = -oint x.sigma.n dS over the sphere, with the full two-sphere field, against (*) of the header.
  for (Data data : {Data::Translation, Data::Strain, Data::Expansion}) {
    const AxisymmetricSpheres sol = solveProblem(2.0, 2.6, 30, data, 0);
    for (int k = 0; k < 2; ++k) {
      const double own = (data == Data::Expansion && k == 0) ? 1.0 : 0.0;
      const double viaIdentity = sol.pressureMomentViaIdentity(k, own), direct = sol.pressureMomentDirect(k);
      EXPECT_NEAR(direct, viaIdentity, 1e-7 * std::fmax(1.0, std::fabs(viaIdentity))) << int(data) << " sphere " << k;
    }
  }
  // Isolated sphere in a uniform expansion: S = -(16/3) pi mu a^3 E (SEASD, below Eq. 25).
  const AxisymmetricSpheres far = solveProblem(1.0, 400.0, 6, Data::Expansion, 0);
  EXPECT_NEAR(far.pressureMomentDirect(0), -16.0 / 3 * pi * mu, 1e-6);
}

struct SolverCase { double lambda, s; int N; double tol; };

void compareWithSolver(const SolverCase& c, int order) {
  TwoSpherePressureMoments R(c.lambda, order), Rinv(1 / c.lambda, order);
  for (Data data : {Data::Translation, Data::Strain, Data::Expansion}) {
    // data on sphere 1: S_1 gives X_11(lambda); S_2 gives X_21(lambda) = -+X_12(1/lambda).
    const AxisymmetricSpheres on1 = solveProblem(c.lambda, c.s, c.N, data, 0);
    const double sign21 = data == Data::Translation ? -1.0 : 1.0;
    const PressureScalar f11 = scalarFor(data, false), f12 = scalarFor(data, true);
    const double v11 = R.value(f11, c.s), v21 = sign21 * Rinv.value(f12, c.s);
    EXPECT_NEAR(scalarFromSolver(on1, data, 0, 0), v11, c.tol * std::fmax(1.0, std::fabs(v11)))
        << pressureScalarName(f11) << " lambda " << c.lambda << " s " << c.s;
    EXPECT_NEAR(scalarFromSolver(on1, data, 0, 1), v21, c.tol * std::fmax(1.0, std::fabs(v21)))
        << pressureScalarName(f12) << "(1/lambda) lambda " << c.lambda << " s " << c.s;
    // data on sphere 2: S_1 gives X_12(lambda).
    const AxisymmetricSpheres on2 = solveProblem(c.lambda, c.s, c.N, data, 1);
    const double v12 = R.value(f12, c.s);
    EXPECT_NEAR(scalarFromSolver(on2, data, 1, 0), v12, c.tol * std::fmax(1.0, std::fabs(v12)))
        << pressureScalarName(f12) << " lambda " << c.lambda << " s " << c.s;
  }
}

TEST(PressureMoments, SeriesMatchIndependentSolverForAllSizeRatios) {
  // Observed agreement: <= 1e-13 for all cases (series at order 200, subtracted form below s = 4).
  const SolverCase cases[] = {
      {1, 2.2, 60, 1e-11}, {1, 2.5, 40, 1e-11}, {1, 3, 30, 1e-11}, {1, 4, 24, 1e-11}, {1, 6, 16, 1e-11},
      {2, 2.2, 90, 1e-11}, {2, 2.5, 40, 1e-11}, {2, 4, 24, 1e-11}, {0.5, 2.2, 90, 1e-11}, {0.5, 3, 30, 1e-11},
      {4, 2.3, 90, 1e-11}, {4, 3, 60, 1e-11}, {0.25, 2.3, 90, 1e-11}, {0.25, 3, 60, 1e-11},
  };
  for (const SolverCase& c : cases) compareWithSolver(c, 200);
}

TEST(PressureMoments, SubtractedSeriesMatchIndependentSolverNearContact) {
  // SEASD tabulates 2.1 < s < 4. Observed: ~1e-12 at s = 2.1, ~2e-9 at s = 2.05 (order 300; the
  // solver is converged there, N = 150 and 200 agree), the residual being the fitted g3 tail model.
  const SolverCase cases[] = {{1, 2.05, 150, 1e-8}, {2, 2.1, 150, 1e-10}, {4, 2.1, 200, 1e-10}};
  for (const SolverCase& c : cases) compareWithSolver(c, 300);
}

TEST(PressureMoments, FarFieldMatchesFaxenLawAndIsolatedSphere) {
  for (double lam : {0.25, 0.5, 1.0, 2.0, 4.0}) {
    TwoSpherePressureMoments R(lam, 60);
    for (int i = 0; i < pressureScalarCount; ++i) {
      const auto f = static_cast<PressureScalar>(i);
      const double off = R.offset(f);
      // relative error of the leading term shrinks at least like 1/s
      const double e1 = std::fabs((R.value(f, 50) - off) / (pressureMomentLeadingFarField(f, 50, lam) - off) - 1);
      const double e2 = std::fabs((R.value(f, 100) - off) / (pressureMomentLeadingFarField(f, 100, lam) - off) - 1);
      EXPECT_LT(e1, 0.2) << pressureScalarName(f) << " " << lam;
      EXPECT_LT(e2, 0.6 * e1 + 1e-12) << pressureScalarName(f) << " " << lam;
    }
    // Isolated sphere: X^T_11 -> 1, i.e. S = -(16/3) pi mu a^3 E; the couplings vanish.
    EXPECT_NEAR(R.value(PressureScalar::XT11, 1e4), 1.0, 1e-14);
    for (PressureScalar f : {PressureScalar::XP11, PressureScalar::XP12, PressureScalar::XQ11, PressureScalar::XQ12,
                             PressureScalar::XT12})
      EXPECT_NEAR(R.value(f, 1e4), 0.0, 1e-7);
  }
}

TEST(PressureMoments, ReciprocityForceInExpansionEqualsTranslationPressureMoment) {
  // Observed agreement ~1e-14.
  // Lorentz reciprocity: the force on sphere b in the expansion problem with data on sphere a is
  // (E/3) pi mu (a_a + a_b)^2 X^P_ab (force on the sphere, along d).
  for (double lam : {1.0, 2.0, 0.25}) {
    for (double s : {2.4, 3.0}) {
      TwoSpherePressureMoments R(lam, 200), Rinv(1 / lam, 200);
      const double a1 = 1, a2 = lam;
      const AxisymmetricSpheres on1 = solveProblem(lam, s, 50, Data::Expansion, 0);
      const AxisymmetricSpheres on2 = solveProblem(lam, s, 50, Data::Expansion, 1);
      const double XP11 = R.value(PressureScalar::XP11, s), XP12 = R.value(PressureScalar::XP12, s);
      const double XP21 = -Rinv.value(PressureScalar::XP12, s), XP22 = -Rinv.value(PressureScalar::XP11, s);
      EXPECT_NEAR(on1.force(0), pi * mu * 4 * a1 * a1 * XP11 / 3, 1e-11) << lam << " " << s;
      EXPECT_NEAR(on1.force(1), pi * mu * (a1 + a2) * (a1 + a2) * XP12 / 3, 1e-11) << lam << " " << s;
      EXPECT_NEAR(on2.force(0), pi * mu * (a1 + a2) * (a1 + a2) * XP21 / 3, 1e-11) << lam << " " << s;
      EXPECT_NEAR(on2.force(1), pi * mu * 4 * a2 * a2 * XP22 / 3, 1e-11) << lam << " " << s;
    }
  }
}

TEST(PressureMoments, ExpansionCrossFunctionIsSymmetric) {
  // Symmetry of the grand resistance tensor: the pressure moment of sphere 1 due to the expansion
  // data on sphere 2 equals that of sphere 2 due to the data on sphere 1, X^T_12 = X^T_21, i.e.
  // X^T_12(lambda) = X^T_12(1/lambda) (compare JO84's A, C, M cross functions).
  for (double lam : {2.0, 4.0, 0.3}) {
    TwoSpherePressureMoments R(lam, 200), Ri(1 / lam, 200);
    for (double s : {2.05, 2.3, 3.0, 5.0})
      EXPECT_NEAR(R.value(PressureScalar::XT12, s), Ri.value(PressureScalar::XT12, s),
                  1e-10 * std::fmax(1.0, std::fabs(R.value(PressureScalar::XT12, s)))) << lam << " " << s;
  }
}

TEST(PressureMoments, LubricationCoefficientsAreTheLimitOfTheSeriesCoefficients) {
  for (double lam : {0.25, 0.5, 1.0, 2.0, 4.0}) {
    TwoSpherePressureMoments R(lam, 300);
    for (int i = 0; i < pressureScalarCount; ++i) {
      const auto f = static_cast<PressureScalar>(i);
      const int m = R.oddSeries(f) ? 299 : 300;
      // c_m = g1 + 2 g2/m + O(m^-2): eliminate the 1/m term between m and m - 2.
      const double est = (m * R.coefficient(f, m) - (m - 2) * R.coefficient(f, m - 2)) / 2;
      EXPECT_NEAR(est, R.g1(f), 2e-3 * std::fabs(R.g1(f))) << pressureScalarName(f) << " lambda " << lam;
      // g2 (ln(1/xi), derived in the .cpp) against a free least-squares fit of
      // c_m - g1 = 2 g2/m - 4 g3/(m(m+2)) over 150 <= m <= 300 (observed agreement <~ 3e-3).
      double s11 = 0, s12 = 0, s22 = 0, r1 = 0, r2 = 0;
      for (int k = 150; k <= 300; ++k) {
        if ((k % 2 == 1) != R.oddSeries(f)) continue;
        const double x1 = 2.0 / k, x2 = -4.0 / (k * (k + 2.0)), y = R.coefficient(f, k) - R.g1(f);
        s11 += x1 * x1; s12 += x1 * x2; s22 += x2 * x2; r1 += x1 * y; r2 += x2 * y;
      }
      const double g2fit = (r1 * s22 - r2 * s12) / (s11 * s22 - s12 * s12);
      EXPECT_NEAR(g2fit, R.g2(f), 5e-3 * (std::fabs(R.g1(f)) + std::fabs(R.g2(f)))) << pressureScalarName(f) << " lambda " << lam;
    }
  }
}

TEST(PressureMoments, SubtractedSeriesAndNearContactFormAreConsistent) {
  for (double lam : {0.25, 1.0, 4.0}) {
    TwoSpherePressureMoments R200(lam, 200), R300(lam, 300);
    for (int i = 0; i < pressureScalarCount; ++i) {
      const auto f = static_cast<PressureScalar>(i);
      // the subtracted series equals the plain one where both converge
      for (double s : {2.8, 3.5, 4.5})
        EXPECT_NEAR(R300.subtracted(f, s), R300.farField(f, s), 1e-10) << pressureScalarName(f) << " " << s;
      // it is insensitive to truncation close to contact (SEASD tabulates 2.1 < s < 4)
      for (double s : {2.01, 2.05, 2.1}) {
        const double v = R300.subtracted(f, s);
        EXPECT_NEAR(R200.subtracted(f, s), v, 2e-4 * std::fmax(1.0, std::fabs(v))) << pressureScalarName(f) << " " << s;
      }
      // and the near-contact form (used for s <= 2.1) joins it
      const NearContactForm nc = R300.nearContactForm(f);
      for (double s : {2.001, 2.01}) {
        const double v = R300.subtracted(f, s);
        EXPECT_NEAR(nc(s), v, 2e-2 * (s - 2) * std::fmax(1.0, std::fabs(v)) / 0.01 + 1e-4) << pressureScalarName(f) << " " << s;
      }
    }
  }
}
