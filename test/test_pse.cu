// PSEMobility (Fiore et al., J. Chem. Phys. 146, 124116 (2017)): the deterministic product M·F
//  * the real-space functions F, G (App. A) against the guide's oracle values and the closed forms;
//  * M·F on random configurations with overlapping pairs against the double-precision periodic RPY
//    Ewald sum (test/reference/PeriodicRPYEwald.h), for several tolerances, cubic and sheared boxes;
//  * independence of the splitting parameter ξ;
//  * the single-sphere periodic self-mobility against the reference and Hasimoto's expansion;
//  * bad input (unequal radii, tolerance out of range, non-periodic box, too small ξ);
//  * the Brownian sample: covariance of sampleWaveSpace / sampleRealSpace / sampleSqrtMobility
//    against M^(w), M^(r), M assembled from the products (fluctuation–dissipation).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "ErrorTesting.h"
#include "Interactor/PSEMobility.h"
#include "reference/PeriodicRPYEwald.h"
#include "stokesian.h"

using namespace stokesian;
namespace ref = stokesian::reference;

namespace {

struct Configuration {
  std::vector<Real3> x, F;
};

// n random spheres of radius 1 in `box` (fractional coordinates uniform), the first `pairs`
// particles placed in overlapping pairs (distance 0.3a .. 1.9a) and one pair nearly coincident.
Configuration randomConfiguration(const Box& box, int n, int pairs, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.5, 0.5), g(-1, 1), d(0.3, 1.9);
  Configuration c;
  for (int i = 0; i < n; ++i) {
    Real3 r = box.fromFractional({real(u(rng)), real(u(rng)), real(u(rng))});
    if (i % 2 == 1 && i < 2 * pairs) {
      double e[3] = {g(rng), g(rng), g(rng)};
      const double l = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
      const double s = (i == 1 ? 0.02 : d(rng)) / l;
      r = c.x[i - 1] + Real3{real(s * e[0]), real(s * e[1]), real(s * e[2])};
      Int3 image{0, 0, 0};
      r = box.wrap(r, image);
    }
    c.x.push_back(r);
    c.F.push_back({real(g(rng)), real(g(rng)), real(g(rng))});
  }
  return c;
}

std::vector<ref::Vec3> referenceVelocities(const Box& box, const Configuration& c, double eta) {
  ref::PeriodicRPYEwald::Parameters p = ref::PeriodicRPYEwald::box(box);
  p.viscosity = eta;
  const ref::PeriodicRPYEwald ewald(p);
  std::vector<ref::Vec3> x, F;
  for (std::size_t i = 0; i < c.x.size(); ++i) {
    x.push_back({c.x[i].x, c.x[i].y, c.x[i].z});
    F.push_back({c.F[i].x, c.F[i].y, c.F[i].z});
  }
  return ewald.apply(x, std::vector<double>(x.size(), 1.0), F);
}

struct PseRun {
  System system{System::Parameters{7, 0, "warning"}};
  std::vector<Real3> U;
  PSEMobility::Chosen chosen;
  PseRun(const Box& box, const Configuration& c, PSEMobility::Parameters p, double eta = 1, real radius = 1) {
    ParticleData particles(system, int(c.x.size()));
    particles.setPositions(c.x);
    particles.setRadii(radius);
    SimulationState state;
    state.box = box;
    state.viscosity = real(eta);
    PSEMobility mobility(p);
    mobility.setConfiguration(particles, state);
    DeviceBuffer<Real3> forces(c.F), velocities;
    mobility.apply(forces, nullptr, velocities, nullptr);
    U = velocities.toHost();  // storage order = id order (never sorted)
    chosen = mobility.chosen();
  }
};

double relativeError(const std::vector<Real3>& U, const std::vector<ref::Vec3>& want) {
  double e = 0, w = 0;
  for (std::size_t i = 0; i < U.size(); ++i) {
    const double d[3] = {U[i].x - want[i].x, U[i].y - want[i].y, U[i].z - want[i].z};
    e += d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    w += ref::dot(want[i], want[i]);
  }
  return std::sqrt(e / w);
}
double relativeDifference(const std::vector<Real3>& U, const std::vector<Real3>& V) {
  std::vector<ref::Vec3> v;
  for (const Real3& x : V) v.push_back({x.x, x.y, x.z});
  return relativeError(U, v);
}

void describe(const char* what, double tolerance, const PSEMobility::Chosen& c, double error) {
  std::printf("[ PSE      ] %s tol %.0e: xi a = %.3f r_c = %.3f grid %dx%dx%d P %dx%dx%d eta_SE %.3f -> error %.3e\n",
              what, tolerance, c.xi * c.radius, c.rCut, c.grid.x, c.grid.y, c.grid.z, c.support.x, c.support.y,
              c.support.z, c.etaSE, error);
}

