// Near-field resistance at FTS level (Interactor/lubrication/NearFieldResistance.h): the stresslet
// scalars in the tables, the tensor forms and the lambda <-> 1/lambda relations (against
// far-field leading terms derived by hand and against the inverted two-body FTS mobility of
// GrandMobilityFTS.h), symmetry and positive definiteness of the exact 22x22 pair resistance,
// the far-field subtraction, the join at s = 2.1, consistency with the FT tables, and the sparse
// assembly + SpMV against a dense host assembly on random polydisperse periodic configurations.
// Pressure-moment rows (SEASD Secs. 2.3, 4.1): tables vs PressureMomentFunctions' series, exact rows
// vs the direct formula, the far-field part vs an independent 3D evaluation of the ordering-rule
// derivation (dense 22x22 inverse) and vs the hand-derived leading terms, the decay of R^nf_P
// towards the cutoff, the lambda <-> 1/lambda symmetry of X^T_12 and the rigid-pair contact limit.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "LubricationTesting.h"
#include "core/Box.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "Interactor/lubrication/NearFieldResistance.h"
#include "Interactor/lubrication/PressureMomentFunctions.h"
#include "Interactor/lubrication/ResistanceFunctions.h"
#include "Interactor/lubrication/ResistanceTables.h"
#include "utils/Error.h"

using namespace stokesian;
using namespace stokesian::lubrication;

namespace {

const ResistanceTables& tables() { return stokesian::testing::defaultTables(); }

using Mat22 = std::array<std::array<double, 22>, 22>;
using Block = double[11][11];

void put(Mat22& M, int alpha, int beta, const Block b) {
  for (int i = 0; i < 11; ++i)
    for (int j = 0; j < 11; ++j) M[11 * alpha + i][11 * beta + j] = b[i][j];
}

// The pair matrix from scalars c seen from sphere 1 (radius 1, sphere 2 radius lam, eta = 1).
Mat22 fromScalars(const ResistanceScalarsFTS& c, double lam, Vec3d d) {
  Mat22 M{};
  Block b;
  for (int a = 0; a < 2; ++a)
    for (int bb = 0; bb < 2; ++bb) {
      pairBlockFTS(c, a, bb, 1, lam, 1, d, b);
      put(M, a, bb, b);
    }
  return M;
}

// The pair matrix as the sparse assembly builds it: sphere 1's rows from (lambda, d), sphere 2's
// rows from its own view (1/lambda, -d). Radii 1 and lam, eta = 1.
Mat22 byRows(const ResistanceTableView& v, double s, double lam, bool subtract, Vec3d d) {
  const ResistanceScalarsFTS c1 = pairScalarsFTS(v, s, lam, subtract), c2 = pairScalarsFTS(v, s, 1 / lam, subtract);
  const Vec3d md{-d.x, -d.y, -d.z};
  Mat22 M{};
  Block b;
  pairBlockFTS(c1, 0, 0, 1, lam, 1, d, b); put(M, 0, 0, b);
  pairBlockFTS(c1, 0, 1, 1, lam, 1, d, b); put(M, 0, 1, b);
  pairBlockFTS(c2, 0, 0, lam, 1, 1, md, b); put(M, 1, 1, b);
  pairBlockFTS(c2, 0, 1, lam, 1, 1, md, b); put(M, 1, 0, b);
  return M;
}

// Exact scalars from the series (no tables), 21 and 22 by the relations.
ResistanceScalarsFTS seriesScalars(double s, double lam, int order = 100) {
  const TwoSphereResistance R(lam, order), Ri(1 / lam, order);
  ResistanceScalarsFTS o;
  for (int f = 0; f < familyCount; ++f) {
    o.f11[f] = R.value(Scalar(2 * f), s);
    o.f12[f] = R.value(Scalar(2 * f + 1), s);
    o.f21[f] = inversionSign(f) * Ri.value(Scalar(2 * f + 1), s);
    o.f22[f] = inversionSign(f) * Ri.value(Scalar(2 * f), s);
  }
  return o;
}

double maxAbs(const Mat22& M) {
  double m = 0;
  for (auto& r : M) for (double x : r) m = std::fmax(m, std::fabs(x));
  return m;
}

// General inverse with partial pivoting (independent of the code under test).
Mat22 inverse(Mat22 A) {
  Mat22 I{};
  for (int i = 0; i < 22; ++i) I[i][i] = 1;
  for (int k = 0; k < 22; ++k) {
    int p = k;
    for (int i = k + 1; i < 22; ++i)
      if (std::fabs(A[i][k]) > std::fabs(A[p][k])) p = i;
    std::swap(A[k], A[p]);
    std::swap(I[k], I[p]);
    const double piv = A[k][k];
    for (int j = 0; j < 22; ++j) { A[k][j] /= piv; I[k][j] /= piv; }
    for (int i = 0; i < 22; ++i) {
      if (i == k) continue;
      const double f = A[i][k];
      for (int j = 0; j < 22; ++j) { A[i][j] -= f * A[k][j]; I[i][j] -= f * I[k][j]; }
    }
  }
  return I;
}

Vec3d unit(double x, double y, double z) {
  const double n = std::sqrt(x * x + y * y + z * z);
  return {x / n, y / n, z / n};
}

const double lambdas[] = {1.0, 2.0, 4.0, 0.5, 0.25};

}  // namespace

TEST(NearFieldResistance, TensorFormsGiveTheIsolatedSphereAndTheSymmetricTracelessIdentity) {
  // 11 scalars of an isolated sphere (X = Y = Z = 1 for A, C, M; 0 for B, G, H): the block must be
  // diag(6 pi a, 8 pi a^3, 20/3 pi a^3) in any direction (d0 + d1 + d2 = identity on the 5-vectors).
  const double a = 1.3, eta = 0.7;
  for (Vec3d d : {unit(0, 0, 1), unit(0.3, -0.5, 0.8), unit(-1, 2, 0.1)}) {
    double ab[familyCount] = {};
    for (int f : {fXA, fYA, fXC, fYC, fXM, fYM, fZM}) ab[f] = normalisation(f, a, a, eta);
    Block b;
    couplingBlock(ab, ab, d, b);
    for (int i = 0; i < 11; ++i)
      for (int j = 0; j < 11; ++j) {
        const double want = i != j ? 0.0 : (i < 3 ? 6 * pi * eta * a : i < 6 ? 8 * pi * eta * a * a * a : 20.0 / 3 * pi * eta * a * a * a);
        EXPECT_NEAR(b[i][j], want, 1e-12 * want + 1e-12) << i << "," << j;
      }
  }
}

