// Interactor/spectralewald/SpectralEwaldFTS: the Spectral Ewald FTS grand mobility of SEASD
// (Wang & Brady 2016, Secs. 3.1-3.3, 5.1) against the direct Ewald reference
// test/reference/PeriodicFTSEwald.h, on the paper's baseline case (Sec. 5.1): N = 50, φ = 0.05,
// λ = a₂/a₁ = 2 (erratum E1), x₂ = 0.3 (15 large, 35 small), L/a₁ = 23.50, random unit-norm F, T, S,
// strain γ = 0 and 0.5; error e∞,r of Eq. (78) for U, Ω and E.
//  (a) wave space alone at M = 64, ξa₁ = 0.1, m = √(πP) (Fig. 2b, hybrid): e∞,r decays
//      exponentially in P and is ≤ 1e-4 at P = 13 (double); float reaches its ~1e-5 floor;
//  (b) the whole operator with the automatic parameters meets the requested tolerance;
//  (c) the result does not depend on ξ (to the tolerance);
//  (f) the real-space image sum (r_c + skin > half the box) equals the neighbour-list matrix where
//      both apply, and with r_c of several box lengths the whole operator still meets the tolerance;
//  (d) spread and the real-space-approach gather are adjoint; that wave-space operator is symmetric;
//  (e) bad input is rejected with a message naming the value;
//  (g) the pressure option (Parameters::pressure): e∞,r of U, Ω, E and of the pressure row against
//      the reference's densePressure (wave space vs P, and the whole operator at the tolerance);
//      with the option on, apply() is unchanged;
//  (h) the tuned (warp-per-particle) transfers equal the portable ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "ErrorTesting.h"
#include "Interactor/spectralewald/SpectralEwaldFTS.h"
#include "core/Box.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "io/InitialConfigurations.h"
#include "reference/PeriodicFTSEwald.h"
#include "utils/Error.h"

using namespace stokesian;
namespace ref = stokesian::reference;

namespace {

constexpr bool doublePrecision = sizeof(real) == sizeof(double);
constexpr double eta = 1.0;

struct Baseline {
  Box box = Box::periodic(1);
  std::vector<Real3> x;  // wrapped into the primary cell
  std::vector<double> a;
  std::vector<double> moments;  // 11 per sphere: F, T, S (unit norms each)
};

double baselineLength() {  // φ = 0.05 with 35 spheres of radius 1 and 15 of radius 2
  return std::cbrt(4 * pi / 3 * (35 + 15 * 8) / 0.05);
}

// Random non-overlapping spheres ((a_i + a_j)·1.05 apart, all images) and random unit moments.
Baseline baseline(double strain, unsigned seed) {
  Baseline b;
  const double L = baselineLength();
  b.box = strain == 0 ? Box::periodic(real(L)) : Box::periodic(real(L)).sheared(real(strain));
  const ref::PeriodicFTSEwald::Parameters p = ref::PeriodicFTSEwald::box(b.box);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  std::normal_distribution<double> normal;
  std::vector<ref::Vec3> r;
  for (int i = 0; i < 50; ++i) {
    const double a = i < 15 ? 2 : 1;
    for (int attempt = 0;; ++attempt) {
      if (attempt > 100000) throw std::runtime_error("could not place sphere " + std::to_string(i));
      const double t[3] = {unit(rng), unit(rng), unit(rng)};
      const ref::Vec3 x = t[0] * p.a1 + t[1] * p.a2 + t[2] * p.a3;
      bool ok = true;
      for (std::size_t j = 0; j < r.size() && ok; ++j)
        for (int u = -1; u <= 1 && ok; ++u)
          for (int v = -1; v <= 1 && ok; ++v)
            for (int w = -1; w <= 1 && ok; ++w) {
              const ref::Vec3 d = x - r[j] + (double(u) * p.a1 + double(v) * p.a2 + double(w) * p.a3);
              ok = ref::norm(d) > 1.05 * (a + b.a[j]);
            }
      if (!ok) continue;
      r.push_back(x);
      b.a.push_back(a);
      break;
    }
  }
  for (const ref::Vec3& x : r) {
    Int3 image{0, 0, 0};
    b.x.push_back(b.box.wrap(Real3{real(x.x), real(x.y), real(x.z)}, image));
  }
  for (int i = 0; i < 50; ++i) {
    for (int group : {3, 3, 5}) {
      std::vector<double> v(group);
      double n = 0;
      for (double& e : v) n += (e = normal(rng)) * e;
      for (double e : v) b.moments.push_back(e / std::sqrt(n));
    }
  }
  return b;
}

// The (wrapped, as stored) positions in double: the reference sees exactly what the code sees.
std::vector<ref::Vec3> positions(const Baseline& b) {
  std::vector<ref::Vec3> x;
  for (const Real3& r : b.x) x.push_back({double(r.x), double(r.y), double(r.z)});
  return x;
}

// 𝔐 x by the reference: the wave-space sum alone at ξ, or all of it (dense, default ξ).
std::vector<double> referenceProduct(const Baseline& b, bool waveOnly, double xi) {
  ref::PeriodicFTSEwald::Parameters p = ref::PeriodicFTSEwald::box(b.box);
  p.viscosity = eta;
  p.xi = xi;
  const ref::PeriodicFTSEwald ewald(p);
  const std::vector<ref::Vec3> x = positions(b);
  const std::size_t n = x.size();
  std::vector<double> y(11 * n, 0.0);
  if (waveOnly) {
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) {
        double e[11][11];
        ref::PeriodicFTSEwald::toMatrix(ewald.waveSpace(x[i] - x[j], b.a[i], b.a[j]), e);
        for (int r = 0; r < 11; ++r)
          for (int c = 0; c < 11; ++c) y[11 * i + r] += e[r][c] * b.moments[11 * j + c];
      }
    return y;
  }
  const std::vector<double> M = ewald.dense(x, b.a);
  for (std::size_t r = 0; r < 11 * n; ++r)
    for (std::size_t c = 0; c < 11 * n; ++c) y[r] += M[r * 11 * n + c] * b.moments[c];
  return y;
}