using stokesian::testing::messageOf;

}  // namespace

// ---- App. A -----------------------------------------------------------------------------------

TEST(PSEMobility, RealSpaceFunctionsMatchTheGuideOracles) {
  struct Oracle {
    double xi, r, F, G;
  };
  const Oracle oracles[] = {{0.5, 0.5, 2.1320185172e-01, 2.5103041875e-01}, {0.5, 1.0, 1.2319096951e-01, 1.8340938010e-01},
                            {0.5, 2.0, -4.5211724332e-03, 8.2957123284e-02}, {0.5, 3.0, -2.9183443983e-02, 2.1301174770e-02},
                            {0.5, 4.0, -1.0529369871e-02, 3.6765462777e-03}, {1.0, 1.0, 1.1194798144e-02, 3.4142988664e-02},
                            {1.0, 2.5, -9.4301697941e-03, 3.9410689997e-03}};
  for (const Oracle& o : oracles) {
    double F, G;
    PSEMobility::realSpaceFunctions(o.r, 1, o.xi, F, G);
    EXPECT_NEAR(F, o.F, 1e-10) << "xi " << o.xi << " r " << o.r;
    EXPECT_NEAR(G, o.G, 1e-10) << "xi " << o.xi << " r " << o.r;
  }
  EXPECT_NEAR(PSEMobility::selfTerm(1, 0.3), 0.538283798894, 1e-11);
  EXPECT_NEAR(PSEMobility::selfTerm(1, 0.5), 0.335617124469, 1e-11);
  EXPECT_NEAR(PSEMobility::selfTerm(1, 2.0), 0.070523705424, 1e-11);
}

// The small-r branch (RPY minus the wave part by quadrature) against the closed form where the
// latter is still accurate (r ≥ 0.1a), and its limit r → 0 against (A4).
TEST(PSEMobility, RealSpaceSmallDistanceBranchIsConsistent) {
  for (double xi : {0.3, 0.5, 1.0, 2.0})
    for (double r : {0.0999, 0.09, 0.07, 0.1, 0.3}) {
      double F, G, Fc, Gc;
      PSEMobility::realSpaceFunctions(r, 1, xi, F, G);
      ref::PeriodicRPYEwald::pseRealSpace(r, 1, xi, Fc, Gc);
      EXPECT_NEAR(F, Fc, 1e-9) << "xi " << xi << " r " << r;
      EXPECT_NEAR(G, Gc, 1e-9) << "xi " << xi << " r " << r;
    }
  for (double xi : {0.3, 1.0}) {
    double F, G;
    PSEMobility::realSpaceFunctions(1e-7, 1, xi, F, G);
    EXPECT_NEAR(F, PSEMobility::selfTerm(1, xi), 1e-6);
    EXPECT_NEAR(G, PSEMobility::selfTerm(1, xi), 1e-6);
  }
}

TEST(PSEMobility, FftFriendlySizes) {
  EXPECT_EQ(PSEMobility::fftFriendlySize(1), 1);
  EXPECT_EQ(PSEMobility::fftFriendlySize(11), 12);
  EXPECT_EQ(PSEMobility::fftFriendlySize(13), 14);
  EXPECT_EQ(PSEMobility::fftFriendlySize(97), 98);
  EXPECT_EQ(PSEMobility::fftFriendlySize(121), 125);
}

// ---- M·F against the Ewald reference ------------------------------------------------------------

TEST(PSEMobility, MatchesTheEwaldReferenceWithinTolerance) {
  const Box box = Box::periodic(16);
  const Configuration c = randomConfiguration(box, 120, 20, 11);
  const double eta = 1.3;
  const std::vector<ref::Vec3> want = referenceVelocities(box, c, eta);
  // 1e-4 holds in float too: the float round-off of the sums is ~1e-6. Double builds also reach
  // 1e-5 and 1e-6 (measured 3.5e-6 and 6.4e-7).
  std::vector<double> tolerances{1e-2, 1e-3, 1e-4};
  if (sizeof(real) == 8) tolerances.insert(tolerances.end(), {1e-5, 1e-6});
  for (double tol : tolerances) {
    PSEMobility::Parameters p;
    p.tolerance = tol;
    const PseRun run(box, c, p, eta);
    const double error = relativeError(run.U, want);
    describe("cubic L=16a N=120", tol, run.chosen, error);
    EXPECT_LT(error, tol) << "tolerance " << tol;
  }
}