TEST(NearFieldResistance, StressletScalarsLeadingFarFieldTermsAreThePointSingularityReflections) {
  // Derived by hand (Stokeslet / rotlet / stresslet of sphere 2 seen by sphere 1 held fixed, whose
  // stresslet on the fluid is -(20/3) pi eta a1^3 E'), with d = (x2 - x1)/r, normalisations of the
  // header: X^G_12 -> -60 l/(s^2 (1+l)^4), X^G_21 -> +60 l^3/(s^2 (1+l)^4),
  // Y^H_12 = Y^H_21 -> 80 l^3/(s^3 (1+l)^6), X^M_12 -> 320 l^3/(s^3 (1+l)^6).
  // These fix the normalisations of G, H, M for unequal spheres and the signs sigma(X^G) = -1,
  // sigma(Y^H) = +1 of the lambda <-> 1/lambda relations.
  const double s = 400;
  for (double lam : {0.25, 0.5, 1.0, 2.0, 4.0}) {
    const ResistanceScalarsFTS c = seriesScalars(s, lam, 40);
    const double o = 1 + lam;
    EXPECT_NEAR(c.f12[fXG] / (-60 * lam / (s * s * std::pow(o, 4))), 1.0, 1e-3) << lam;
    EXPECT_NEAR(c.f21[fXG] / (60 * lam * lam * lam / (s * s * std::pow(o, 4))), 1.0, 1e-3) << lam;
    EXPECT_NEAR(c.f12[fYH] / (80 * std::pow(lam, 3) / (s * s * s * std::pow(o, 6))), 1.0, 1e-3) << lam;
    EXPECT_NEAR(c.f21[fYH] / (80 * std::pow(lam, 3) / (s * s * s * std::pow(o, 6))), 1.0, 1e-3) << lam;
    EXPECT_NEAR(c.f12[fXM] / (320 * std::pow(lam, 3) / (s * s * s * std::pow(o, 6))), 1.0, 1e-3) << lam;
  }
}

TEST(NearFieldResistance, FarFieldScalarsReproduceTheFullInverseOfTheTwoBodyMobility) {
  // farFieldFTS inverts four small symmetry blocks in the frame d = e_z; rebuilt in a tilted frame
  // from its scalars it must equal the inverse of the full 22x22 two-body mobility there.
  const Vec3d d = unit(0.36, -0.48, 0.8);
  for (double lam : lambdas)
    for (double s : {2.0 + 1e-6, 2.01, 2.5, 4.0, 9.0}) {
      const double r = 0.5 * s * (1 + lam);
      Mat22 M{};
      Block b;
      for (int a = 0; a < 2; ++a)
        for (int c = 0; c < 2; ++c) {
          twoBodyMobilityBlock(a, c, r, d, 1, lam, 1, b);
          put(M, a, c, b);
        }
      const Mat22 R = inverse(M), F = fromScalars(farFieldFTS(s, lam), lam, d);
      const double big = maxAbs(R);
      for (int i = 0; i < 22; ++i)
        for (int j = 0; j < 22; ++j)
          ASSERT_NEAR(F[i][j], R[i][j], 1e-10 * big) << "lambda " << lam << " s " << s << " " << i << "," << j;
    }
}

TEST(NearFieldResistance, LambdaRelationsAgreeWithTheInvertedFarFieldMobility) {
  // Exact scalars (21 and 22 via lambda -> 1/lambda with sigma) vs the inverted two-body FTS
  // mobility, an independent computation, at s = 12 and 24: equal up to the higher reflections the
  // far field lacks, so the relative difference shrinks with s; signs must agree.
  for (double lam : {0.35, 1.0, 3.0}) {
    double worst[2] = {0, 0};
    for (int q = 0; q < 2; ++q) {
      const double s = q == 0 ? 12 : 24;
      const ResistanceScalarsFTS e = seriesScalars(s, lam), f = farFieldFTS(s, lam);
      const double* pe[4] = {e.f11, e.f12, e.f21, e.f22};
      const double* pf[4] = {f.f11, f.f12, f.f21, f.f22};
      for (int blk = 0; blk < 4; ++blk)
        for (int k = 0; k < familyCount; ++k) {
          const bool self = (blk == 0 || blk == 3) && (k == fXA || k == fYA || k == fXC || k == fYC || k == fXM ||
                                                      k == fYM || k == fZM);
          // Z^M_11 - 1 = O(s^-8) (1e-8 at s = 12) comes from reflections beyond the far field's reach.
          if (self && k == fZM) continue;
          const double de = pe[blk][k] - (self ? 1 : 0), df = pf[blk][k] - (self ? 1 : 0);
          const double err = std::fabs(de - df) / std::fabs(de);
          worst[q] = std::fmax(worst[q], err);
          EXPECT_GT(de * df, 0) << "sign, block " << blk << " family " << k << " lambda " << lam << " s " << s
                                << " exact " << pe[blk][k] << " far field " << pf[blk][k];
          EXPECT_LT(err, q == 0 ? 0.25 : 0.1) << "block " << blk << " family " << k << " lambda " << lam << " s " << s
                                             << " exact " << pe[blk][k] << " far field " << pf[blk][k];
        }
    }
    EXPECT_LT(worst[1], worst[0]) << lam;
    std::printf("lambda %.2f: largest relative exact/far-field difference %.3g at s = 12, %.3g at s = 24\n", lam,
                worst[0], worst[1]);
  }
}

namespace {

// Table row `row` at lambda against the series (order 100: `series`, order 200: `fine`): cubic
// interpolation between the nodes (< 1e-3), the jump at s = 2.1 (continuous with the blend) and
// the near-contact forms at s = 2.05, 2.01, 2.001 (< belowTolerance). Updates the worst errors.
template <class Series, class Fine>
void checkTableRow(const ResistanceTableView& v, const std::vector<double>& sn, int row, double lam, bool node,
                   Series series, Fine fine, const char* name, double belowTolerance, double worst[3]) {
  for (int i = 0; i + 1 < int(sn.size()); i += 9) {
    const double s = 2 + std::sqrt((sn[i] - 2) * (sn[i + 1] - 2));
    const double want = series(s), got = v.exact(row, s, lam);
    const double rel = std::fabs(got - want) / std::fmax(std::fabs(want), 1e-3);
    worst[0] = std::fmax(worst[0], rel);
    EXPECT_LT(rel, 1e-3) << name << " s " << s << " lambda " << lam;
  }
  const double above = v.exact(row, 2.1 + 1e-12, lam);
  const double jump = std::fabs(v.exact(row, 2.1, lam) - above) / std::fmax(std::fabs(above), 0.1);
  worst[1] = std::fmax(worst[1], jump);
  EXPECT_LT(jump, node ? 1e-9 : 1e-4) << name << " lambda " << lam;
  for (double s : {2.05, 2.01, 2.001}) {
    const double want = fine(s), e = std::fabs(v.exact(row, s, lam) - want) / std::fmax(std::fabs(want), 0.1);
    worst[2] = std::fmax(worst[2], e);
    EXPECT_LT(e, belowTolerance) << name << " lambda " << lam << " s " << s;
  }
}

}  // namespace