// Cached full reference per strain (a few seconds each).
const std::vector<double>& fullReference(double strain) {
  static std::map<double, std::vector<double>> cache;
  auto it = cache.find(strain);
  if (it == cache.end()) it = cache.emplace(strain, referenceProduct(baseline(strain, 11), false, 0)).first;
  return it->second;
}

struct Errors {
  double U = 0, W = 0, E = 0;
  double max() const { return std::max({U, W, E}); }
};

// e∞,r (Eq. (78)) of U, Ω, E.
Errors errors(const std::vector<double>& got, const std::vector<double>& want) {
  Errors e;
  const std::size_t n = want.size() / 11;
  for (std::size_t i = 0; i < n; ++i) {
    double d[3] = {0, 0, 0}, w[3] = {0, 0, 0};
    for (int r = 0; r < 11; ++r) {
      const int g = r < 3 ? 0 : r < 6 ? 1 : 2;
      const double diff = got[11 * i + r] - want[11 * i + r];
      d[g] += diff * diff;
      w[g] += want[11 * i + r] * want[11 * i + r];
    }
    e.U = std::max(e.U, std::sqrt(d[0] / w[0]));
    e.W = std::max(e.W, std::sqrt(d[1] / w[1]));
    e.E = std::max(e.E, std::sqrt(d[2] / w[2]));
  }
  return e;
}

struct SERun {
  std::vector<double> y;  // 11 per sphere
  SpectralEwaldFTS::Chosen chosen;
};

enum class Part { whole, wave, real };

// SE product on the baseline (whole operator, wave space or real space only).
SERun runSE(const Baseline& b, const SpectralEwaldFTS::Parameters& p, Part part) {
  System system{System::Parameters{7, 0, "warning"}};
  const int n = int(b.x.size());
  ParticleData particles(system, n);
  particles.setPositions(b.x);
  std::vector<real> a(b.a.begin(), b.a.end());
  particles.setRadii(a);
  SpectralEwaldFTS se(p);
  se.setConfiguration(particles, b.box, eta);
  std::vector<Real3> F(n), T(n);
  std::vector<real> S(5 * n);
  for (int i = 0; i < n; ++i) {
    const double* m = &b.moments[11 * i];
    F[i] = {real(m[0]), real(m[1]), real(m[2])};
    T[i] = {real(m[3]), real(m[4]), real(m[5])};
    for (int k = 0; k < 5; ++k) S[5 * i + k] = real(m[6 + k]);
  }
  DeviceBuffer<Real3> dF, dT, U, W;
  DeviceBuffer<real> dS, E;
  dF.copyFromHost(F), dT.copyFromHost(T), dS.copyFromHost(S);
  if (part == Part::wave)
    se.applyWaveSpace(dF, dT, dS, U, W, E);
  else if (part == Part::real)
    se.applyRealSpace(dF, dT, dS, U, W, E);
  else
    se.apply(dF, dT, dS, U, W, E);
  const std::vector<Real3> u = U.toHost(), w = W.toHost();
  const std::vector<real> e = E.toHost();
  SERun r;
  r.chosen = se.chosen();
  for (int i = 0; i < n; ++i) {
    for (double v : {u[i].x, u[i].y, u[i].z, w[i].x, w[i].y, w[i].z}) r.y.push_back(v);
    for (int k = 0; k < 5; ++k) r.y.push_back(e[5 * i + k]);
  }
  return r;
}

using stokesian::testing::messageOf;

}  // namespace

// (a) Fig. 2b: wave-space accuracy vs P at M = 64, ξa₁ = 0.1, m = √(πP), γ = 0 and 0.5.
TEST(SpectralEwaldFTS, WaveSpaceErrorDecaysExponentiallyInP) {
  const double xi = 0.1;
  for (double strain : {0.0, 0.5}) {
    const Baseline b = baseline(strain, 11);
    const std::vector<double> want = referenceProduct(b, true, xi);
    std::printf("strain %.1f, M = 64, xi a1 = 0.1, m = sqrt(pi P); e_inf,r of the wave-space part (Eq. (78))\n", strain);
    std::printf("   P      m   hybrid U    hybrid W    hybrid E   | real-space-approach E\n");
    std::map<int, Errors> hybrid;
    for (int P : {5, 7, 9, 11, 13, 15}) {
      SpectralEwaldFTS::Parameters p;
      p.grid = 64, p.support = P, p.xi = xi, p.rCut = 5;
      const Errors eh = errors(runSE(b, p, Part::wave).y, want);
      p.faxen = SpectralEwaldFTS::Faxen::realSpace;
      const Errors er = errors(runSE(b, p, Part::wave).y, want);
      hybrid[P] = eh;
      std::printf("  %2d  %5.2f  %.3e  %.3e  %.3e  | %.3e\n", P, std::sqrt(pi * P), eh.U, eh.W, eh.E, er.E);
    }
    const double floor = doublePrecision ? 1e-12 : 3e-5;
    // exponential decay: each ΔP = 2 gains at least a factor 3 (e^{-π} ≈ 1/23 asymptotically) until the floor
    for (int P : {5, 7, 9, 11}) {
      if (hybrid[P].max() < 10 * floor) continue;
      EXPECT_LT(hybrid[P + 2].max(), hybrid[P].max() / 3) << "P = " << P << ", strain " << strain;
    }
    EXPECT_LE(hybrid[13].U, 1e-4) << "strain " << strain;
    EXPECT_LE(hybrid[13].W, 1e-4) << "strain " << strain;
    EXPECT_LE(hybrid[13].E, 1e-4) << "strain " << strain;
    // Eq. (79): e ~ C e^{-πP/2}; the prefactor of the automatic rule bounds it (double)
    if (doublePrecision)
      for (auto& [P, e] : hybrid)
        EXPECT_LE(e.max(), SpectralEwaldFTS::supportErrorPrefactor * std::exp(-pi * P / 2)) << "P = " << P;
    else
      EXPECT_LE(hybrid[15].max(), 3e-5) << "float floor, strain " << strain;
  }
}