// The error must not grow with ξa at a fixed tolerance: Sec. II C's r_c = √(-ln ε)/ξ did (2.2e-4
// at ε = 1e-5, ξa = 1), the tail-integral cutoff does not (realSpaceCutoff).
TEST(PSEMobility, ToleranceHoldsAtLargeSplittingParameters) {
  const Box box = Box::periodic(16);
  const Configuration c = randomConfiguration(box, 120, 20, 11);
  const std::vector<ref::Vec3> want = referenceVelocities(box, c, 1);
  const double tol = sizeof(real) == 8 ? 1e-5 : 1e-4;
  for (double xi : {0.7, 1.0, 1.4}) {
    PSEMobility::Parameters p;
    p.tolerance = tol;
    p.xi = xi;
    const PseRun run(box, c, p);
    const double error = relativeError(run.U, want);
    describe("cubic L=16a N=120, explicit xi", tol, run.chosen, error);
    EXPECT_LT(error, tol) << "xi a = " << xi;
  }
}

TEST(PSEMobility, ShearedBoxMatchesTheEwaldReference) {
  for (double strain : {0.25, -0.5}) {
    const Box box = Box::periodic(14, 15, 13).sheared(real(strain));
    const Configuration c = randomConfiguration(box, 80, 10, 5);
    const std::vector<ref::Vec3> want = referenceVelocities(box, c, 1);
    for (double tol : {1e-2, 1e-3}) {
      PSEMobility::Parameters p;
      p.tolerance = tol;
      const PseRun run(box, c, p);
      const double error = relativeError(run.U, want);
      describe(strain > 0 ? "sheared +0.25" : "sheared -0.5", tol, run.chosen, error);
      EXPECT_LT(error, tol) << "strain " << strain << " tolerance " << tol;
    }
  }
}

// One PSEMobility reused as the strain changes (as in a sheared run): setConfiguration keeps the
// grid and table and must pick up the new lattice.
TEST(PSEMobility, FollowsAChangingStrain) {
  const Box base = Box::periodic(14, 15, 13);
  const Configuration c = randomConfiguration(base, 60, 8, 21);
  System system{System::Parameters{7, 0, "warning"}};
  ParticleData particles(system, int(c.x.size()));
  particles.setPositions(c.x);
  particles.setRadii(1);
  PSEMobility::Parameters p;
  p.tolerance = 1e-3;
  PSEMobility mobility(p);
  SimulationState state;
  for (double strain : {0.0, 0.1, 0.45}) {
    state.box = base.sheared(real(strain));
    mobility.setConfiguration(particles, state);
    DeviceBuffer<Real3> forces(c.F), velocities;
    mobility.apply(forces, nullptr, velocities, nullptr);
    const double error = relativeError(velocities.toHost(), referenceVelocities(state.box, c, 1));
    std::printf("[ PSE      ] strain %.2f reused mobility: error %.3e\n", strain, error);
    EXPECT_LT(error, p.tolerance) << "strain " << strain;
  }
}

TEST(PSEMobility, IndependentOfTheSplittingParameter) {
  const Box box = Box::periodic(16);
  const Configuration c = randomConfiguration(box, 100, 15, 3);
  const double tol = 1e-3;
  std::vector<std::vector<Real3>> results;
  for (double xi : {0.5, 0.8}) {
    PSEMobility::Parameters p;
    p.tolerance = tol;
    p.xi = xi;
    const PseRun run(box, c, p);
    EXPECT_NEAR(run.chosen.xi, xi, 1e-12);
    results.push_back(run.U);
  }
  for (std::size_t k = 1; k < results.size(); ++k) {
    const double d = relativeDifference(results[k], results[0]);
    std::printf("[ PSE      ] xi-independence, tol %.0e: relative difference %.3e\n", tol, d);
    EXPECT_LT(d, 2 * tol);
  }
}