TEST(NearFieldResistance, StressletTablesInterpolateTheSeriesAndJoinTheNearContactFormsContinuously) {
  // Interpolation error measured 4.1e-4 (YM12, lambda 0.13); below the join 5.9% (YH11, lambda 7.7, s 2.05).
  const ResistanceTableView v = tables().hostView();
  const std::vector<double> sn = tables().sNodes();
  double worst[3] = {0, 0, 0};
  for (double lam : {0.13, 0.5, 1.0, 2.3, 4.0, 7.7}) {
    const TwoSphereResistance R(lam, 100), R2(lam, 200);
    const bool node = (lam == 0.5 || lam == 1.0 || lam == 4.0);
    for (int k = ftScalarCount; k < tabulatedScalarCount; ++k) {
      const Scalar f = static_cast<Scalar>(k);
      checkTableRow(v, sn, k, lam, node, [&](double s) { return R.value(f, s); }, [&](double s) { return R2.value(f, s); },
                    scalarName(f), 0.08, worst);
      double all[tabulatedScalarCount];
      v.exactAll(2.3, lam, all);
      EXPECT_EQ(all[k], v.exact(k, 2.3, lam));
    }
  }
  std::printf("stresslet scalars: interpolation error %.3g, jump at 2.1 %.3g, error in [2.001, 2.05] %.3g\n", worst[0],
              worst[1], worst[2]);
}

TEST(NearFieldResistance, ExactPairResistanceIsSymmetricPositiveDefiniteAndMatchesTheSeries) {
  // Gaps xi = s - 2 from 1e-4 to 2 at lambda = 1, 2, 4, 1/2, 1/4. The row-by-row assembly (as the
  // sparse matrix is built: each sphere from its own view) is symmetric only if the lambda <-> 1/lambda
  // relations and their signs are right; it must also equal the single-view matrix from the series.
  const ResistanceTableView v = tables().hostView();
  const Vec3d d = unit(0.36, -0.48, 0.8);
  for (double lam : lambdas)
    for (double xi : {1e-4, 1e-3, 1e-2, 0.05, 0.1, 0.3, 1.0, 2.0}) {
      const double s = 2 + xi;
      const Mat22 M = byRows(v, s, lam, false, d);
      const double big = maxAbs(M);
      for (int i = 0; i < 22; ++i)
        for (int j = 0; j < 22; ++j)
          ASSERT_NEAR(M[i][j], M[j][i], 1e-12 * big) << "lambda " << lam << " xi " << xi << " " << i << "," << j;
      EXPECT_TRUE(stokesian::testing::choleskySucceeds(M)) << "exact FTS pair resistance not positive definite at lambda " << lam << " xi " << xi;
      const Mat22 S = fromScalars(seriesScalars(s, lam, 200), lam, d);
      for (int i = 0; i < 22; ++i)
        for (int j = 0; j < 22; ++j) {
          const double scale = std::sqrt(std::fabs(S[i][i] * S[j][j]));  // entries relative to their diagonal
          EXPECT_NEAR(M[i][j], S[i][j], 0.02 * scale) << "lambda " << lam << " xi " << xi << " " << i << "," << j;
        }
    }
}

TEST(NearFieldResistance, ForceTorqueSubBlockOfTheExactPartEqualsTheFtTables) {
  const ResistanceTableView v = tables().hostView();
  const Vec3d d = unit(-0.2, 0.9, 0.4);
  const int rowOf[12] = {0, 1, 2, 11, 12, 13, 3, 4, 5, 14, 15, 16};  // [U1 U2 W1 W2] -> 22 index
  for (double lam : {0.2, 1.0, 2.7, 8.0})
    for (double s : {2 + 1e-5, 2.05, 2.1, 2.6, 3.9}) {
      const Mat22 M = byRows(v, s, lam, false, d);
      const stokesian::testing::Mat12 F = stokesian::testing::assembleForceTorque(v, s, lam, false, d);
      for (int row = 0; row < 12; ++row)
        for (int col = 0; col < 12; ++col)
          EXPECT_NEAR(M[rowOf[row]][rowOf[col]], F[row][col], 1e-12 * maxAbs(M)) << "lambda " << lam << " s " << s;
    }
}

TEST(NearFieldResistance, NearFieldPartDecaysTowardsTheCutoffAndVanishesBeyond) {
  // R^nf = R^exact - (M^ff_2body)^-1 is small at s = 4 against its size near contact and against
  // the exact matrix there (FT level: < 5% of R^exact, test_lubrication), and zero beyond.
  const ResistanceTableView v = tables().hostView();
  const Vec3d d = unit(0.6, 0.0, 0.8);
  for (double lam : lambdas) {
    const Mat22 N21 = byRows(v, 2.1, lam, true, d), N4 = byRows(v, 4.0, lam, true, d), E4 = byRows(v, 4.0, lam, false, d);
    const Mat22 Z = byRows(v, 4.0 + 1e-9, lam, true, d);
    EXPECT_EQ(maxAbs(Z), 0.0);
    const double ratio = maxAbs(N4) / maxAbs(N21), vsExact = maxAbs(N4) / maxAbs(E4);
    EXPECT_LT(ratio, 0.02) << lam;
    EXPECT_LT(vsExact, 0.01) << lam;  // measured <= 1.5e-3 (FT level: 4.4%)
    // and it decreases monotonically in between (largest entry)
    double previous = maxAbs(N21);
    for (double s : {2.3, 2.6, 3.0, 3.5, 4.0}) {
      const double m = maxAbs(byRows(v, s, lam, true, d));
      EXPECT_LT(m, previous) << "lambda " << lam << " s " << s;
      previous = m;
    }
    std::printf("lambda %.2f: max|R^nf(4)| / max|R^nf(2.1)| = %.3g, / max|R^exact(4)| = %.3g\n", lam, ratio, vsExact);
  }
}