// (b) The whole operator at automatic parameters meets the requested e∞,r.
TEST(SpectralEwaldFTS, WholeOperatorMeetsTheTolerance) {
  const std::vector<double> tolerances = doublePrecision ? std::vector<double>{1e-3, 1e-5} : std::vector<double>{1e-3, 1e-4};
  for (double strain : {0.0, 0.5}) {
    const Baseline b = baseline(strain, 11);
    const std::vector<double>& want = fullReference(strain);
    for (double tol : tolerances) {
      SpectralEwaldFTS::Parameters p;
      p.tolerance = tol;
      const SERun r = runSE(b, p, Part::whole);
      const Errors e = errors(r.y, want);
      std::printf("strain %.1f tolerance %.0e: xi a1 = %.3f r_c = %.2f (%s, K %d) M = %d P = %d m = %.2f blocks %lld | e U %.2e W %.2e E %.2e\n",
                  strain, tol, r.chosen.xi, r.chosen.rCut, r.chosen.imageSum ? "image sum" : "neighbour list",
                  r.chosen.imageRange[0], r.chosen.grid, r.chosen.support, r.chosen.shape, r.chosen.blocks, e.U, e.W, e.E);
      EXPECT_LE(e.max(), tol) << "strain " << strain << " tolerance " << tol;
    }
  }
}

// (c) ξ only moves work between the two sums. r_c from just above half the box (ξ a_max = 0.64) to
// above the box length (ξ a_max = 0.32), all on the image-sum path here. (Explicit r_c ≤ L/2 in this
// small box means ξ a_max ~ 1, where the rules' P and M are not enough: see SpectralEwaldFTS.h.)
TEST(SpectralEwaldFTS, IndependentOfXi) {
  const double tol = doublePrecision ? 1e-5 : 1e-3;
  const Baseline b = baseline(0.5, 11);
  const std::vector<double>& want = fullReference(0.5);
  std::vector<std::vector<double>> results;
  for (double rc : {14.0, 20.0, 28.0}) {
    SpectralEwaldFTS::Parameters p;
    p.tolerance = tol;
    p.rCut = rc;  // ξ = s/r_c
    const SERun r = runSE(b, p, Part::whole);
    const Errors e = errors(r.y, want);
    std::printf("r_c = %.1f: xi = %.3f M = %d P = %d K %d | e U %.2e W %.2e E %.2e\n", rc, r.chosen.xi, r.chosen.grid,
                r.chosen.support, r.chosen.imageRange[0], e.U, e.W, e.E);
    EXPECT_TRUE(r.chosen.imageSum) << "r_c = " << rc;
    EXPECT_LE(e.max(), tol) << "r_c = " << rc;
    results.push_back(r.y);
  }
  EXPECT_LE(errors(results[0], results[2]).max(), 2 * tol);
  EXPECT_LE(errors(results[1], results[2]).max(), 2 * tol);
}

// (h) The tuned transfers (CUDA: one warp per particle, Parameters::warpTransfers) give the
// portable path's wave-space product to rounding, for both Faxén approaches, sheared or not, and
// with P = 13 > 8 (a support of several warp strides). On the CPU both settings run the portable
// path.
TEST(SpectralEwaldFTS, WarpTransfersEqualThePortablePath) {
  for (double strain : {0.0, 0.5})
    for (SpectralEwaldFTS::Faxen faxen : {SpectralEwaldFTS::Faxen::hybrid, SpectralEwaldFTS::Faxen::realSpace}) {
      const Baseline b = baseline(strain, 11);
      SpectralEwaldFTS::Parameters p;
      p.grid = 32, p.support = 13, p.xi = 0.2, p.faxen = faxen;
      p.warpTransfers = true;
      const SERun warps = runSE(b, p, Part::wave);
      p.warpTransfers = false;
      const SERun portable = runSE(b, p, Part::wave);
      const Errors e = errors(warps.y, portable.y);
      std::printf("strain %.1f, %s: warp vs portable transfers U %.1e W %.1e E %.1e\n", strain,
                  faxen == SpectralEwaldFTS::Faxen::hybrid ? "hybrid" : "real-space", e.U, e.W, e.E);
      EXPECT_LE(e.max(), doublePrecision ? 1e-12 : 2e-5) << "strain " << strain;
    }
}

// (f) Where only minimum images lie within r_c, the image sum (forced by a skin that pushes
// r_c + skin past half the box) and the neighbour list assemble the same matrix.
TEST(SpectralEwaldFTS, ImageSumEqualsNeighbourListWhereBothApply) {
  for (double strain : {0.0, 0.5}) {
    const Baseline b = baseline(strain, 11);
    SpectralEwaldFTS::Parameters p;
    p.grid = 16, p.support = 9, p.rCut = 10, p.xi = 0.45;  // r_c < half the box (10.5 at γ = 1/2) - skin
    p.skin = 0.2;
    const SERun list = runSE(b, p, Part::real);
    p.skin = 5;
    const SERun images = runSE(b, p, Part::real);
    ASSERT_FALSE(list.chosen.imageSum);
    ASSERT_TRUE(images.chosen.imageSum);
    EXPECT_EQ(images.chosen.imageRange[0], 0);  // r_c + skin > L/2 but r_c < L/2: only n = 0 reaches r_c
    EXPECT_EQ(list.chosen.blocks, images.chosen.blocks) << "strain " << strain;
    // the symmetric pattern stores its upper half and the diagonal (50 spheres)
    EXPECT_EQ(list.chosen.storedBlocks, (list.chosen.blocks + 50) / 2) << "strain " << strain;
    EXPECT_EQ(images.chosen.storedBlocks, (images.chosen.blocks + 50) / 2) << "strain " << strain;
    const Errors e = errors(images.y, list.y);
    std::printf("strain %.1f: %lld blocks; image sum vs neighbour list U %.1e W %.1e E %.1e\n", strain,
                list.chosen.blocks, e.U, e.W, e.E);
    EXPECT_LE(e.max(), doublePrecision ? 1e-12 : 1e-5) << "strain " << strain;
  }
}