// Automatic ξ (Parameters::xi == 0): the minimum of the cost model over ξa in [0.1, 2] among the ξ
// whose r_c + skin fits half the box. Its cost must not exceed the cost at any explicit ξ that fits
// (costReal/costWave are filled for explicit ξ too), it must fit, and an explicit ξ overrides. In
// the dilute L = 24a box (N = 40) the real-space term is cheap, so the optimum sits at the smallest
// fitting ξ; at φ ≈ 0.31 (N = 300 in L = 16a) the real-space term pushes ξ above it.
TEST(PSEMobility, AutomaticSplittingParameterMinimisesTheCostModel) {
  for (int variant = 0; variant < 2; ++variant) {
    const double L = variant == 0 ? 24 : 16;
    const int N = variant == 0 ? 40 : 300;
    const Box box = Box::periodic(real(L));
    Configuration c;
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> u(-L / 2, L / 2);
    for (int i = 0; i < N; ++i) {
      c.x.push_back({real(u(gen)), real(u(gen)), real(u(gen))});
      c.F.push_back({1, 0, 0});
    }
    System system{System::Parameters{7, 0, "warning"}};
    ParticleData particles(system, N);
    particles.setPositions(c.x);
    particles.setRadii(1);
    SimulationState state;
    state.box = box;
    PSEMobility::Parameters p;
    p.tolerance = 1e-3;
    PSEMobility automatic(p);
    automatic.setConfiguration(particles, state);
    const PSEMobility::Chosen a = automatic.chosen();
    const double weight = p.realProductsPerWaveProduct;
    const double best = weight * a.costReal + a.costWave;
    EXPECT_GT(a.costReal, 0);
    EXPECT_GT(a.costWave, 0);
    EXPECT_LE(a.rCut + a.skin, L / 2);
    EXPECT_GE(a.xi, 0.1 * (1 - 1e-9));
    EXPECT_LE(a.xi, 2 * (1 + 1e-9));
    std::printf("[ PSE      ] automatic xi, L=%.0fa N=%d: xi a = %.3f r_c = %.3f grid %d^3 P %d, cost real %.3e wave %.3e\n",
                L, N, a.xi, a.rCut, a.grid.x, a.support.x, a.costReal, a.costWave);
    for (double xi : {0.3, 0.4, 0.5, 0.7, 1.0, 1.5, 2.0}) {
      const double rc = PSEMobility::realSpaceCutoff(xi, 1, p.tolerance / PSEMobility::safetyFactor, N / (L * L * L));
      if (rc + a.skin > L / 2) continue;
      PSEMobility::Parameters q = p;
      q.xi = xi;
      q.skin = real(a.skin);
      PSEMobility fixed(q);
      fixed.setConfiguration(particles, state);
      const PSEMobility::Chosen f = fixed.chosen();
      EXPECT_NEAR(f.xi, xi, 1e-12);  // an explicit xi overrides
      EXPECT_LE(best, (weight * f.costReal + f.costWave) * (1 + 1e-12)) << "xi " << xi;
    }
    if (variant == 0) EXPECT_NEAR(a.rCut + a.skin, 0.999 * (L / 2 - a.skin) + a.skin, 1e-9);  // at the fit bound
    if (variant == 1) EXPECT_LT(a.rCut + a.skin, 0.99 * L / 2);  // the real-space term moved xi off the bound
  }
}

// One sphere in a cubic box of side L = 10a: the periodic self-mobility (for N = 1 the automatic ξ
// is the smallest whose r_c fits, > 0.5/a here) against the Ewald reference, the guide's value and Hasimoto's expansion.
TEST(PSEMobility, SingleSpherePeriodicSelfMobility) {
  const double L = 10, a = 1;
  const Box box = Box::periodic(real(L));
  Configuration c;
  c.x = {{real(0.3), real(-1.2), real(2.1)}};
  c.F = {{1, real(-0.5), real(0.25)}};
  const ref::PeriodicRPYEwald ewald(ref::PeriodicRPYEwald::box(box));
  const double selfRef = 6 * pi * a * ewald.pair({0, 0, 0}, a, a).m[0][0];
  EXPECT_NEAR(selfRef, 0.7204590423, 1e-9);
  const double hasimoto = 1 - 2.837297 * a / L + 4 * pi / 3 * std::pow(a / L, 3);
  EXPECT_NEAR(selfRef, hasimoto, 1e-6);
  for (double tol : {1e-2, 1e-3, 1e-4}) {
    PSEMobility::Parameters p;
    p.tolerance = tol;
    const PseRun run(box, c, p);
    EXPECT_GT(run.chosen.xi, 0.5 / a);  // the smallest xi whose r_c fits half the box
    const double m[3] = {6 * pi * a * run.U[0].x / c.F[0].x, 6 * pi * a * run.U[0].y / c.F[0].y,
                         6 * pi * a * run.U[0].z / c.F[0].z};
    std::printf("[ PSE      ] self mobility L=10a tol %.0e: %.8f %.8f %.8f (reference %.10f)\n", tol, m[0], m[1], m[2],
                selfRef);
    for (double v : m) EXPECT_NEAR(v, selfRef, tol * selfRef);
  }
}

// ---- The two parts separately, against host double sums ---------------------------------------