TEST(NearFieldResistance, NearFieldPartIsContinuousAtTheJoin) {
  const ResistanceTableView v = tables().hostView();
  const Vec3d d = unit(0.1, 0.7, -0.3);
  for (double lam : lambdas) {
    const Mat22 below = byRows(v, 2.1, lam, true, d), above = byRows(v, 2.1 + 1e-10, lam, true, d);
    const double big = maxAbs(below);
    for (int i = 0; i < 22; ++i)
      for (int j = 0; j < 22; ++j) EXPECT_NEAR(below[i][j], above[i][j], 1e-7 * big) << lam << " " << i << "," << j;
  }
}

namespace {

struct Configuration {
  std::vector<Real3> x;
  std::vector<real> a;
  real L;
};

// Random sequential placement of polydisperse spheres (radii in [0.5, 1.5]) in a periodic cube,
// allowing gaps down to 1e-3 a so that near-contact pairs occur; minimum image. Positions and L
// are multiples of 2^-12, so that differences and image shifts are exact in float and the host
// and the kernel see bit-identical geometry (whatever FMA contraction the compiler chose).
Configuration randomConfiguration(int n, double phi, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Configuration c;
  double volume = 0;
  std::vector<double> radii(n);
  for (double& r : radii) {
    r = 0.5 + u(rng);
    volume += 4.0 / 3 * pi * r * r * r;
  }
  const double q = 1.0 / 4096;
  c.L = real(q * std::rint(std::cbrt(volume / phi) / q));
  const double L = c.L;
  for (int i = 0; i < n; ++i) {
    for (int attempt = 0;; ++attempt) {
      if (attempt > 100000) throw std::runtime_error("randomConfiguration: cannot place a sphere");
      double p[3] = {(u(rng) - 0.5) * L, (u(rng) - 0.5) * L, (u(rng) - 0.5) * L};
      for (double& e : p) e = q * std::rint(e / q);
      bool ok = true;
      for (int j = 0; j < i && ok; ++j) {
        double r2 = 0;
        const double q[3] = {c.x[j].x, c.x[j].y, c.x[j].z};
        for (int k = 0; k < 3; ++k) {
          double dx = p[k] - q[k];
          dx -= L * std::rint(dx / L);
          r2 += dx * dx;
        }
        ok = std::sqrt(r2) > (radii[i] + radii[j]) * (1 + 1e-3);
      }
      if (ok) {
        c.x.push_back({real(p[0]), real(p[1]), real(p[2])});
        break;
      }
    }
    c.a.push_back(real(radii[i]));
  }
  return c;
}

}  // namespace