// (f) r_c of several box lengths (images |n_d| ≤ 3): the image sum still meets the tolerance.
TEST(SpectralEwaldFTS, CutoffOfSeveralBoxLengthsMatchesTheReference) {
  const double tol = doublePrecision ? 1e-5 : 1e-3;
  for (double strain : {0.0, 0.5}) {
    const Baseline b = baseline(strain, 11);
    const std::vector<double>& want = fullReference(strain);
    SpectralEwaldFTS::Parameters p;
    p.tolerance = tol;
    p.rCut = 2.4 * baselineLength();
    const SERun r = runSE(b, p, Part::whole);
    const Errors e = errors(r.y, want);
    std::printf("strain %.1f: r_c = %.1f = 2.4 L, K = (%d, %d, %d), xi = %.3f M = %d P = %d | e U %.2e W %.2e E %.2e\n",
                strain, r.chosen.rCut, r.chosen.imageRange[0], r.chosen.imageRange[1], r.chosen.imageRange[2],
                r.chosen.xi, r.chosen.grid, r.chosen.support, e.U, e.W, e.E);
    EXPECT_TRUE(r.chosen.imageSum);
    EXPECT_GE(r.chosen.imageRange[1], 2);
    EXPECT_EQ(r.chosen.blocks, 50 * 50);
    EXPECT_EQ(r.chosen.storedBlocks, 50 * 51 / 2);
    EXPECT_LE(e.max(), tol) << "strain " << strain;
  }
}

// (d) ⟨S u, G⟩_grid / M³ = ⟨u, J G⟩ (real-space-approach gather), and symmetry of that 𝔐^W.
TEST(SpectralEwaldFTS, SpreadAndGatherAreAdjoint) {
  const Baseline b = baseline(0.5, 3);
  System system{System::Parameters{7, 0, "warning"}};
  const int n = int(b.x.size());
  ParticleData particles(system, n);
  particles.setPositions(b.x);
  particles.setRadii(std::vector<real>(b.a.begin(), b.a.end()));
  SpectralEwaldFTS::Parameters p;
  p.grid = 24, p.support = 9, p.xi = 0.4, p.rCut = 6, p.faxen = SpectralEwaldFTS::Faxen::realSpace;
  SpectralEwaldFTS se(p);
  se.setConfiguration(particles, b.box, eta);
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  auto randomMoments = [&](std::vector<Real3>& F, std::vector<Real3>& T, std::vector<real>& S) {
    F.resize(n), T.resize(n), S.resize(5 * n);
    for (int i = 0; i < n; ++i) {
      F[i] = {real(normal(rng)), real(normal(rng)), real(normal(rng))};
      T[i] = {real(normal(rng)), real(normal(rng)), real(normal(rng))};
      for (int k = 0; k < 5; ++k) S[5 * i + k] = real(normal(rng));
    }
  };
  std::vector<Real3> F, T;
  std::vector<real> S;
  randomMoments(F, T, S);
  const std::size_t points = 24 * 24 * 24;
  std::vector<real> G(3 * points);
  for (real& g : G) g = real(normal(rng));
  DeviceBuffer<Real3> dF, dT, U, W;
  DeviceBuffer<real> dS, E, dG, H;
  dF.copyFromHost(F), dT.copyFromHost(T), dS.copyFromHost(S), dG.copyFromHost(G);
  se.spread(dF, dT, dS, H);
  se.gatherRealSpace(dG, U, W, E);
  const std::vector<real> h = H.toHost(), e = E.toHost();
  const std::vector<Real3> u = U.toHost(), w = W.toHost();
  double lhs = 0, rhs = 0, scale = 0;
  for (std::size_t g = 0; g < 3 * points; ++g) {
    lhs += double(h[g]) * G[g] / double(points);
    scale += std::fabs(double(h[g]) * G[g]) / double(points);
  }
  for (int i = 0; i < n; ++i) {
    rhs += double(F[i].x) * u[i].x + double(F[i].y) * u[i].y + double(F[i].z) * u[i].z;
    rhs += double(T[i].x) * w[i].x + double(T[i].y) * w[i].y + double(T[i].z) * w[i].z;
    for (int k = 0; k < 5; ++k) rhs += double(S[5 * i + k]) * e[5 * i + k];
  }
  EXPECT_NEAR(lhs, rhs, (doublePrecision ? 1e-12 : 1e-5) * scale);

  // y·𝔐^W x = x·𝔐^W y (real-space approach: J 𝔅 S with J = Sᵀ/M³ and 𝔅 symmetric)
  std::vector<Real3> F2, T2;
  std::vector<real> S2;
  randomMoments(F2, T2, S2);
  DeviceBuffer<Real3> dF2, dT2, U2, W2;
  DeviceBuffer<real> dS2, E2;
  dF2.copyFromHost(F2), dT2.copyFromHost(T2), dS2.copyFromHost(S2);
  se.applyWaveSpace(dF, dT, dS, U, W, E);
  se.applyWaveSpace(dF2, dT2, dS2, U2, W2, E2);
  auto inner = [&](const std::vector<Real3>& f, const std::vector<Real3>& t, const std::vector<real>& s,
                   const DeviceBuffer<Real3>& Ud, const DeviceBuffer<Real3>& Wd, const DeviceBuffer<real>& Ed) {
    const std::vector<Real3> uu = Ud.toHost(), ww = Wd.toHost();
    const std::vector<real> ee = Ed.toHost();
    double sum = 0, mag = 0;
    for (int i = 0; i < n; ++i) {
      for (int c = 0; c < 3; ++c) {
        const double a = (&f[i].x)[c] * double((&uu[i].x)[c]), bb = (&t[i].x)[c] * double((&ww[i].x)[c]);
        sum += a + bb, mag += std::fabs(a) + std::fabs(bb);
      }
      for (int k = 0; k < 5; ++k) sum += double(s[5 * i + k]) * ee[5 * i + k], mag += std::fabs(double(s[5 * i + k]) * ee[5 * i + k]);
    }
    return std::pair<double, double>(sum, mag);
  };
  const auto [xy, m1] = inner(F2, T2, S2, U, W, E);
  const auto [yx, m2] = inner(F, T, S, U2, W2, E2);
  EXPECT_NEAR(xy, yx, (doublePrecision ? 1e-11 : 1e-4) * std::max(m1, m2));
}

