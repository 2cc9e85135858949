// Near-field Brownian force (Interactor/seasd/NearFieldBrownianForce.h; SEASD Eqs. (69)-(70)):
// the Jacobi eigensolver against Eigen, the pair's 12x12 block against the assembled R^nf, the
// spectrum of R_p over s in (2, 4] and size ratios 1..4 (positive semidefiniteness), the
// fluctuation-dissipation covariance (2kT/dt) R^nf_FU from sampled forces (free space and
// periodic, polydisperse), zero force without pairs, independence of the storage order, bad input.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "ErrorTesting.h"
#include "Interactor/lubrication/NearFieldResistance.h"
#include "Interactor/seasd/NearFieldBrownianForce.h"
#include "core/Box.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "LubricationTesting.h"
#include "utils/Error.h"

using namespace stokesian;
using namespace stokesian::lubrication;

namespace {

const ResistanceTables& tables() { return stokesian::testing::defaultTables(); }

Eigen::MatrixXd toEigen(const double R[12][12]) {
  Eigen::MatrixXd M(12, 12);
  for (int a = 0; a < 12; ++a)
    for (int b = 0; b < 12; ++b) M(a, b) = R[a][b];
  return M;
}

Vec3d unitVector(double theta, double phi) {
  return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

// Eigenvalues (ascending), the eigenvector matrix V and the sweeps of symmetricEigenJacobi.
struct JacobiResult {
  Eigen::VectorXd lambda;
  Eigen::MatrixXd V;
  int sweeps;
};
JacobiResult jacobi(const Eigen::MatrixXd& A) {
  const int n = int(A.rows());
  std::vector<double> a(n * n), v(n * n), lambda(n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a[i * n + j] = A(i, j);
  JacobiResult out;
  out.sweeps = symmetricEigenJacobi(a.data(), n, v.data(), lambda.data());
  out.lambda = Eigen::Map<Eigen::VectorXd>(lambda.data(), n);
  out.V = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(v.data(), n, n);
  return out;
}

TEST(NearFieldBrownianForce, JacobiEigenSolverMatchesEigen) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  std::vector<Eigen::MatrixXd> cases;
  for (int n : {1, 2, 5, 12}) {  // random symmetric (indefinite)
    Eigen::MatrixXd B(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) B(i, j) = g(rng);
    cases.push_back(B + B.transpose());
  }
  {  // 12 x 12 with degenerate eigenvalues and a spread of 1e12 (like a near-contact R_p)
    Eigen::MatrixXd Q = Eigen::MatrixXd::Random(12, 12).householderQr().householderQ();
    Eigen::VectorXd d(12);
    d << 1e6, 1e6, 3, 3, 3, 1, 1e-6, 1e-6, -2, 0, 0, 5;
    cases.push_back(Q * d.asDiagonal() * Q.transpose());
  }
  cases.push_back(Eigen::MatrixXd::Identity(12, 12));  // already diagonal: no sweep
  for (const Eigen::MatrixXd& A : cases) {
    const int n = int(A.rows());
    const JacobiResult r = jacobi(A);
    ASSERT_GE(r.sweeps, 0) << "n = " << n;
    EXPECT_LE(r.sweeps, 10);
    Eigen::VectorXd sorted = r.lambda;
    std::sort(sorted.data(), sorted.data() + n);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> reference(A);
    const double scale = A.norm();
    EXPECT_LT((sorted - reference.eigenvalues()).cwiseAbs().maxCoeff(), 1e-13 * scale) << "n = " << n;
    EXPECT_LT((r.V.transpose() * r.V - Eigen::MatrixXd::Identity(n, n)).cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT((r.V * r.lambda.asDiagonal() * r.V.transpose() - A).cwiseAbs().maxCoeff(), 1e-13 * scale);
  }
}

// The pair noise's factor is the principal square root: L psi for the 12 unit vectors psi gives
// the columns of L = V sqrt(Lambda^+) V^T, symmetric with L L^T = R^+ (R with its negative
// eigenvalues clipped), and the extreme eigenvalues are reported before clipping.
TEST(NearFieldBrownianForce, PairNoiseIsThePrincipalSquareRoot) {
  Eigen::MatrixXd Q = Eigen::MatrixXd::Random(12, 12).householderQr().householderQ();
  Eigen::VectorXd d(12);
  d << 4, 4, 1, 1, 1, 0.5, 0.25, 2, 3, 7, -0.3, 1e-3;
  const Eigen::MatrixXd A = Q * d.asDiagonal() * Q.transpose();
  double R[12][12];
  for (int a = 0; a < 12; ++a)
    for (int b = 0; b < 12; ++b) R[a][b] = A(a, b);
  Eigen::MatrixXd L(12, 12);
  PairNoise noise{};
  for (int c = 0; c < 12; ++c) {
    double psi[12] = {};
    psi[c] = 1;
    noise = pairBrownianNoise(R, psi);
    for (int a = 0; a < 12; ++a) L(a, c) = noise.value[a];
  }
  const Eigen::MatrixXd clipped = Q * d.cwiseMax(0.0).asDiagonal() * Q.transpose();
  EXPECT_LT((L - L.transpose()).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_LT((L * L.transpose() - clipped).cwiseAbs().maxCoeff(), 1e-13);
  EXPECT_NEAR(noise.smallestEigenvalue, -0.3, 1e-13);
  EXPECT_NEAR(noise.largestEigenvalue, 7, 1e-13);
}

// Dense R^nf_FU (6N x 6N, rows [F T] and columns [U W] per particle in storage order) from the
// assembled matrix.
Eigen::MatrixXd denseForceVelocity(const NearFieldResistance& nearField) {
  const NearFieldMatrixHost h = nearField.toHost();
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(6 * h.n, 6 * h.n);
  for (int i = 0; i < h.n; ++i)
    for (int k = h.rowStart[i]; k < h.rowStart[i + 1]; ++k)
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b) D(6 * i + a, 6 * h.column[k] + b) = h.fu[k * 36 + 6 * a + b];
  return D;
}

// pairForceTorqueResistance reproduces what the assembly adds for a pair: for two spheres alone,
// R^nf_FU is R_p itself (rows and columns [F1 T1 F2 T2]).
TEST(NearFieldBrownianForce, PairBlockIsTheAssembledPairContribution) {
  System system;
  const double eta = 0.7, a1 = 1.3, a2 = 0.5;
  ParticleData particles(system, 2);
  particles.setRadii({real(a1), real(a2)});
  NearFieldResistance nearField(particles);
  for (const double s : {2.003, 2.3, 3.1, 3.95}) {
    const double r = 0.5 * s * (a1 + a2);
    const Vec3d d = unitVector(0.7, 2.1);
    particles.setPositions({{0.1f, -0.2f, 0.3f}, {real(0.1 + r * d.x), real(-0.2 + r * d.y), real(0.3 + r * d.z)}});
    nearField.assemble(Box::open(), eta);
    const Eigen::MatrixXd assembled = denseForceVelocity(nearField);
    // s, d and radii from the stored (real) values with NearFieldGeometry's arithmetic (near
    // contact, R_p's 1/xi magnifies any other rounding).
    const std::vector<Real3> x = particles.getPositions();
    const Real3 x12 = x[1] - x[0];
    const Vec3d rv{x12.x, x12.y, x12.z};
    const double rs = std::sqrt(dotd(rv, rv)), b1 = real(a1), b2 = real(a2);
    double R[12][12];
    pairForceTorqueResistance(tables().hostView(), true, 2 * rs / (b1 + b2), b1, b2, eta,
                              {rv.x / rs, rv.y / rs, rv.z / rs}, R);
    const Eigen::MatrixXd pair = toEigen(R);
    EXPECT_LT((pair - assembled).cwiseAbs().maxCoeff(), 1e-12 * assembled.cwiseAbs().maxCoeff()) << "s = " << s;
  }
}

// Positive semidefiniteness of R_p with the default tables, over s in (2, 4] and size ratios
// 1..8 (the tables' range; lambda and 1/lambda, i.e. the larger sphere first or second: the
// ratio lambda_min/lambda_max depends on which radius is the unit, since forces and torques scale
// differently), several orientations. The finding is stated in NearFieldBrownianForce.h.
TEST(NearFieldBrownianForce, PairResistanceIsPositiveDefinite) {
  std::vector<double> sValues;
  for (double xi = 1e-6; xi < 0.1; xi *= 2) sValues.push_back(2 + xi);
  for (double s = 2.1; s < 4; s += 0.01) sValues.push_back(s);
  sValues.push_back(4);
  for (const double aSecond :
       {1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 1 / 1.5, 1 / 2.0, 1 / 3.0, 1 / 4.0, 1 / 6.0, 1 / 8.0}) {
    double worstRatio = 1, worstS = 0, ratioAtCutoff = 0;
    for (const double s : sValues)
      for (const Vec3d d : {unitVector(0, 0), unitVector(1.1, 0.4), unitVector(2.5, 4)}) {
        double R[12][12];
        pairForceTorqueResistance(tables().hostView(), true, s, 1.0, aSecond, 1.0, d, R);
        const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(toEigen(R)).eigenvalues();
        const double ratio = ev(0) / ev(11);
        if (ratio < worstRatio) worstRatio = ratio, worstS = s;
        if (s == 4) ratioAtCutoff = ratio;
      }
    std::printf("a2/a1 = %.3f: min lambda_min/lambda_max = %.2e (s = %.6f), %.2e at s = 4\n", aSecond, worstRatio,
                worstS, ratioAtCutoff);
    // Far above Eigen's rounding (~1e-16): positive definite, not marginally.
    EXPECT_GT(worstRatio, 1e-11) << "a2/a1 = " << aSecond;
  }
}

// With the bare near-contact forms of SEASD (ResistanceTables blendNearContact = false) R_p is
// indefinite just below the join s = 2.1 (from s ~ 2.05 at a2/a1 = 1, ~ 2.015 at 4): such a pair
// is clipped, counted, and its lambda_min/lambda_max reported.
TEST(NearFieldBrownianForce, ClippedPairsAreCounted) {
  System system;
  ParticleData particles(system, 3);
  const double a1 = 1, a2 = 4, s = 2.08, r = 0.5 * s * (a1 + a2);
  particles.setRadii({real(a1), real(a2), 1.0f});
  particles.setPositions({{0, 0, 0}, {real(r), 0, 0}, {0, 30, 0}});
  NearFieldResistance::Parameters parameters;
  parameters.tables.blendNearContact = false;
  NearFieldResistance nearField(particles, parameters);
  nearField.assemble(Box::open(), 1.0);
  NearFieldBrownianForce brownian(particles);
  DeviceBuffer<Real3> force(3), torque(3);
  brownian.compute(nearField, 3, 4, 1.0, force, torque);
  const NearFieldBrownianForce::Statistics statistics = brownian.lastStatistics();
  EXPECT_EQ(statistics.pairs, 1);
  EXPECT_EQ(statistics.clippedPairs, 1);
  double R[12][12];
  const double rStored = double(real(r));
  pairForceTorqueResistance(nearField.tables().hostView(), true, 2 * rStored / (a1 + a2), a1, a2, 1.0, {1, 0, 0}, R);
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(toEigen(R)).eigenvalues();
  ASSERT_LT(ev(0), 0);
  EXPECT_NEAR(statistics.mostNegativeEigenvalueRatio, ev(0) / ev(11), 1e-12);
  std::printf("bare near-contact forms, a2/a1 = 4, s = 2.08: lambda_min/lambda_max = %.3e\n",
              statistics.mostNegativeEigenvalueRatio);
}

// The standardised deviations of the sample second moments C (of K zero-mean draws) from the
// expected covariance S: z_ab = (C_ab - S_ab) / sqrt((S_aa S_bb + S_ab^2)/K) (the standard error
// of a Gaussian's sample product moment), max over a <= b. Entries with zero standard error (a
// particle without pairs) must be exactly zero in both.
double maxStandardisedDeviation(const Eigen::MatrixXd& C, const Eigen::MatrixXd& S, int K) {
  double worst = 0;
  for (int a = 0; a < C.rows(); ++a)
    for (int b = a; b < C.cols(); ++b) {
      const double error = std::sqrt((S(a, a) * S(b, b) + S(a, b) * S(a, b)) / K);
      if (error == 0) {
        EXPECT_EQ(C(a, b), 0.0);
        EXPECT_EQ(S(a, b), 0.0);
        continue;
      }
      worst = std::max(worst, std::abs(C(a, b) - S(a, b)) / error);
    }
  return worst;
}

struct Configuration {
  Box box;
  std::vector<real> radius;
  std::vector<Real3> position;
  // Appends a sphere of radius a at gap s = 2r/(a_k + a) from sphere k in direction d (wrapped
  // into [0, L) on periodic axes).
  void attach(int k, double a, double s, Vec3d d) {
    const double r = 0.5 * s * (radius[k] + a);
    double x[3] = {position[k].x + r * d.x, position[k].y + r * d.y, position[k].z + r * d.z};
    const Real3 L = box.lengths();
    const double length[3] = {L.x, L.y, L.z};
    for (int c = 0; c < 3; ++c)
      if (box.isPeriodic(c)) x[c] -= length[c] * std::floor(x[c] / length[c]);
    radius.push_back(real(a));
    position.push_back({real(x[0]), real(x[1]), real(x[2])});
  }
  // Pairs with s <= 4 (minimum image), after checking that no two spheres overlap.
  int pairsWithinCutoff() const {
    int count = 0;
    for (std::size_t i = 0; i < radius.size(); ++i)
      for (std::size_t j = i + 1; j < radius.size(); ++j) {
        const Real3 r = box.minimumImage(position[i] - position[j]);
        const double s = 2 * std::sqrt(double(r.x) * r.x + double(r.y) * r.y + double(r.z) * r.z) /
                         (double(radius[i]) + radius[j]);
        EXPECT_GT(s, 2) << "spheres " << i << " and " << j;
        if (s <= 4) ++count;
      }
    return count;
  }
};

// Free space, four spheres (size ratio 4): gaps 2.01 and 2.3 at the first sphere, 3.4 and more
// further out.
Configuration freeSpaceCluster() {
  Configuration c{Box::open(), {1.0f}, {{0.2f, -0.1f, 0.4f}}};
  c.attach(0, 2.0, 2.01, unitVector(1.2, 0.3));
  c.attach(0, 0.5, 2.3, unitVector(2.0, 3.5));
  c.attach(1, 1.5, 3.4, unitVector(0.4, 1.9));
  return c;
}

// Periodic box, five spheres (size ratio 2), five pairs: gaps 2.02 (across the x and z faces),
// 2.05, 2.5, 3.09 and 3.8 (across the y face).
Configuration periodicCluster() {
  Configuration c{Box::periodic(24), {1.0f}, {{23.5f, 0.3f, 23.9f}}};
  c.attach(0, 1.2, 2.02, unitVector(1.4, 0.2));
  c.attach(1, 0.6, 2.5, unitVector(0.9, 1.3));
  c.attach(0, 0.8, 3.8, unitVector(2.2, 4.0));
  c.attach(2, 1.0, 2.05, unitVector(1.0, 2.6));
  return c;
}

// FDT (SEASD Eq. (70)): the sample covariance of K draws (steps 0..K-1) against (2kT/dt) R^nf_FU
// of the assembled matrix. With 6N(6N+1)/2 <= 465 entries each z ~ N(0, 1), max z < 5 fails with
// probability < 465 * 5.7e-7 ~ 3e-4 (Bonferroni; the seed is fixed, so the test is deterministic).
// An amplitude off by 10% shifts the diagonal z by ~0.12 sqrt(K) ~ 8 at K = 4000: the same
// samples must fail against that covariance.
void expectFluctuationDissipation(const Configuration& c, const char* name) {
  System system;
  const int n = int(c.radius.size());
  ParticleData particles(system, n);
  particles.setRadii(c.radius);
  particles.setPositions(c.position);
  NearFieldResistance nearField(particles);
  nearField.assemble(c.box, 0.8);
  NearFieldBrownianForce brownian(particles);
  DeviceBuffer<Real3> force(n), torque(n);
  const double kT = 1.3, dt = 0.01, amplitude = std::sqrt(2 * kT / dt);
  const int K = 4000;
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(6 * n, 6 * n);
  Eigen::VectorXd x(6 * n);
  for (int step = 0; step < K; ++step) {
    brownian.compute(nearField, 2024, std::uint64_t(step), amplitude, force, torque);
    const std::vector<Real3> f = force.toHost(), t = torque.toHost();
    for (int i = 0; i < n; ++i) {
      const double v[6] = {f[i].x, f[i].y, f[i].z, t[i].x, t[i].y, t[i].z};
      for (int a = 0; a < 6; ++a) x(6 * i + a) = v[a];
    }
    C.selfadjointView<Eigen::Lower>().rankUpdate(x);
  }
  C = C.selfadjointView<Eigen::Lower>();
  C /= K;
  const NearFieldBrownianForce::Statistics statistics = brownian.lastStatistics();
  EXPECT_EQ(statistics.pairs, c.pairsWithinCutoff()) << name;
  EXPECT_EQ(statistics.clippedPairs, 0) << name;
  EXPECT_EQ(statistics.mostNegativeEigenvalueRatio, 0.0) << name;
  const Eigen::MatrixXd expected = amplitude * amplitude * denseForceVelocity(nearField);
  const double z = maxStandardisedDeviation(C, expected, K);
  const double zAmplitudeOff = maxStandardisedDeviation(C, 1.21 * expected, K);
  std::printf("%s: %d pairs, max z = %.2f (%.1f against an amplitude 10%% too large)\n", name, int(statistics.pairs), z,
              zAmplitudeOff);
  EXPECT_LT(z, 5) << name;
  EXPECT_GT(zAmplitudeOff, 5) << name;
}

TEST(NearFieldBrownianForce, CovarianceIsTheNearFieldResistanceInFreeSpace) {
  expectFluctuationDissipation(freeSpaceCluster(), "free space");
}

TEST(NearFieldBrownianForce, CovarianceIsTheNearFieldResistanceInAPeriodicBox) {
  expectFluctuationDissipation(periodicCluster(), "periodic");
}

// No pair within the cutoff (s = 4.05 and more): the outputs are overwritten with zeros.
TEST(NearFieldBrownianForce, ZeroWithoutPairs) {
  Configuration c{Box::open(), {1.0f}, {{0, 0, 0}}};
  c.attach(0, 2.0, 4.05, unitVector(0.5, 0.5));
  c.attach(0, 1.0, 4.3, unitVector(2.5, 3.0));
  ASSERT_EQ(c.pairsWithinCutoff(), 0);
  System system;
  ParticleData particles(system, 3);
  particles.setRadii(c.radius);
  particles.setPositions(c.position);
  NearFieldResistance nearField(particles);
  nearField.assemble(c.box, 1.0);
  NearFieldBrownianForce brownian(particles);
  DeviceBuffer<Real3> force(std::vector<Real3>(3, Real3{1, 2, 3})), torque(std::vector<Real3>(3, Real3{4, 5, 6}));
  brownian.compute(nearField, 1, 2, 10.0, force, torque);
  for (const std::vector<Real3>& v : {force.toHost(), torque.toHost()})
    for (const Real3& f : v) {
      EXPECT_EQ(f.x, 0);
      EXPECT_EQ(f.y, 0);
      EXPECT_EQ(f.z, 0);
    }
  EXPECT_EQ(brownian.lastStatistics().pairs, 0);
}

// The noise is keyed by particle ids: after sortByCell (a different storage order) and a new
// assembly, every particle gets the same force and torque, to the rounding of the pair sums'
// order; another step gives other forces.
TEST(NearFieldBrownianForce, IndependentOfStorageOrder) {
  const Configuration c = periodicCluster();
  const int n = int(c.radius.size());
  System system;
  ParticleData particles(system, n);
  particles.setRadii(c.radius);
  particles.setPositions(c.position);
  NearFieldResistance nearField(particles);
  NearFieldBrownianForce brownian(particles);
  DeviceBuffer<Real3> force(n), torque(n);
  // Force and torque per id of one draw.
  auto draw = [&](std::uint64_t step) {
    nearField.assemble(c.box, 1.0);
    brownian.compute(nearField, 77, step, 3.0, force, torque);
    const std::vector<Real3> f = force.toHost(), t = torque.toHost();
    const std::vector<int> id = particles.ids().toHost();
    std::vector<double> byId(6 * n);
    for (int i = 0; i < n; ++i) {
      const double v[6] = {f[i].x, f[i].y, f[i].z, t[i].x, t[i].y, t[i].z};
      for (int a = 0; a < 6; ++a) byId[6 * id[i] + a] = v[a];
    }
    return byId;
  };
  const std::vector<double> before = draw(5);
  particles.sortByCell(c.box, 3);
  const std::vector<int> id = particles.ids().toHost();
  bool permuted = false;
  for (int i = 0; i < n; ++i) permuted = permuted || id[i] != i;
  ASSERT_TRUE(permuted) << "sortByCell kept the storage order: the test would not test anything";
  const std::vector<double> after = draw(5), otherStep = draw(6);
  double scale = 0, difference = 0, stepDifference = 0;
  for (int k = 0; k < 6 * n; ++k) {
    scale = std::max(scale, std::abs(before[k]));
    difference = std::max(difference, std::abs(after[k] - before[k]));
    stepDifference = std::max(stepDifference, std::abs(otherStep[k] - before[k]));
  }
  EXPECT_GT(scale, 0);
  EXPECT_LE(difference, 1e-6 * scale);
  EXPECT_GT(stepDifference, 0.1 * scale);
}

TEST(NearFieldBrownianForce, BadInputNamesTheProblem) {
  using stokesian::testing::messageOf;
  const Configuration c = freeSpaceCluster();
  const int n = int(c.radius.size());
  System system;
  ParticleData particles(system, n);
  particles.setRadii(c.radius);
  particles.setPositions(c.position);
  NearFieldResistance nearField(particles);
  NearFieldBrownianForce brownian(particles);
  DeviceBuffer<Real3> force(n), torque(n), shortBuffer(n - 1);
  EXPECT_NE(messageOf([&] { brownian.compute(nearField, 1, 0, 1.0, force, torque); }).find("not assembled"),
            std::string::npos);
  nearField.assemble(c.box, 1.0);
  EXPECT_NE(messageOf([&] { brownian.compute(nearField, 1, 0, 1.0, shortBuffer, torque); }).find("force has 3"),
            std::string::npos);
  EXPECT_NE(messageOf([&] { brownian.compute(nearField, 1, 0, 1.0, force, shortBuffer); }).find("torque has 3"),
            std::string::npos);
  EXPECT_NE(messageOf([&] { brownian.compute(nearField, 1, 0, -1.0, force, torque); }).find("amplitude = -1"),
            std::string::npos);
  // A near field of other particles, and one assembled before a change of storage order.
  ParticleData others(system, n);
  others.setRadii(c.radius);
  others.setPositions(c.position);
  NearFieldResistance othersNearField(others);
  othersNearField.assemble(c.box, 1.0);
  EXPECT_NE(messageOf([&] { brownian.compute(othersNearField, 1, 0, 1.0, force, torque); }).find("other particles"),
            std::string::npos);
  particles.sortByCell(c.box, 2);
  EXPECT_NE(messageOf([&] { brownian.compute(nearField, 1, 0, 1.0, force, torque); }).find("not assembled"),
            std::string::npos);
  nearField.assemble(c.box, 1.0);
  EXPECT_NO_THROW(brownian.compute(nearField, 1, 0, 1.0, force, torque));
}

}  // namespace