TEST(NearFieldResistance, SparseAssemblyMatchesADenseHostAssemblyOnRandomPeriodicConfigurations) {
  for (unsigned seed : {1u, 2u}) {
    for (bool subtract : {true, false}) {
      const int n = 200;
      const Configuration cfg = randomConfiguration(n, 0.2, seed);
      System system{System::Parameters{1, 0, "warning"}};
      ParticleData particles(system, n);
      particles.setPositions(cfg.x);
      particles.setRadii(cfg.a);
      NearFieldResistance::Parameters p;
      p.subtractFarField = subtract;
      NearFieldResistance R(particles, p);
      const Box box = Box::periodic(cfg.L);
      const double eta = 1.3;
      R.assemble(box, eta);
      // Dense 11N x 11N host assembly from the same pair functions, in storage order.
      const std::vector<Real3> x = particles.positions().toHost();
      const std::vector<real> a = particles.radii().toHost();
      const ResistanceTableView v = R.tables().hostView();
      const int D = 11 * n;
      std::vector<double> dense(std::size_t(D) * D, 0.0);
      long pairs = 0, across = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          if (i == j) continue;
          const Real3 raw = x[i] - x[j], rij = box.minimumImage(raw);
          const double r = std::sqrt(double(rij.x) * rij.x + double(rij.y) * rij.y + double(rij.z) * rij.z);
          const double s = 2 * r / (double(a[i]) + a[j]);
          if (s > 4) continue;
          ++pairs;
          if (norm2(raw - rij) > 0) ++across;
          const Vec3d d{-rij.x / r, -rij.y / r, -rij.z / r};
          const ResistanceScalarsFTS c = pairScalarsFTS(v, s, double(a[j]) / a[i], subtract);
          Block self, cross;
          pairBlockFTS(c, 0, 0, a[i], a[j], eta, d, self);
          pairBlockFTS(c, 0, 1, a[i], a[j], eta, d, cross);
          for (int p1 = 0; p1 < 11; ++p1)
            for (int q1 = 0; q1 < 11; ++q1) {
              dense[std::size_t(11 * i + p1) * D + 11 * i + q1] += self[p1][q1];
              dense[std::size_t(11 * i + p1) * D + 11 * j + q1] = cross[p1][q1];
            }
        }
      EXPECT_GT(pairs, 2 * n);  // a few neighbours each
      EXPECT_GT(across, 0);     // some pairs only by minimum image
      EXPECT_EQ(R.numberOfBlocks(), n + pairs);
      double big = 0;
      for (double e : dense) big = std::fmax(big, std::fabs(e));
      for (int i = 0; i < D; ++i)
        for (int j = 0; j < i; ++j)
          ASSERT_NEAR(dense[std::size_t(i) * D + j], dense[std::size_t(j) * D + i], 1e-12 * big) << i << "," << j;
      // Layout: sorted columns with the diagonal present, same pattern as the dense matrix.
      const NearFieldMatrixHost h = R.toHost();
      for (int i = 0; i < n; ++i) {
        bool diagonal = false;
        for (int k = h.rowStart[i]; k < h.rowStart[i + 1]; ++k) {
          if (k > h.rowStart[i]) EXPECT_LT(h.column[k - 1], h.column[k]);
          diagonal |= h.column[k] == i;
          const int j = h.column[k];
          for (int p1 = 0; p1 < 6; ++p1)
            for (int q1 = 0; q1 < 6; ++q1)
              ASSERT_NEAR(h.fu[std::size_t(k) * 36 + 6 * p1 + q1], dense[std::size_t(11 * i + p1) * D + 11 * j + q1],
                          1e-12 * big) << "row " << i << " column " << j << " entry " << p1 << "," << q1;
        }
        EXPECT_TRUE(diagonal);
      }
      // y = R x for random x, sparse SpMV vs dense product, with and without the E half.
      std::mt19937 rng(seed + 10);
      std::normal_distribution<double> g;
      std::vector<double> xu(6 * n), xe(5 * n);
      for (double& e : xu) e = g(rng);
      for (double& e : xe) e = g(rng);
      for (bool withE : {true, false}) {
        DeviceBuffer<double> dxu(xu), dxe(xe), dyf(6 * n), dys(5 * n);
        R.apply(dxu.data(), withE ? dxe.data() : nullptr, dyf.data(), dys.data());
        const std::vector<double> yf = dyf.toHost(), ys = dys.toHost();
        double ynorm = 0;
        std::vector<double> want(D, 0.0);
        for (int i = 0; i < D; ++i) {
          for (int j = 0; j < D; ++j) {
            const int pj = j / 11, cj = j % 11;
            const double xj = cj < 6 ? xu[6 * pj + cj] : (withE ? xe[5 * pj + cj - 6] : 0.0);
            want[i] += dense[std::size_t(i) * D + j] * xj;
          }
          ynorm = std::fmax(ynorm, std::fabs(want[i]));
        }
        EXPECT_GT(ynorm, 0);
        for (int i = 0; i < n; ++i) {
          for (int c = 0; c < 6; ++c) EXPECT_NEAR(yf[6 * i + c], want[11 * i + c], 1e-12 * ynorm) << i << " " << c;
          for (int c = 0; c < 5; ++c) EXPECT_NEAR(ys[5 * i + c], want[11 * i + 6 + c], 1e-12 * ynorm) << i << " " << c;
        }
      }
      // Pressure-moment rows: blocks against the dense rows, and applyPressure against the product.
      {
        std::vector<double> dp(std::size_t(n) * D, 0.0), dc(std::size_t(n) * n, 0.0);  // [U W xE] and xC columns
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) {
            if (i == j) continue;
            const Real3 rij = box.minimumImage(x[i] - x[j]);
            const double r = std::sqrt(double(rij.x) * rij.x + double(rij.y) * rij.y + double(rij.z) * rij.z);
            const double s = 2 * r / (double(a[i]) + a[j]);
            if (s > 4) continue;
            const Vec3d d{-rij.x / r, -rij.y / r, -rij.z / r};
            const ResistanceScalarsFTS c = pairScalarsFTS(v, s, double(a[j]) / a[i], subtract);
            for (int beta = 0; beta < 2; ++beta) {
              double pu[6], pe[5], pc;
              pairPressureRow(c, beta, a[i], a[j], eta, d, pu, pe, pc);
              const int col = beta == 0 ? i : j;
              double* rowp = &dp[std::size_t(i) * D + 11 * col];
              for (int k = 0; k < 6; ++k) rowp[k] += pu[k];
              for (int k = 0; k < 5; ++k) rowp[6 + k] += pe[k];
              dc[std::size_t(i) * n + col] += pc;
            }
          }
        double pbig = 0;
        for (double e : dp) pbig = std::fmax(pbig, std::fabs(e));
        for (double e : dc) pbig = std::fmax(pbig, std::fabs(e));
        EXPECT_GT(pbig, 0);
        for (int i = 0; i < n; ++i)
          for (int k = h.rowStart[i]; k < h.rowStart[i + 1]; ++k) {
            const int j = h.column[k];
            for (int q1 = 0; q1 < 6; ++q1)
              ASSERT_NEAR(h.pu[std::size_t(k) * 6 + q1], dp[std::size_t(i) * D + 11 * j + q1], 1e-12 * pbig) << i << " " << j;
            for (int q1 = 0; q1 < 5; ++q1)
              ASSERT_NEAR(h.pe[std::size_t(k) * 5 + q1], dp[std::size_t(i) * D + 11 * j + 6 + q1], 1e-12 * pbig) << i << " " << j;
            ASSERT_NEAR(h.pc[k], dc[std::size_t(i) * n + j], 1e-12 * pbig) << i << " " << j;
          }
        std::vector<double> xc(n);
        for (double& e : xc) e = g(rng);
        for (int mask = 0; mask < 3; ++mask) {  // 0: all inputs, 1: no E, 2: no U
          const bool withU = mask != 2, withE = mask != 1, withC = true;
          DeviceBuffer<double> dxu(xu), dxe(xe), dxc(xc), dyp(n);
          R.applyPressure(withU ? dxu.data() : nullptr, withE ? dxe.data() : nullptr, withC ? dxc.data() : nullptr,
                          dyp.data());
          const std::vector<double> yp = dyp.toHost();
          double ymax = 0;
          std::vector<double> want(n, 0.0);
          for (int i = 0; i < n; ++i) {
            for (int j = 0; j < n; ++j) {
              for (int k = 0; k < 6; ++k) want[i] += withU ? dp[std::size_t(i) * D + 11 * j + k] * xu[6 * j + k] : 0.0;
              for (int k = 0; k < 5; ++k) want[i] += withE ? dp[std::size_t(i) * D + 11 * j + 6 + k] * xe[5 * j + k] : 0.0;
              want[i] += withC ? dc[std::size_t(i) * n + j] * xc[j] : 0.0;
            }
            ymax = std::fmax(ymax, std::fabs(want[i]));
          }
          EXPECT_GT(ymax, 0);
          for (int i = 0; i < n; ++i) EXPECT_NEAR(yp[i], want[i], 1e-12 * ymax) << "particle " << i << " mask " << mask;
        }
      }
      std::printf("seed %u subtract %d: %d particles, %ld ordered pairs (%ld by minimum image), %lld blocks\n", seed,
                  int(subtract), n, pairs, across, static_cast<long long>(R.numberOfBlocks()));
    }
  }
}

namespace {

// The pressure moment S^P_1 of sphere 1 by the direct formula of PressureMomentFunctions.h from
// scalars P at (s, lam), radii a1, a2 = lam a1, eta; U_b 3-vectors, xE_b = -E^inf_b, xC_b = -E_c,b.
double directPressureMoment(const double P[pressureTabulatedCount], double a1, double a2, double eta, Vec3d d,
                            const double* U[2], const double* xE[2], const double xC[2]) {
  const double t[2] = {2 * a1, a1 + a2};
  double S = 0;
  for (int b = 0; b < 2; ++b) {
    double E[3][3], negE[5];
    for (int m = 0; m < 5; ++m) negE[m] = -xE[b][m];
    symmetricTracelessToMatrix(negE, E);
    const double dv[3] = {d.x, d.y, d.z};
    double dEd = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) dEd += dv[i] * E[i][j] * dv[j];
    const double dU = d.x * U[b][0] + d.y * U[b][1] + d.z * U[b][2], n2 = pi * eta * t[b] * t[b], n3 = n2 * t[b];
    S += n2 * P[pXP11 + b] * dU + 5.0 / 3 * n3 * P[pXQ11 + b] * dEd - 2.0 / 3 * n3 * P[pXT11 + b] * (-xC[b]);
  }
  return S;
}