// (e) Bad input names the value.
TEST(SpectralEwaldFTS, BadInputIsRejectedNamingTheValue) {
  auto with = [](auto change) {
    SpectralEwaldFTS::Parameters p;
    change(p);
    return messageOf([&] { SpectralEwaldFTS se(p); });
  };
  EXPECT_NE(with([](auto& p) { p.tolerance = 0.5; }).find("got 0.5"), std::string::npos);
  // Below float's rounding floor: refused in float, accepted in double.
  const std::string tiny = with([](auto& p) { p.tolerance = 1e-9; });
  if (doublePrecision) {
    EXPECT_EQ(tiny, "(no InvalidArgument thrown)") << tiny;
  } else {
    EXPECT_NE(tiny.find("tolerance must be in [1e-06, 0.1] in float"), std::string::npos) << tiny;
    EXPECT_NE(tiny.find("got 1e-09"), std::string::npos) << tiny;
  }
  EXPECT_NE(with([](auto& p) { p.support = 8; }).find("support P must be odd"), std::string::npos);
  EXPECT_NE(with([](auto& p) { p.support = 8; }).find("got 8"), std::string::npos);
  EXPECT_NE(with([](auto& p) { p.xi = -1; }).find("got -1"), std::string::npos);
  EXPECT_NE(with([](auto& p) { p.shape = -2; }).find("shape m must be > 0"), std::string::npos);
  EXPECT_NE(with([](auto& p) { p.maxMatrixBytes = -1; }).find("maxMatrixBytes must be >= 0 (0: automatic), got -1"),
            std::string::npos);
  EXPECT_NE(with([](auto& p) { p.grid = 16, p.support = 21; }).find("support P = 21 exceeds the grid M = 16"),
            std::string::npos);
  EXPECT_NE(with([](auto& p) { p.grid = 1300; }).find("grid M = 1300 exceeds maxGrid = 1290"), std::string::npos);

  System system{System::Parameters{7, 0, "warning"}};
  ParticleData particles(system, 3);
  particles.setPositions({{0, 0, 0}, {real(2.5), 0, 0}, {0, 6, 0}});
  particles.setRadii({1, real(1.5), 1});
  SpectralEwaldFTS se;
  const Box box = Box::periodic(24);
  const std::string overlap = messageOf([&] { se.setConfiguration(particles, box, 1); });
  EXPECT_NE(overlap.find("particles 0 and 1 overlap: distance 2.5"), std::string::npos) << overlap;
  particles.setPositions({{0, 0, 0}, {real(4), 0, 0}, {0, 6, 0}});
  EXPECT_NE(messageOf([&] { se.setConfiguration(particles, box, -2); }).find("viscosity must be positive, got -2"),
            std::string::npos);
  EXPECT_NE(messageOf([&] { se.setConfiguration(particles, Box::periodicXY(24, 24), 1); }).find("periodic along x, y and z"),
            std::string::npos);
  SpectralEwaldFTS::Parameters fine;
  fine.xi = 50;  // k_cut = 2 xi s: some 3400 points per axis in a box of 24
  SpectralEwaldFTS tooFine(fine);
  const std::string grid = messageOf([&] { tooFine.setConfiguration(particles, box, 1); });
  EXPECT_NE(grid.find("exceeds maxGrid = 1290"), std::string::npos) << grid;
  // a pattern beyond the int indices: 10⁶ spheres at density 1/8 hold ~4200 partners each within r_c = 20
  SpectralEwaldFTS::Parameters wide;
  wide.rCut = 20, wide.maxMatrixBytes = 1e15;
  const std::string blocks = messageOf([&] { SpectralEwaldFTS(wide).chooseParameters(Box::periodic(200), 1000000, 1); });
  EXPECT_NE(blocks.find("more than maxMatrixBlocks = 2147483647 (int indices)"), std::string::npos) << blocks;
  SpectralEwaldFTS::Parameters big;
  big.rCut = 500;  // images up to 21 box lengths away
  SpectralEwaldFTS tooLong(big);
  const std::string images = messageOf([&] { tooLong.setConfiguration(particles, box, 1); });
  EXPECT_NE(images.find("real-space cutoff r_c = 500 needs lattice images up to 21 box lengths away"), std::string::npos)
      << images;
  EXPECT_NE(images.find("Box(24 x 24 x 24)"), std::string::npos) << images;
  // a sphere overlapping its own periodic image (r_c beyond half the box: the image sum) is named
  particles.setPositions({{0, 0, 0}, {real(3.5), 0, 0}, {0, real(3.4), real(3.4)}});
  particles.setRadii({1, 1, real(3.6)});
  const std::string self = messageOf([&] { se.setConfiguration(particles, Box::periodic(7), 1); });
  EXPECT_NE(self.find("particles 2 and 2 (its own periodic image) overlap: distance 7"), std::string::npos) << self;
  particles.setPositions({{0, 0, 0}, {real(4), 0, 0}, {0, 6, 0}});
  particles.setRadii({1, real(1.5), 1});
  se.setConfiguration(particles, box, 1);
  DeviceBuffer<Real3> F(3), T(2), U, W;
  DeviceBuffer<real> S(15), E;
  F.fillZero(), T.fillZero(), S.fillZero();
  EXPECT_NE(messageOf([&] { se.apply(F, T, S, U, W, E); }).find("2 torques for 3 particles"), std::string::npos);
}