namespace {
// (1/ηV) Σ_{K≠0, |K| < 12ξ} sinc²(Ka) H(K) K⁻² (I - K̂K̂) Σ_j F_j cos(K·(x_i - x_j))   (Eq. (9)), a = 1.
std::vector<ref::Vec3> hostWaveSpace(const Box& box, const Configuration& c, double xi, double eta) {
  const ref::PeriodicRPYEwald::Parameters lp = ref::PeriodicRPYEwald::box(box);
  const double V = ref::dot(lp.a1, ref::cross(lp.a2, lp.a3));
  const ref::Vec3 b[3] = {(2 * pi / V) * ref::cross(lp.a2, lp.a3), (2 * pi / V) * ref::cross(lp.a3, lp.a1),
                          (2 * pi / V) * ref::cross(lp.a1, lp.a2)};
  const ref::Vec3 av[3] = {lp.a1, lp.a2, lp.a3};
  const double kmax = 12 * xi;
  int range[3];
  for (int d = 0; d < 3; ++d) range[d] = int(std::ceil(kmax * ref::norm(av[d]) / (2 * pi)));
  const std::size_t n = c.x.size();
  std::vector<ref::Vec3> U(n);
  for (int i = -range[0]; i <= range[0]; ++i)
    for (int j = -range[1]; j <= range[1]; ++j)
      for (int k = -range[2]; k <= range[2]; ++k) {
        if (i == 0 && j == 0 && k == 0) continue;
        const ref::Vec3 K = double(i) * b[0] + double(j) * b[1] + double(k) * b[2];
        const double K2 = ref::dot(K, K);
        if (K2 > kmax * kmax) continue;
        const double q = K2 / (4 * xi * xi), s = std::sin(std::sqrt(K2)) / std::sqrt(K2);
        const double w = s * s * (1 + q) * std::exp(-q) / (eta * V * K2);
        ref::Vec3 Sc, Ss;
        for (std::size_t p = 0; p < n; ++p) {
          const double ph = K.x * c.x[p].x + K.y * c.x[p].y + K.z * c.x[p].z;
          const ref::Vec3 f{c.F[p].x, c.F[p].y, c.F[p].z};
          Sc += std::cos(ph) * f;
          Ss += std::sin(ph) * f;
        }
        const ref::Vec3 e = ref::unit(K);
        for (std::size_t p = 0; p < n; ++p) {
          const double ph = K.x * c.x[p].x + K.y * c.x[p].y + K.z * c.x[p].z;
          ref::Vec3 v = std::cos(ph) * Sc + std::sin(ph) * Ss;
          v = v - ref::dot(e, v) * e;
          U[p] += w * v;
        }
      }
  return U;
}

// Σ_j M^(r)_ij F_j with r_ij < r_c (minimum image) and the self term (A4), a = 1.
std::vector<ref::Vec3> hostRealSpace(const Box& box, const Configuration& c, double xi, double rc, double eta) {
  const std::size_t n = c.x.size();
  std::vector<ref::Vec3> U(n);
  const double pre = 1 / (6 * pi * eta);
  for (std::size_t i = 0; i < n; ++i) {
    U[i] = (pre * PSEMobility::selfTerm(1, xi)) * ref::Vec3{c.F[i].x, c.F[i].y, c.F[i].z};
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const Real3 r = box.minimumImage(c.x[i] - c.x[j]);
      const ref::Vec3 rv{r.x, r.y, r.z};
      const double d = ref::norm(rv);
      if (d >= rc) continue;
      double F, G;
      PSEMobility::realSpaceFunctions(d, 1, xi, F, G);
      const ref::Vec3 f{c.F[j].x, c.F[j].y, c.F[j].z}, e = ref::unit(rv);
      U[i] += (pre * F) * f + (pre * (G - F) * ref::dot(e, f)) * e;
    }
  }
  return U;
}
}  // namespace

TEST(PSEMobility, PartsMatchHostSums) {
  const Box box = Box::periodic(16);
  const Configuration c = randomConfiguration(box, 120, 20, 11);
  const double eta = 1.3;
  System system{System::Parameters{7, 0, "warning"}};
  ParticleData particles(system, int(c.x.size()));
  particles.setPositions(c.x);
  particles.setRadii(1);
  SimulationState state;
  state.box = box;
  state.viscosity = real(eta);
  for (double tol : {1e-2, 1e-3, 1e-4}) {
    PSEMobility::Parameters p;
    p.tolerance = tol;
    PSEMobility mobility(p);
    mobility.setConfiguration(particles, state);
    const PSEMobility::Chosen ch = mobility.chosen();
    DeviceBuffer<Real3> forces(c.F), wave, realPart;
    mobility.applyWaveSpace(forces, wave);
    mobility.applyRealSpace(forces, realPart);
    const std::vector<ref::Vec3> wantWave = hostWaveSpace(box, c, ch.xi, eta);
    const std::vector<ref::Vec3> wantReal = hostRealSpace(box, c, ch.xi, ch.rCut, eta);
    const std::vector<ref::Vec3> total = referenceVelocities(box, c, eta);
    std::vector<ref::Vec3> sum(c.x.size());
    for (std::size_t i = 0; i < sum.size(); ++i) sum[i] = wantWave[i] + wantReal[i];
    const double ew = relativeError(wave.toHost(), wantWave), er = relativeError(realPart.toHost(), wantReal);
    std::vector<Real3> sumReal;
    for (auto& v : sum) sumReal.push_back({real(v.x), real(v.y), real(v.z)});
    std::printf("[ PSE      ] parts tol %.0e: wave %.3e real %.3e (host split vs reference %.3e)\n", tol, ew, er,
                relativeError(sumReal, total));
    EXPECT_LT(ew, tol);
    EXPECT_LT(er, tol);
  }
}