// S^P_1 from the dimensional rows of the code under test (pairPressureRow), W included.
double rowsPressureMoment(const ResistanceScalarsFTS& c, double a1, double a2, double eta, Vec3d d,
                          const double* UW[2], const double* xE[2], const double xC[2]) {
  double S = 0;
  for (int b = 0; b < 2; ++b) {
    double pu[6], pe[5], pc;
    pairPressureRow(c, b, a1, a2, eta, d, pu, pe, pc);
    for (int k = 0; k < 6; ++k) S += pu[k] * UW[b][k];
    for (int k = 0; k < 5; ++k) S += pe[k] * xE[b][k];
    S += pc * xC[b];
  }
  return S;
}

// Independent 3D evaluation of the far-field pressure moments of both spheres (the derivation in
// NearFieldResistance.h, steps (1)-(3), without the symmetry reduction): the dense 22x22 two-body
// FTS mobility in the frame of d, inverted by the test's own pivoting inverse; the source flows of
// SEASD Eq. (24) added to the incompressible data; Eq. (28) with the point-force and
// point-stresslet pressures of Eq. (31) (physical sign). Radii a[0], a[1], eta = 1, x2 = x1 + r d.
void farFieldPressure3D(double r, Vec3d d, const double a[2], const double* UW[2], const double* xE[2],
                        const double xC[2], double SP[2]) {
  Mat22 M{};
  Block b;
  for (int p = 0; p < 2; ++p)
    for (int q = 0; q < 2; ++q) {
      twoBodyMobilityBlock(p, q, r, d, a[0], a[1], 1, b);
      put(M, p, q, b);
    }
  const Mat22 R = inverse(M);
  const double pos[2][3] = {{0, 0, 0}, {r * d.x, r * d.y, r * d.z}};
  double x[22];
  for (int p = 0; p < 2; ++p) {
    for (int k = 0; k < 6; ++k) x[11 * p + k] = UW[p][k];
    for (int k = 0; k < 5; ++k) x[11 * p + 6 + k] = xE[p][k];
  }
  for (int src = 0; src < 2; ++src) {  // the source flow of sphere src at the other sphere c
    const int c = 1 - src;
    const double Ec = -xC[src], k = -a[src] * a[src] * a[src] * Ec / 3;  // v_s = k y/|y|^3
    double y[3];
    for (int i = 0; i < 3; ++i) y[i] = pos[c][i] - pos[src][i];
    double grad[3][3];
    for (int i = 0; i < 3; ++i) {
      x[11 * c + i] -= k * y[i] / (r * r * r);
      for (int j = 0; j < 3; ++j) grad[i][j] = k * ((i == j ? 1.0 : 0.0) / (r * r * r) - 3 * y[i] * y[j] / std::pow(r, 5));
    }
    double e5[5];
    symmetricTracelessFromMatrix(grad, e5);
    for (int m = 0; m < 5; ++m) x[11 * c + 6 + m] -= e5[m];
  }
  double yv[22] = {};
  for (int i = 0; i < 22; ++i)
    for (int j = 0; j < 22; ++j) yv[i] += R[i][j] * x[j];
  for (int p = 0; p < 2; ++p) {
    const int o = 1 - p;
    double y[3], S[3][3];
    for (int i = 0; i < 3; ++i) y[i] = pos[p][i] - pos[o][i];
    symmetricTracelessToMatrix(yv + 11 * o + 6, S);
    double FY = 0, YSY = 0;
    for (int i = 0; i < 3; ++i) {
      FY += yv[11 * o + i] * y[i];
      for (int j = 0; j < 3; ++j) YSY += y[i] * S[i][j] * y[j];
    }
    const double a3 = a[p] * a[p] * a[p];
    // 4 pi a^3 p'(x_p), p' = F.y/(4 pi r^3) + 3 y.S.y/(4 pi r^5)
    SP[p] = -16.0 / 3 * pi * a3 * (-xC[p]) + a3 * (FY / (r * r * r) + 3 * YSY / std::pow(r, 5));
  }
}

struct PairData {
  double uw[2][6], e[2][5], c[2];
};

PairData randomPairData(std::mt19937& rng) {
  std::normal_distribution<double> g;
  PairData p;
  for (int b = 0; b < 2; ++b) {
    for (double& v : p.uw[b]) v = g(rng);
    for (double& v : p.e[b]) v = g(rng);
    p.c[b] = g(rng);
  }
  return p;
}

}  // namespace

TEST(NearFieldResistance, PressureTablesInterpolateTheSeriesAndJoinTheNearContactFormsContinuously) {
  // The rows 22..27 (PressureMomentFunctions' series, same machinery); measured: interpolation
  // 8.1e-5, jump 5.1e-5 (off-node lambda), below the join 0.95%.
  const ResistanceTableView v = tables().hostView();
  const std::vector<double> sn = tables().sNodes();
  double worst[3] = {0, 0, 0};
  for (double lam : {0.13, 0.5, 1.0, 2.3, 4.0, 7.7}) {
    const TwoSpherePressureMoments P(lam, 100), P2(lam, 200);
    const bool node = (lam == 0.5 || lam == 1.0 || lam == 4.0);
    for (int k = 0; k < pressureTabulatedCount; ++k) {
      const PressureScalar f = static_cast<PressureScalar>(k);
      checkTableRow(v, sn, tabulatedScalarCount + k, lam, node, [&](double s) { return P.value(f, s); },
                    [&](double s) { return P2.value(f, s); }, pressureScalarName(f), 0.05, worst);
      double all[pressureTabulatedCount];
      v.exactPressure(2.3, lam, all);
      EXPECT_EQ(all[k], v.exact(tabulatedScalarCount + k, 2.3, lam));
    }
  }
  std::printf("pressure scalars: interpolation error %.3g, jump at 2.1 %.3g, error in [2.001, 2.05] %.3g\n", worst[0],
              worst[1], worst[2]);
}