// (f) The memory budget of the real-space matrix (Parameters::maxMatrixBytes): a budget below the
// cost model's choice lowers r_c to one whose matrix fits, at the same accuracy (the two products
// differ by much less than the tolerance each meets); a budget not even r_min fits is refused,
// naming the bytes. N = 1000 at φ = 0.45 (λ = 2, y₂ = 0.5): the unconstrained choice has ~400 blocks
// per row, r_c ≈ 11.7.
TEST(SpectralEwaldFTS, RealSpaceMatrixKeepsToTheMemoryBudget) {
  System system{System::Parameters{7, 0, "warning"}};
  const TiledSuspension t = tiledBidisperseHardSpheres(1000, 0.45, 2, 0.5, 3, 0, 1.001, 125);
  const int n = int(t.positions.size());
  ParticleData particles(system, n);
  particles.setRadii(t.suspension.radii);
  particles.setPositions(t.positions);
  const Box box = Box::periodic(t.suspension.boxLength);
  const GrandMobilitySegments seg{n};
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  std::vector<real> in(seg.size());
  for (real& v : in) v = real(g(rng));
  const DeviceBuffer<real> dIn(in);
  auto product = [&](double budget, SpectralEwaldFTS::Chosen& chosen) {
    SpectralEwaldFTS::Parameters p;
    p.tolerance = 1e-3;
    p.maxMatrixBytes = budget;
    SpectralEwaldFTS se(p);
    se.setConfiguration(particles, box, 1);
    DeviceBuffer<real> out(seg.size());
    se.applySegments(dIn.data(), out.data());
    chosen = se.chosen();
    return out.toHost();
  };
  SpectralEwaldFTS::Chosen free, limited;
  const std::vector<real> want = product(0, free);
  const double budget = 0.6 * free.matrixBytes;
  const std::vector<real> got = product(budget, limited);
  EXPECT_LT(limited.rCut, 0.9 * free.rCut);
  EXPECT_LE(limited.matrixBytes, budget);
  double diff = 0, norm = 0;
  for (std::size_t k = 0; k < got.size(); ++k) diff = std::max(diff, std::abs(double(got[k]) - want[k])), norm = std::max(norm, std::abs(double(want[k])));
  EXPECT_LT(diff / norm, 2e-4) << "r_c " << free.rCut << " -> " << limited.rCut;
  std::printf("budget %.3g bytes: r_c %.2f -> %.2f, blocks %lld -> %lld, max difference / max |M x| %.2e\n", budget,
              free.rCut, limited.rCut, free.blocks, limited.blocks, diff / norm);
  SpectralEwaldFTS::Chosen none;
  const std::string m = messageOf([&] { product(1e6, none); });
  EXPECT_NE(m.find("more than the budget of 1000000 bytes"), std::string::npos) << m;
  EXPECT_NE(m.find("maxMatrixBytes"), std::string::npos) << m;
}

// ============================ (g) the pressure moment (Parameters::pressure) =====================
// The 12th row/column (Interactor/GrandMobilityFTS.h, SEASD Sec. 2.3) against the reference's
// densePressure on the baseline case, with random unit pressure moments s_i = ±1.

namespace {

std::vector<double> unitPressureMoments(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<double> s(n);
  for (double& v : s) v = (rng() % 2) ? 1.0 : -1.0;
  return s;
}

// 12 per sphere: [U, Ω, E, P] = 𝔐 [F, T, S, s] by the reference (wave space alone at ξ, or all).
std::vector<double> referencePressureProduct(const Baseline& b, const std::vector<double>& s, bool waveOnly, double xi) {
  ref::PeriodicFTSEwald::Parameters p = ref::PeriodicFTSEwald::box(b.box);
  p.viscosity = eta;
  p.xi = xi;
  const ref::PeriodicFTSEwald ewald(p);
  const std::vector<ref::Vec3> x = positions(b);
  const std::size_t n = x.size();
  std::vector<double> moments(12 * n), y(12 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    for (int q = 0; q < 11; ++q) moments[12 * i + q] = b.moments[11 * i + q];
    moments[12 * i + 11] = s[i];
  }
  if (waveOnly) {
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) {
        double e[11][11];
        ref::PeriodicFTSEwald::toMatrix(ewald.waveSpace(x[i] - x[j], b.a[i], b.a[j]), e);
        const double* m = &moments[12 * j];
        for (int r = 0; r < 11; ++r)
          for (int c = 0; c < 11; ++c) y[12 * i + r] += e[r][c] * m[c];
        const auto w = ewald.waveSpacePressure(x[i] - x[j], b.a[i], b.a[j]);
        for (int c = 0; c < 3; ++c) y[12 * i + c] += w.up[c] * m[11], y[12 * i + 11] += w.pf[c] * m[c];
        for (int k = 0; k < 5; ++k) y[12 * i + 6 + k] += w.ep[k] * m[11], y[12 * i + 11] += w.ps[k] * m[6 + k];
      }
    return y;
  }
  const std::vector<double> M = ewald.densePressure(x, b.a);
  for (std::size_t r = 0; r < 12 * n; ++r)
    for (std::size_t c = 0; c < 12 * n; ++c) y[r] += M[r * 12 * n + c] * moments[c];
  return y;
}

const std::vector<double>& fullPressureReference(double strain) {
  static std::map<double, std::vector<double>> cache;
  auto it = cache.find(strain);
  if (it == cache.end())
    it = cache.emplace(strain, referencePressureProduct(baseline(strain, 11), unitPressureMoments(50, 4), false, 0)).first;
  return it->second;
}

struct PressureErrors {
  Errors fts;
  double P = 0;        // e∞,r (Eq. (78)) of the pressure row: max_i |ΔP_i|/|P_i*|
  double Pscaled = 0;  // max_i |ΔP_i| / max_i |P_i*| (a scalar row has unluckily small P_i*)
  double max() const { return std::max(fts.max(), P); }
};

PressureErrors pressureErrors(const std::vector<double>& got, const std::vector<double>& want) {
  const std::size_t n = want.size() / 12;
  std::vector<double> g11, w11;
  PressureErrors e;
  double largest = 0, worst = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (int q = 0; q < 11; ++q) g11.push_back(got[12 * i + q]), w11.push_back(want[12 * i + q]);
    e.P = std::max(e.P, std::fabs(got[12 * i + 11] - want[12 * i + 11]) / std::fabs(want[12 * i + 11]));
    largest = std::max(largest, std::fabs(want[12 * i + 11]));
    worst = std::max(worst, std::fabs(got[12 * i + 11] - want[12 * i + 11]));
  }
  e.Pscaled = worst / largest;
  e.fts = errors(g11, w11);
  return e;
}