// ---- Bad input --------------------------------------------------------------------------------

TEST(PSEMobility, RejectsBadInput) {
  EXPECT_NE(messageOf([] { PSEMobility::Parameters p; p.tolerance = 0.5; PSEMobility m(p); }).find("0.5"),
            std::string::npos);
  EXPECT_NE(messageOf([] { PSEMobility::Parameters p; p.tolerance = 1e-12; PSEMobility m(p); }).find("tolerance"),
            std::string::npos);
  EXPECT_NE(messageOf([] { PSEMobility::Parameters p; p.xi = -1; PSEMobility m(p); }).find("-1"), std::string::npos);
  EXPECT_NE(messageOf([] {
              PSEMobility::Parameters p;
              p.realProductsPerWaveProduct = 0;
              PSEMobility m(p);
            }).find("realProductsPerWaveProduct"),
            std::string::npos);

  System system{System::Parameters{7, 0, "warning"}};
  ParticleData particles(system, 3);
  particles.setPositions({{0, 0, 0}, {3, 0, 0}, {0, 4, 0}});
  particles.setRadii({1, 1, real(1.5)});
  SimulationState state;
  state.box = Box::periodic(16);
  PSEMobility mobility;
  const std::string unequal = messageOf([&] { mobility.setConfiguration(particles, state); });
  EXPECT_NE(unequal.find("equal radii"), std::string::npos) << unequal;
  EXPECT_NE(unequal.find("1.5"), std::string::npos) << unequal;

  particles.setRadii(1);
  state.box = Box::open();
  const std::string open = messageOf([&] { mobility.setConfiguration(particles, state); });
  EXPECT_NE(open.find("periodic"), std::string::npos) << open;
  state.box = Box::periodicXY(16, 16);
  EXPECT_NE(messageOf([&] { mobility.setConfiguration(particles, state); }).find("periodic"), std::string::npos);

  state.box = Box::periodic(16);
  PSEMobility::Parameters p;
  p.xi = 0.2;  // r_c = sqrt(ln 1000)/0.2 = 13.1 > 8
  PSEMobility small(p);
  const std::string cutoff = messageOf([&] { small.setConfiguration(particles, state); });
  EXPECT_NE(cutoff.find("cutoff"), std::string::npos) << cutoff;
  EXPECT_NE(cutoff.find("0.2"), std::string::npos) << cutoff;

  DeviceBuffer<Real3> v;
  PSEMobility fresh;
  EXPECT_THROW(fresh.sampleSqrtMobility(1, 0, v, nullptr), InvalidArgument);
  mobility.setConfiguration(particles, state);
  mobility.sampleSqrtMobility(1, 0, v, nullptr);
  EXPECT_EQ(int(v.size()), 3);
}

// ---- Brownian sample (fluctuation–dissipation) ----------------------------------------------