TEST(NearFieldResistance, ExactPressureRowsEqualTheDirectTwoSphereFormula) {
  // The exact rows (subtractFarField = false) contracted with random data vs S^P_1 from
  // TwoSpherePressureMoments (order 200) by PressureMomentFunctions.h's formula; sphere 2's row
  // from its own view (1/lambda, -d) vs the same formula at 1/lambda with the spheres swapped.
  // This checks d.U, d.E.d with E = -x_E, the -E_c slot, the normalisations and the W column (0).
  const ResistanceTableView v = tables().hostView();
  std::mt19937 rng(7);
  const double a1 = 1.2, eta = 0.8;
  double worst = 0;
  for (double lam : {2.3, 0.37, 1.0, 6.1})
    for (double s : {2.2, 2.6, 3.5})
      for (Vec3d d : {unit(0.36, -0.48, 0.8), unit(-1, 0.2, 0.3)}) {
        const double a2 = lam * a1;
        const PairData q = randomPairData(rng);
        const Vec3d md{-d.x, -d.y, -d.z};
        for (int sphere = 0; sphere < 2; ++sphere) {
          const double l = sphere == 0 ? lam : 1 / lam, ra = sphere == 0 ? a1 : a2, rb = sphere == 0 ? a2 : a1;
          const Vec3d dd = sphere == 0 ? d : md;
          const int me = sphere, other = 1 - sphere;
          const double* UW[2] = {q.uw[me], q.uw[other]};
          const double* xE[2] = {q.e[me], q.e[other]};
          const double xC[2] = {q.c[me], q.c[other]};
          const TwoSpherePressureMoments P(l, 200);
          double direct[pressureTabulatedCount];
          for (int k = 0; k < pressureTabulatedCount; ++k) direct[k] = P.value(static_cast<PressureScalar>(k), s);
          const double want = directPressureMoment(direct, ra, rb, eta, dd, UW, xE, xC);
          const double got = rowsPressureMoment(pairScalarsFTS(v, s, l, false), ra, rb, eta, dd, UW, xE, xC);
          double scale = 0;  // the size of the individual terms
          for (int k = 0; k < pressureTabulatedCount; ++k) scale += std::fabs(direct[k]);
          scale *= pi * eta * std::pow(ra + rb, 3);
          const double e = std::fabs(got - want) / scale;
          worst = std::fmax(worst, e);
          EXPECT_LT(e, 1e-4) << "sphere " << sphere + 1 << " lambda " << lam << " s " << s << " got " << got << " want " << want;
        }
        // and the W column is zero
        double pu[6], pe[5], pc;
        pairPressureRow(pairScalarsFTS(v, s, lam, false), 1, a1, a2, eta, d, pu, pe, pc);
        EXPECT_EQ(pu[3], 0.0); EXPECT_EQ(pu[4], 0.0); EXPECT_EQ(pu[5], 0.0);
      }
  std::printf("exact pressure rows vs the direct formula: largest error %.3g (relative to the terms)\n", worst);
}

TEST(NearFieldResistance, FarFieldPressureRowsEqualAnIndependent3dEvaluationOfTheOrderingRule) {
  // farFieldFTS's pressure scalars (symmetry-reduced, axial block) against the dense 3D evaluation
  // of the same derivation, for both spheres (sphere 2 from farFieldFTS(s, 1/lambda) and -d).
  std::mt19937 rng(11);
  for (double lam : lambdas)
    for (double s : {2.0 + 1e-4, 2.1, 2.5, 4.0, 9.0})
      for (Vec3d d : {unit(0.36, -0.48, 0.8), unit(0, 0, 1)}) {
        const PairData q = randomPairData(rng);
        const double a[2] = {1, lam}, r = 0.5 * s * (1 + lam);
        const double* UW[2] = {q.uw[0], q.uw[1]};
        const double* xE[2] = {q.e[0], q.e[1]};
        double SP[2];
        farFieldPressure3D(r, d, a, UW, xE, q.c, SP);
        const double* UW2[2] = {q.uw[1], q.uw[0]};
        const double* xE2[2] = {q.e[1], q.e[0]};
        const double xC2[2] = {q.c[1], q.c[0]};
        const Vec3d md{-d.x, -d.y, -d.z};
        const double got1 = rowsPressureMoment(farFieldFTS(s, lam), 1, lam, 1, d, UW, xE, q.c);
        const double got2 = rowsPressureMoment(farFieldFTS(s, 1 / lam), lam, 1, 1, md, UW2, xE2, xC2);
        const double scale = 16.0 / 3 * pi * (1 + lam * lam * lam) * (1 + std::fabs(q.c[0]) + std::fabs(q.c[1])) * 10;
        EXPECT_NEAR(got1, SP[0], 1e-10 * scale) << "lambda " << lam << " s " << s;
        EXPECT_NEAR(got2, SP[1], 1e-10 * scale) << "lambda " << lam << " s " << s;
      }
}

TEST(NearFieldResistance, FarFieldPressureScalarsHaveTheFaxenLeadingTermsAndApproachTheExactOnes) {
  // (a) Far away the far-field scalars reduce to the hand-derived leading terms of
  // PressureMomentFunctions (pressureMomentLeadingFarField: isolated F, S or reflected source flow),
  // an independent derivation. (b) At s = 12, 24 they agree with the exact series up to higher
  // reflections, the difference shrinking with s (cf. LambdaRelationsAgreeWithTheInvertedFarFieldMobility).
  for (double lam : {0.35, 1.0, 3.0}) {
    for (int k = 0; k < pressureTabulatedCount; ++k) {
      const PressureScalar f = static_cast<PressureScalar>(k);
      const double off = f == PressureScalar::XT11 ? 1 : 0;
      double e[2];
      for (int q = 0; q < 2; ++q) {
        const double s = q == 0 ? 100 : 200;
        e[q] = std::fabs((farFieldFTS(s, lam).p1[k] - off) / (pressureMomentLeadingFarField(f, s, lam) - off) - 1);
      }
      EXPECT_LT(e[0], 0.05) << pressureScalarName(f) << " lambda " << lam;
      EXPECT_LT(e[1], e[0]) << pressureScalarName(f) << " lambda " << lam;
    }
    const TwoSpherePressureMoments P(lam, 100);
    double worst[2] = {0, 0};
    for (int q = 0; q < 2; ++q) {
      const double s = q == 0 ? 12 : 24;
      const ResistanceScalarsFTS ff = farFieldFTS(s, lam);
      for (int k = 0; k < pressureTabulatedCount; ++k) {
        const PressureScalar f = static_cast<PressureScalar>(k);
        const double off = f == PressureScalar::XT11 ? 1 : 0;
        const double de = P.value(f, s) - off, df = ff.p1[k] - off, err = std::fabs(de - df) / std::fabs(de);
        worst[q] = std::fmax(worst[q], err);
        EXPECT_GT(de * df, 0) << pressureScalarName(f) << " lambda " << lam << " s " << s;
        EXPECT_LT(err, q == 0 ? 0.25 : 0.1) << pressureScalarName(f) << " lambda " << lam << " s " << s << " exact "
                                           << de << " far field " << df;
      }
    }
    EXPECT_LT(worst[1], worst[0]) << lam;
    std::printf("lambda %.2f: pressure scalars, largest relative exact/far-field difference %.3g at s = 12, %.3g at s = 24\n",
                lam, worst[0], worst[1]);
  }
}