// SE with the pressure option: 12 per sphere.
std::vector<double> runSEPressure(const Baseline& b, const std::vector<double>& s, SpectralEwaldFTS::Parameters p, Part part,
                                  SpectralEwaldFTS::Chosen* chosen = nullptr) {
  p.pressure = true;
  System system{System::Parameters{7, 0, "warning"}};
  const int n = int(b.x.size());
  ParticleData particles(system, n);
  particles.setPositions(b.x);
  particles.setRadii(std::vector<real>(b.a.begin(), b.a.end()));
  SpectralEwaldFTS se(p);
  se.setConfiguration(particles, b.box, eta);
  std::vector<Real3> F(n), T(n);
  std::vector<real> S(5 * n), sp(n);
  for (int i = 0; i < n; ++i) {
    const double* m = &b.moments[11 * i];
    F[i] = {real(m[0]), real(m[1]), real(m[2])};
    T[i] = {real(m[3]), real(m[4]), real(m[5])};
    for (int k = 0; k < 5; ++k) S[5 * i + k] = real(m[6 + k]);
    sp[i] = real(s[i]);
  }
  DeviceBuffer<Real3> dF, dT, U, W;
  DeviceBuffer<real> dS, dsp, E, P;
  dF.copyFromHost(F), dT.copyFromHost(T), dS.copyFromHost(S), dsp.copyFromHost(sp);
  if (part == Part::wave)
    se.applyWaveSpaceWithPressure(dF, dT, dS, dsp, U, W, E, P);
  else if (part == Part::real)
    se.applyRealSpaceWithPressure(dF, dT, dS, dsp, U, W, E, P);
  else
    se.applyWithPressure(dF, dT, dS, dsp, U, W, E, P);
  if (chosen) *chosen = se.chosen();
  const std::vector<Real3> u = U.toHost(), w = W.toHost();
  const std::vector<real> e = E.toHost(), pr = P.toHost();
  std::vector<double> y;
  for (int i = 0; i < n; ++i) {
    for (double v : {u[i].x, u[i].y, u[i].z, w[i].x, w[i].y, w[i].z}) y.push_back(v);
    for (int k = 0; k < 5; ++k) y.push_back(e[5 * i + k]);
    y.push_back(pr[i]);
  }
  return y;
}

}  // namespace

// Wave space alone at M = 64, ξa₁ = 0.1, m = √(πP) (the setting of Fig. 2b) with the pressure
// moments: e∞,r of every row, the pressure row P included, decays exponentially in P.
TEST(SpectralEwaldFTSPressure, WaveSpaceErrorDecaysExponentiallyInP) {
  const double xi = 0.1;
  const std::vector<double> s = unitPressureMoments(50, 4);
  for (double strain : {0.0, 0.5}) {
    const Baseline b = baseline(strain, 11);
    const std::vector<double> want = referencePressureProduct(b, s, true, xi);
    std::printf("pressure, strain %.1f, M = 64, xi a1 = 0.1: e_inf,r of the wave-space part\n", strain);
    std::printf("   P   hybrid U    hybrid W    hybrid E    hybrid P  (P scaled) | real-space-approach E, P\n");
    std::map<int, PressureErrors> hybrid;
    for (int P : {5, 7, 9, 11, 13, 15}) {
      SpectralEwaldFTS::Parameters p;
      p.grid = 64, p.support = P, p.xi = xi, p.rCut = 5;
      const PressureErrors eh = pressureErrors(runSEPressure(b, s, p, Part::wave), want);
      p.faxen = SpectralEwaldFTS::Faxen::realSpace;
      const PressureErrors er = pressureErrors(runSEPressure(b, s, p, Part::wave), want);
      hybrid[P] = eh;
      std::printf("  %2d  %.3e  %.3e  %.3e  %.3e (%.3e) | %.3e  %.3e\n", P, eh.fts.U, eh.fts.W, eh.fts.E, eh.P, eh.Pscaled,
                  er.fts.E, er.P);
    }
    const double floor = doublePrecision ? 1e-12 : 3e-5;
    for (int P : {5, 7, 9, 11}) {
      if (hybrid[P].max() < 10 * floor) continue;
      EXPECT_LT(hybrid[P + 2].max(), hybrid[P].max() / 3) << "P = " << P << ", strain " << strain;
    }
    // U, Ω, E as for FTS; the pressure row is as accurate relative to its scale (max_i |P_i*|), but
    // its per-sphere e∞,r is ~20x larger: a scalar row has spheres with unluckily small |P_i*|
    EXPECT_LE(hybrid[13].fts.max(), 1e-4) << "strain " << strain;
    EXPECT_LE(hybrid[13].Pscaled, 1e-4) << "strain " << strain;
    EXPECT_LE(hybrid[13].P, 1e-3) << "strain " << strain;
  }
}

// The whole operator with the pressure option at automatic parameters: e∞,r of U, Ω, E and of the
// pressure row against the reference meet the requested tolerance (baseline, γ = 0 and 0.5).
TEST(SpectralEwaldFTSPressure, WholeOperatorMeetsTheTolerance) {
  const std::vector<double> tolerances = doublePrecision ? std::vector<double>{1e-3, 1e-5} : std::vector<double>{1e-3, 1e-4};
  const std::vector<double> s = unitPressureMoments(50, 4);
  for (double strain : {0.0, 0.5}) {
    const Baseline b = baseline(strain, 11);
    const std::vector<double>& want = fullPressureReference(strain);
    for (double tol : tolerances) {
      SpectralEwaldFTS::Parameters p;
      p.tolerance = tol;
      SpectralEwaldFTS::Chosen c;
      const PressureErrors e = pressureErrors(runSEPressure(b, s, p, Part::whole, &c), want);
      std::printf("pressure, strain %.1f tolerance %.0e: xi a1 = %.3f r_c = %.2f M = %d P = %d | e U %.2e W %.2e E %.2e P %.2e\n",
                  strain, tol, c.xi, c.rCut, c.grid, c.support, e.fts.U, e.fts.W, e.fts.E, e.P);
      EXPECT_LE(e.fts.max(), tol) << "strain " << strain << " tolerance " << tol;
      EXPECT_LE(e.P, tol) << "strain " << strain << " tolerance " << tol;
    }
  }
}