namespace {

// 4 spheres of radius 1 in a periodic box of side 8 (two overlapping pairs) at tolerance 1e-2:
// ξ is raised to fit r_c in half the box, the grid is ~10³, so one sample costs well under 1 ms.
struct SmallPeriodicSystem {
  System system{System::Parameters{7, 0, "warning"}};
  ParticleData particles{system, 4};
  SimulationState state;
  PSEMobility mobility;
  static PSEMobility::Parameters parameters() {
    PSEMobility::Parameters p;
    p.tolerance = 1e-2;
    return p;
  }
  explicit SmallPeriodicSystem(const Box& box = Box::periodic(8)) : mobility(parameters()) {
    particles.setPositions({{0, 0, 0},
                            {real(1.6), real(0.4), real(0.3)},
                            {real(-2.1), real(2.4), real(-1.5)},
                            {real(-1.0), real(3.3), real(-2.2)}});
    particles.setRadii(1);
    state.box = box;
    state.viscosity = real(1.3);
    mobility.setConfiguration(particles, state);
  }
};

// The 12 x 12 matrix of a product, column by column.
std::vector<double> assemble(SmallPeriodicSystem& s, const std::function<void(const DeviceBuffer<Real3>&, DeviceBuffer<Real3>&)>& product) {
  const int dim = 12;
  std::vector<double> M(dim * dim);
  for (int col = 0; col < dim; ++col) {
    std::vector<real> e(dim, 0);
    e[col] = 1;
    std::vector<Real3> F(4);
    for (int i = 0; i < 4; ++i) F[i] = {e[3 * i], e[3 * i + 1], e[3 * i + 2]};
    DeviceBuffer<Real3> forces(F), velocities;
    product(forces, velocities);
    const std::vector<Real3> U = velocities.toHost();
    for (int i = 0; i < 4; ++i) {
      M[(3 * i) * dim + col] = U[i].x;
      M[(3 * i + 1) * dim + col] = U[i].y;
      M[(3 * i + 2) * dim + col] = U[i].z;
    }
  }
  return M;
}

// Covariance of S = 6000 samples against M: for Gaussian u the estimator of C_kl has variance
// (M_kk M_ll + M_kl²)/S; each of the 78 independent entries must lie within 4.5 standard errors
// (false-failure probability < 78 · 7e-6 ≈ 5e-4 per test for a correct sampler, < 2.2e-3 for the
// four tests below together; the seed is fixed, so a pass is reproducible). The wave part is exact in
// expectation; the real part's Lanczos tolerance 1e-2 biases C by ≲ 2e-2 relative, below the ~1.8%
// standard error of a diagonal entry and far below 4.5 of them.
void expectCovariance(SmallPeriodicSystem& s, const std::vector<double>& M,
                      const std::function<void(std::uint64_t, DeviceBuffer<Real3>&)>& sample, const char* what) {
  const int dim = 12, samples = 6000;
  std::vector<double> C(dim * dim, 0);
  DeviceBuffer<Real3> u;
  for (int k = 0; k < samples; ++k) {
    sample(std::uint64_t(k), u);
    const std::vector<Real3> h = u.toHost();
    double v[12];
    for (int i = 0; i < 4; ++i) { v[3 * i] = h[i].x; v[3 * i + 1] = h[i].y; v[3 * i + 2] = h[i].z; }
    for (int a = 0; a < dim; ++a)
      for (int b = a; b < dim; ++b) C[a * dim + b] += v[a] * v[b];
  }
  double worst = 0;
  for (int a = 0; a < dim; ++a)
    for (int b = a; b < dim; ++b) {
      const double m = M[a * dim + b];
      const double se = std::sqrt((M[a * dim + a] * M[b * dim + b] + m * m) / samples);
      const double c = C[a * dim + b] / samples;
      worst = std::max(worst, std::fabs(c - m) / se);
      EXPECT_NEAR(c, m, 4.5 * se) << what << " entry " << a << "," << b;
    }
  std::printf("[ PSE      ] %s covariance: worst deviation %.2f standard errors (M_00 = %.4e)\n", what, worst, M[0]);
  (void)s;
}

}  // namespace

TEST(PSEMobility, WaveSpaceSampleCovarianceIsTheWaveSpaceMobility) {
  SmallPeriodicSystem s;
  const std::vector<double> M =
      assemble(s, [&](const DeviceBuffer<Real3>& f, DeviceBuffer<Real3>& u) { s.mobility.applyWaveSpace(f, u); });
  expectCovariance(s, M, [&](std::uint64_t k, DeviceBuffer<Real3>& u) { s.mobility.sampleWaveSpace(11, k, u); },
                   "wave space");
}

TEST(PSEMobility, RealSpaceSampleCovarianceIsTheRealSpaceMobility) {
  SmallPeriodicSystem s;
  const std::vector<double> M =
      assemble(s, [&](const DeviceBuffer<Real3>& f, DeviceBuffer<Real3>& u) { s.mobility.applyRealSpace(f, u); });
  expectCovariance(s, M, [&](std::uint64_t k, DeviceBuffer<Real3>& u) { s.mobility.sampleRealSpace(12, k, u); },
                   "real space");
  EXPECT_GT(s.mobility.report().lanczosIterations, 0);
  EXPECT_LT(s.mobility.report().lanczosRelativeChange, 1e-2);
}

TEST(PSEMobility, SampleCovarianceIsTheMobility) {
  SmallPeriodicSystem s;
  const std::vector<double> M = assemble(
      s, [&](const DeviceBuffer<Real3>& f, DeviceBuffer<Real3>& u) { s.mobility.apply(f, nullptr, u, nullptr); });
  expectCovariance(s, M, [&](std::uint64_t k, DeviceBuffer<Real3>& u) { s.mobility.sampleSqrtMobility(13, k, u, nullptr); },
                   "total");
  const PSEMobility::Chosen c = s.mobility.chosen();
  std::printf("[ PSE      ] FDT system: xi %.3f, r_c %.3f, grid %d^3, support %d, Lanczos %d iterations\n", c.xi,
              c.rCut, c.grid.x, c.support.x, s.mobility.report().lanczosIterations);
}