TEST(NearFieldResistance, NearFieldPressureRowsDecayTowardsTheCutoffAndVanishBeyond) {
  // R^nf_P = exact - far field: at s = 4 every scalar is well below its exact interaction part
  // (the isolated XT11 = 1 cancels) and ~1e-3 of its value at s = 2.1; zero beyond the cutoff.
  // The residual is the higher reflections (per scalar up to 28%: XQ11 at lambda = 4, a t^4
  // reflection off the larger sphere; ~1e-4 in absolute terms); largest vs largest <= 14%.
  const ResistanceTableView v = tables().hostView();
  for (double lam : lambdas) {
    const ResistanceScalarsFTS n4 = pairScalarsFTS(v, 4.0, lam, true), e4 = pairScalarsFTS(v, 4.0, lam, false);
    const ResistanceScalarsFTS n21 = pairScalarsFTS(v, 2.1, lam, true), z = pairScalarsFTS(v, 4.0 + 1e-9, lam, true);
    double worst = 0, worstNear = 0, maxN4 = 0, maxE4 = 0;
    for (int k = 0; k < pressureTabulatedCount; ++k) {
      EXPECT_EQ(z.p1[k], 0.0);
      const double off = k == pXT11 ? 1 : 0;
      const double vsExact = std::fabs(n4.p1[k]) / std::fabs(e4.p1[k] - off), vsNear = std::fabs(n4.p1[k]) / std::fabs(n21.p1[k]);
      worst = std::fmax(worst, vsExact);
      worstNear = std::fmax(worstNear, vsNear);
      maxN4 = std::fmax(maxN4, std::fabs(n4.p1[k]));
      maxE4 = std::fmax(maxE4, std::fabs(e4.p1[k] - off));
      EXPECT_LT(vsExact, 0.35) << pressureScalarName(PressureScalar(k)) << " lambda " << lam;
      EXPECT_LT(vsNear, 0.005) << pressureScalarName(PressureScalar(k)) << " lambda " << lam;
    }
    EXPECT_LT(maxN4 / maxE4, 0.2) << lam;  // measured <= 0.136 (lambda = 4)
    std::printf("lambda %.2f: pressure scalars at s = 4: |nf| / |exact interaction part| <= %.3g (largest/largest %.3g), "
                "|nf(4)| / |nf(2.1)| <= %.3g\n", lam, worst, maxN4 / maxE4, worstNear);
  }
}

TEST(NearFieldResistance, PressureRowsObeyTheLambdaInversionAndThePairLimits) {
  const ResistanceTableView v = tables().hostView();
  for (double lam : {2.3, 0.37, 4.0})
    for (double s : {2.01, 2.3, 3.2}) {
      // X^T_12(lambda) = X^T_12(1/lambda) (reciprocity, PressureMomentFunctions.h), exact and far field.
      const ResistanceScalarsFTS e = pairScalarsFTS(v, s, lam, false), ei = pairScalarsFTS(v, s, 1 / lam, false);
      EXPECT_NEAR(e.p1[pXT12], ei.p1[pXT12], 2e-3 * std::fabs(e.p1[pXT12]) + 1e-7) << lam << " " << s;
      EXPECT_NEAR(farFieldFTS(s, lam).p1[pXT12], farFieldFTS(s, 1 / lam).p1[pXT12], 1e-10 * std::fabs(farFieldFTS(s, lam).p1[pXT12]))
          << lam << " " << s;
    }
  // Contact limit: a rigid translation of the pair along d squeezes no gap, so S^P_1 stays bounded
  // (the 1/xi and ln(1/xi) parts of the 11 and 12 rows cancel), while the squeeze motion diverges.
  const Vec3d d = unit(0.2, 0.4, -0.9);
  for (double lam : {1.0, 2.3, 0.37}) {
    double rigid[2], squeeze[2];
    for (int q = 0; q < 2; ++q) {
      const double s = q == 0 ? 2 + 1e-4 : 2 + 1e-6;
      const ResistanceScalarsFTS c = pairScalarsFTS(v, s, lam, true);
      double pu1[6], pu2[6], pe[5], pc;
      pairPressureRow(c, 0, 1, lam, 1, d, pu1, pe, pc);
      pairPressureRow(c, 1, 1, lam, 1, d, pu2, pe, pc);
      const double along = pu1[0] * d.x + pu1[1] * d.y + pu1[2] * d.z, along2 = pu2[0] * d.x + pu2[1] * d.y + pu2[2] * d.z;
      rigid[q] = along + along2;
      squeeze[q] = along - along2;
    }
    EXPECT_GT(std::fabs(squeeze[1]), 50 * std::fabs(squeeze[0])) << lam;  // ~ 1/xi
    EXPECT_LT(std::fabs(rigid[1] - rigid[0]), 1e-3 * std::fabs(squeeze[0])) << lam;
    EXPECT_LT(std::fabs(rigid[1]), 1e-2 * std::fabs(squeeze[0])) << lam;
    std::printf("lambda %.2f: rigid-pair S^P/U at xi = 1e-4, 1e-6: %.4g, %.4g; squeeze %.4g, %.4g\n", lam, rigid[0],
                rigid[1], squeeze[0], squeeze[1]);
  }
  // Isolated pair beyond the cutoff: all rows zero; far apart the far-field scalars are the
  // isolated sphere's (X^T_11 -> 1, the others -> 0).
  const ResistanceScalarsFTS f = farFieldFTS(1e4, 2.0);
  for (int k = 0; k < pressureTabulatedCount; ++k) EXPECT_NEAR(f.p1[k], k == pXT11 ? 1.0 : 0.0, 1e-7) << k;
}

TEST(NearFieldResistance, RejectsBadInput) {
  System system{System::Parameters{1, 0, "warning"}};
  ParticleData p(system, 2);
  p.setPositions({{0, 0, 0}, {2.5, 0, 0}});
  p.setRadii({1, 1});
  NearFieldResistance R(p);
  try {
    R.assemble(Box::periodic(30), -1);
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("viscosity = -1"), std::string::npos) << e.what();
  }
  ParticleData q(system, 2);
  q.setPositions({{0, 0, 0}, {20, 0, 0}});
  q.setRadii({1, 9});
  NearFieldResistance Rq(q);
  EXPECT_THROW(Rq.assemble(Box::periodic(100), 1), InvalidArgument);
  NearFieldResistance fresh(p);
  std::vector<double> x(12);
  EXPECT_THROW(fresh.apply(x.data(), nullptr, x.data(), nullptr), InvalidArgument);
}