// The option changes nothing for FTS users: with it on, apply() gives what it gives with it off, and
// applyWithPressure(s = 0) the same U, Ω, E; with the option off applyWithPressure is refused.
TEST(SpectralEwaldFTSPressure, OffChangesNothingAndOnAgreesWithoutMoments) {
  const Baseline b = baseline(0.5, 11);
  SpectralEwaldFTS::Parameters p;
  p.tolerance = 1e-4;
  const SERun off = runSE(b, p, Part::whole);
  p.pressure = true;
  const SERun on = runSE(b, p, Part::whole);
  const std::vector<double> zero = runSEPressure(b, std::vector<double>(50, 0.0), p, Part::whole);
  std::vector<double> zero11;
  for (int i = 0; i < 50; ++i)
    for (int q = 0; q < 11; ++q) zero11.push_back(zero[12 * i + q]);
  const Errors e1 = errors(on.y, off.y), e2 = errors(zero11, off.y);
  std::printf("pressure on vs off, apply(): %.1e; applyWithPressure(s = 0) vs apply(): %.1e\n", e1.max(), e2.max());
  EXPECT_LE(e1.max(), doublePrecision ? 1e-13 : 1e-6);
  EXPECT_LE(e2.max(), doublePrecision ? 1e-13 : 1e-6);
  // refused when off, and on a wrong size
  System system{System::Parameters{7, 0, "warning"}};
  ParticleData particles(system, 50);
  particles.setPositions(b.x);
  particles.setRadii(std::vector<real>(b.a.begin(), b.a.end()));
  p.pressure = false;
  SpectralEwaldFTS se(p);
  se.setConfiguration(particles, b.box, eta);
  DeviceBuffer<Real3> F(50), T(50), U, W;
  DeviceBuffer<real> S(250), sp(50), E, P;
  F.fillZero(system.stream()), T.fillZero(system.stream()), S.fillZero(system.stream()), sp.fillZero(system.stream());
  EXPECT_NE(messageOf([&] { se.applyWithPressure(F, T, S, sp, U, W, E, P); }).find("pressure moment is off"), std::string::npos);
  p.pressure = true;
  SpectralEwaldFTS se2(p);
  se2.setConfiguration(particles, b.box, eta);
  DeviceBuffer<real> few(3);
  EXPECT_NE(messageOf([&] { se2.applyWithPressure(F, T, S, few, U, W, E, P); }).find("3 pressure moments for 50"),
            std::string::npos);
}

// The documented asymmetry (GrandMobilityFTS.h): pf_ij = 3 up_ji^T, ps_ij = 3 ep_ji^T, so with the
// pressure row weighted by 1/3 the operator is symmetric. With the real-space-approach gather (the
// exact adjoint of spread) this holds for the SE operator to rounding, wave space and real space
// alike: y·D𝔐x = x·D𝔐y with D = diag(1, ..., 1, 1/3), while y·𝔐x ≠ x·𝔐y.
TEST(SpectralEwaldFTSPressure, OperatorHasTheDocumentedAsymmetry) {
  const Baseline b = baseline(0.5, 3);
  System system{System::Parameters{7, 0, "warning"}};
  const int n = int(b.x.size());
  ParticleData particles(system, n);
  particles.setPositions(b.x);
  particles.setRadii(std::vector<real>(b.a.begin(), b.a.end()));
  SpectralEwaldFTS::Parameters p;
  p.grid = 24, p.support = 9, p.xi = 0.4, p.rCut = 6, p.faxen = SpectralEwaldFTS::Faxen::realSpace, p.pressure = true;
  SpectralEwaldFTS se(p);
  se.setConfiguration(particles, b.box, eta);
  std::mt19937 rng(8);
  std::normal_distribution<double> normal;
  struct Moments {
    std::vector<Real3> F, T;
    std::vector<real> S, s;
  };
  auto random = [&] {
    Moments m;
    m.F.resize(n), m.T.resize(n), m.S.resize(5 * n), m.s.resize(n);
    for (int i = 0; i < n; ++i) {
      m.F[i] = {real(normal(rng)), real(normal(rng)), real(normal(rng))};
      m.T[i] = {real(normal(rng)), real(normal(rng)), real(normal(rng))};
      for (int k = 0; k < 5; ++k) m.S[5 * i + k] = real(normal(rng));
      m.s[i] = real(normal(rng));
    }
    return m;
  };
  const Moments x = random(), y = random();
  for (int part = 0; part < 2; ++part) {
    std::vector<double> out[2];
    for (int k = 0; k < 2; ++k) {
      const Moments& m = k == 0 ? x : y;
      DeviceBuffer<Real3> dF(m.F), dT(m.T), U, W;
      DeviceBuffer<real> dS(m.S), ds(m.s), E, P;
      if (part == 0)
        se.applyWaveSpaceWithPressure(dF, dT, dS, ds, U, W, E, P);
      else
        se.applyRealSpaceWithPressure(dF, dT, dS, ds, U, W, E, P);
      const std::vector<Real3> u = U.toHost(), w = W.toHost();
      const std::vector<real> e = E.toHost(), pr = P.toHost();
      for (int i = 0; i < n; ++i) {
        for (double v : {u[i].x, u[i].y, u[i].z, w[i].x, w[i].y, w[i].z}) out[k].push_back(v);
        for (int q = 0; q < 5; ++q) out[k].push_back(e[5 * i + q]);
        out[k].push_back(pr[i]);
      }
    }
    // inner products: weighted (D) and plain
    auto inner = [&](const Moments& m, const std::vector<double>& o, double pressureWeight, double& magnitude) {
      double sum = 0;
      magnitude = 0;
      for (int i = 0; i < n; ++i) {
        const double v[12] = {m.F[i].x, m.F[i].y, m.F[i].z, m.T[i].x, m.T[i].y, m.T[i].z,
                              m.S[5 * i], m.S[5 * i + 1], m.S[5 * i + 2], m.S[5 * i + 3], m.S[5 * i + 4], m.s[i]};
        for (int q = 0; q < 12; ++q) {
          const double t = v[q] * o[12 * i + q] * (q == 11 ? pressureWeight : 1.0);
          sum += t, magnitude += std::fabs(t);
        }
      }
      return sum;
    };
    double m1, m2;
    const double yx = inner(y, out[0], 1.0 / 3, m1), xy = inner(x, out[1], 1.0 / 3, m2);
    const double yxPlain = inner(y, out[0], 1.0, m1), xyPlain = inner(x, out[1], 1.0, m2);
    const double scale = std::max(m1, m2);
    std::printf("%s: |y.D M x - x.D M y| / scale %.1e; unweighted %.1e\n", part == 0 ? "wave space" : "real space",
                std::fabs(yx - xy) / scale, std::fabs(yxPlain - xyPlain) / scale);
    EXPECT_NEAR(yx, xy, (doublePrecision ? 1e-11 : 1e-4) * scale) << "part " << part;
    EXPECT_GT(std::fabs(yxPlain - xyPlain), 1e-3 * scale) << "part " << part;
  }
}