// A sheared, non-cubic box (strain 0.3, a 12 x 14 x 10 grid): the same check on the total sample.
TEST(PSEMobility, ShearedBoxSampleCovarianceIsTheMobility) {
  SmallPeriodicSystem s(Box::periodic(8, 9, real(7.5)).sheared(real(0.3)));
  const std::vector<double> M = assemble(
      s, [&](const DeviceBuffer<Real3>& f, DeviceBuffer<Real3>& u) { s.mobility.apply(f, nullptr, u, nullptr); });
  expectCovariance(s, M, [&](std::uint64_t k, DeviceBuffer<Real3>& u) { s.mobility.sampleSqrtMobility(14, k, u, nullptr); },
                   "sheared total");
  const PSEMobility::Chosen c = s.mobility.chosen();
  std::printf("[ PSE      ] sheared FDT system: grid %d x %d x %d\n", c.grid.x, c.grid.y, c.grid.z);
}

// The sample is the sum of the two parts drawn from the same (seed, step), deterministic in (seed, step).
TEST(PSEMobility, SampleIsTheSumOfItsPartsAndReproducible) {
  SmallPeriodicSystem s;
  DeviceBuffer<Real3> total, again, wave, realPart, other;
  s.mobility.sampleSqrtMobility(5, 17, total, nullptr);
  s.mobility.sampleSqrtMobility(5, 17, again, nullptr);
  s.mobility.sampleSqrtMobility(5, 18, other, nullptr);
  s.mobility.sampleWaveSpace(5, 17, wave);
  s.mobility.sampleRealSpace(5, 17, realPart);
  const std::vector<Real3> t = total.toHost(), t2 = again.toHost(), o = other.toHost(), w = wave.toHost(),
                           r = realPart.toHost();
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(t[i].x, t2[i].x);
    EXPECT_EQ(t[i].z, t2[i].z);
    EXPECT_NE(t[i].y, o[i].y);
    EXPECT_NEAR(t[i].x, w[i].x + r[i].x, 1e-6 * (std::fabs(w[i].x) + std::fabs(r[i].x)));
    EXPECT_NEAR(t[i].y, w[i].y + r[i].y, 1e-6 * (std::fabs(w[i].y) + std::fabs(r[i].y)));
    EXPECT_NEAR(t[i].z, w[i].z + r[i].z, 1e-6 * (std::fabs(w[i].z) + std::fabs(r[i].z)));
  }
}

// applyWithNoise (one wave-space pass for M·F and the wave-space noise) is apply + c·sample of the
// same (seed, step), to rounding: the fused pass changes the work, not the result.
TEST(PSEMobility, ApplyWithNoiseIsTheProductPlusTheScaledSample) {
  SmallPeriodicSystem s(Box::periodic(8, 9, real(7.5)).sheared(real(0.3)));
  const int n = s.particles.size();
  std::vector<Real3> f(n);
  for (int i = 0; i < n; ++i) f[i] = {real(std::sin(1.0 + i)), real(std::cos(2.0 * i)), real(0.3 - 0.1 * i)};
  DeviceBuffer<Real3> forces(f), fused, product, sample;
  const real c = real(2.5);
  s.mobility.applyWithNoise(forces, nullptr, c, 9, 4, fused, nullptr);
  s.mobility.apply(forces, nullptr, product, nullptr);
  s.mobility.sampleSqrtMobility(9, 4, sample, nullptr);
  const std::vector<Real3> u = fused.toHost(), m = product.toHost(), w = sample.toHost();
  const double eps = 64 * std::numeric_limits<real>::epsilon();
  const auto at = [](const Real3& v, int d) { return double(d == 0 ? v.x : d == 1 ? v.y : v.z); };
  for (int i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) {
      const double want = at(m[i], d) + c * at(w[i], d);
      const double scale = std::fabs(at(m[i], d)) + c * std::fabs(at(w[i], d));
      EXPECT_NEAR(at(u[i], d), want, eps * scale) << "particle " << i << " component " << d;
    }
  // zero amplitude is apply()
  s.mobility.applyWithNoise(forces, nullptr, 0, 9, 4, fused, nullptr);
  const std::vector<Real3> u0 = fused.toHost();
  for (int i = 0; i < n; ++i) EXPECT_NEAR(u0[i].x, m[i].x, eps * std::fabs(m[i].x)) << i;
}
