// StokesianDynamicsSolver (SEASD Eqs. (53)-(59)): the nested GMRES solution of the SD mobility
// problem against dense direct solves in double of the same resistance model, and the two-body
// exactness of SD (𝔐⁻¹ + R^nf = R^exact for two spheres in free space); SEASD-nf's Table 1 fits.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "Interactor/DenseGrandMobility.h"
#include "Interactor/FreeSpaceFTSMobility.h"
#include "Interactor/lubrication/NearFieldResistance.h"
#include "Interactor/seasd/MeanFieldDiffusivities.h"
#include "Interactor/seasd/StokesianDynamicsSolver.h"
#include "Interactor/spectralewald/SpectralEwaldFTS.h"
#include "core/Box.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Error.h"
#include "reference/PeriodicFTSEwald.h"

using namespace stokesian;

namespace {

constexpr bool doublePrecision = sizeof(real) == 8;

// R^nf (or R^exact) of a NearFieldResistance as a dense 11N x 11N matrix, interleaved per sphere:
// rows [F T S], columns [U W x_E] (NearFieldResistance.h).
Eigen::MatrixXd denseNearField(const NearFieldResistance& R) {
  const lubrication::NearFieldMatrixHost h = R.toHost();
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(11 * h.n, 11 * h.n);
  for (int i = 0; i < h.n; ++i)
    for (int k = h.rowStart[i]; k < h.rowStart[i + 1]; ++k) {
      const int j = h.column[k];
      for (int a = 0; a < 6; ++a) {
        for (int b = 0; b < 6; ++b) D(11 * i + a, 11 * j + b) = h.fu[k * 36 + 6 * a + b];
        for (int b = 0; b < 5; ++b) D(11 * i + a, 11 * j + 6 + b) = h.fe[k * 30 + 5 * a + b];
      }
      for (int a = 0; a < 5; ++a) {
        for (int b = 0; b < 6; ++b) D(11 * i + 6 + a, 11 * j + b) = h.su[k * 30 + 6 * a + b];
        for (int b = 0; b < 5; ++b) D(11 * i + 6 + a, 11 * j + 6 + b) = h.se[k * 25 + 5 * a + b];
      }
    }
  return D;
}

// The mobility problem of a dense FTS resistance R (interleaved, rows [F T S], columns [U W x_E]):
// R_FU x = F^P - R_FE x_E, S = R_SU x + R_SE x_E, with x_E = -E∞ on every sphere.
struct DenseSolution {
  Eigen::VectorXd x;  // 6N interleaved [U W]
  Eigen::VectorXd S;  // 5N
};
DenseSolution solveDense(const Eigen::MatrixXd& R, const Eigen::VectorXd& forcing6, const std::array<double, 5>& E) {
  const int n = int(R.rows()) / 11;
  std::vector<int> ft, s;
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 6; ++c) ft.push_back(11 * i + c);
    for (int c = 0; c < 5; ++c) s.push_back(11 * i + 6 + c);
  }
  Eigen::MatrixXd RFU(6 * n, 6 * n), RFE(6 * n, 5 * n), RSU(5 * n, 6 * n), RSE(5 * n, 5 * n);
  for (int a = 0; a < 6 * n; ++a) {
    for (int b = 0; b < 6 * n; ++b) RFU(a, b) = R(ft[a], ft[b]);
    for (int b = 0; b < 5 * n; ++b) RFE(a, b) = R(ft[a], s[b]);
  }
  for (int a = 0; a < 5 * n; ++a) {
    for (int b = 0; b < 6 * n; ++b) RSU(a, b) = R(s[a], ft[b]);
    for (int b = 0; b < 5 * n; ++b) RSE(a, b) = R(s[a], s[b]);
  }
  Eigen::VectorXd xE(5 * n);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 5; ++c) xE(5 * i + c) = -E[c];
  DenseSolution out;
  out.x = RFU.fullPivLu().solve(forcing6 - RFE * xE);
  out.S = RSU * out.x + RSE * xE;
  return out;
}

// 𝔐 of FreeSpaceFTSMobility (interleaved [U W E] x [F T S]) for the particles' positions and radii.
Eigen::MatrixXd denseFarField(ParticleData& particles, double eta) {
  const std::vector<Real3> x = particles.positions().toHost();
  const std::vector<real> a = particles.radii().toHost();
  std::vector<Double3> p;
  for (const Real3& r : x) p.push_back({double(r.x), double(r.y), double(r.z)});
  const FreeSpaceFTSMobility M(p, std::vector<double>(a.begin(), a.end()), eta);
  const std::vector<double> d = M.dense();
  const int D = 11 * int(x.size());
  Eigen::MatrixXd out(D, D);
  for (int r = 0; r < D; ++r)
    for (int c = 0; c < D; ++c) out(r, c) = d[std::size_t(r) * D + c];
  return out;
}

struct Problem {
  std::vector<Real3> force, torque;
  std::array<double, 5> strain;
  Eigen::VectorXd forcing6;  // interleaved [F T] per sphere
};
Problem randomProblem(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Problem p;
  p.forcing6.resize(6 * n);
  for (int i = 0; i < n; ++i) {
    const Real3 f{real(g(rng)), real(g(rng)), real(g(rng))}, t{real(g(rng)), real(g(rng)), real(g(rng))};
    p.force.push_back(f), p.torque.push_back(t);
    const double v[6] = {f.x, f.y, f.z, t.x, t.y, t.z};
    for (int c = 0; c < 6; ++c) p.forcing6(6 * i + c) = v[c];
  }
  for (double& e : p.strain) e = 0.3 * g(rng);
  return p;
}

struct Solved {
  Eigen::VectorXd x, S;
  StokesianDynamicsSolver::Result result;
};
Solved solveSD(ParticleData& particles, GrandMobility& far, const NearFieldResistance& near, double eta,
               const Problem& pr, StokesianDynamicsSolver::Parameters sp) {
  StokesianDynamicsSolver solver(particles, sp);
  DeviceBuffer<Real3> F(pr.force), T(pr.torque), U, W;
  DeviceBuffer<real> S;
  Solved out;
  out.result = solver.solve(far, near, eta, F, T, pr.strain, U, W, S);
  const std::vector<Real3> u = U.toHost(), w = W.toHost();
  const std::vector<real> s = S.toHost();
  const int n = particles.size();
  out.x.resize(6 * n), out.S.resize(5 * n);
  for (int i = 0; i < n; ++i) {
    const double v[6] = {u[i].x, u[i].y, u[i].z, w[i].x, w[i].y, w[i].z};
    for (int c = 0; c < 6; ++c) out.x(6 * i + c) = v[c];
    for (int c = 0; c < 5; ++c) out.S(5 * i + c) = s[5 * i + c];
  }
  return out;
}

double relative(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).norm() / b.norm(); }

}  // namespace

// Two spheres (λ = 2) in free space, in lubrication range: 𝔐 = M^ff_2body exactly, so SD's
// 𝔐⁻¹ + R^nf is the exact two-sphere resistance (the tabulated series of NearFieldResistance with
// subtractFarField = false) and the SD velocities and stresslets must be those of R^exact.
TEST(StokesianDynamicsSolver, TwoSpheresRecoverTheExactTwoBodyResistance) {
  System system{System::Parameters{3, 0, "warning"}};
  const double eta = 0.8;
  for (double s : {2.02, 2.5, 3.5}) {
    ParticleData particles(system, 2);
    const double a1 = 1, a2 = 2, r = s * (a1 + a2) / 2;
    const Double3 d{0.48, -0.6, 0.64};  // unit
    particles.setPositions({{0, 0, 0}, {real(r * d.x), real(r * d.y), real(r * d.z)}});
    particles.setRadii(std::vector<real>{real(a1), real(a2)});
    const Box box = Box::periodic(200);  // only the pair within s < 4 matters
    NearFieldResistance::Parameters np;
    NearFieldResistance near(particles, np);
    near.assemble(box, eta);
    np.subtractFarField = false;
    NearFieldResistance exact(particles, np);
    exact.assemble(box, eta);
    const Problem pr = randomProblem(2, 5);
    StokesianDynamicsSolver::Parameters sp;
    sp.tolerance = doublePrecision ? 1e-9 : 1e-4;
    DenseGrandMobility far(particles, eta);
    const Solved sd = solveSD(particles, far, near, eta, pr, sp);
    const DenseSolution want = solveDense(denseNearField(exact), pr.forcing6, pr.strain);
    const double eU = relative(sd.x, want.x), eS = relative(sd.S, want.S);
    std::printf("[ SD       ] two spheres s = %.2f: outer %d, inner %d (%d solves), residual %.1e | U error %.1e, S error %.1e\n",
                s, sd.result.outerIterations, sd.result.innerIterations, sd.result.innerSolves,
                sd.result.relativeResidual, eU, eS);
    // The tables interpolate the series to ~1e-6 relative; float solves to 1e-5 (κ ~ 1/ξ near contact).
    const double bound = doublePrecision ? 1e-5 : 2e-3;
    EXPECT_LT(eU, bound) << "s = " << s;
    EXPECT_LT(eS, bound) << "s = " << s;
  }
}

// A random polydisperse free-space suspension (N = 24, bidisperse λ = 2, close pairs): the nested
// iteration of Eqs. (57)-(58) solves R = 𝔐⁻¹ + R^nf to the requested tolerance, compared with the
// dense direct solve of the same R in double; the block-diagonal preconditioner (59) needs fewer
// 𝔐 products.
TEST(StokesianDynamicsSolver, NestedIterationSolvesTheDenseResistanceProblem) {
  System system{System::Parameters{3, 0, "warning"}};
  const double eta = 1.1;
  const int n = 24;
  // Spheres on a jittered lattice of spacing 3.4 (contacts between a = 1 and 2 at 3: gaps 0.1-2).
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  std::vector<Real3> x;
  std::vector<real> a;
  for (int i = 0; i < n; ++i) {
    x.push_back({real(3.4 * (i % 3) + jitter(rng)), real(3.4 * ((i / 3) % 4) + jitter(rng)),
                 real(3.4 * (i / 12) + jitter(rng))});
    a.push_back(i % 3 == 1 ? real(1.25) : real(1));
  }
  ParticleData particles(system, n);
  particles.setPositions(x);
  particles.setRadii(a);
  NearFieldResistance near(particles);
  near.assemble(Box::periodic(300), eta);
  const Problem pr = randomProblem(n, 9);
  const Eigen::MatrixXd R = denseFarField(particles, eta).inverse() + denseNearField(near);
  const DenseSolution want = solveDense(R, pr.forcing6, pr.strain);
  int iterations[2] = {0, 0};
  for (bool preconditioned : {true, false}) {
    StokesianDynamicsSolver::Parameters sp;
    sp.tolerance = doublePrecision ? 1e-8 : 1e-4;
    sp.preconditioned = preconditioned;
    DenseGrandMobility far(particles, eta);
    const Solved sd = solveSD(particles, far, near, eta, pr, sp);
    const double eU = relative(sd.x, want.x), eS = relative(sd.S, want.S);
    std::printf("[ SD       ] N = %d %s: outer %d, inner %d (%d solves) | U error %.1e, S error %.1e\n", n,
                preconditioned ? "preconditioned  " : "unpreconditioned", sd.result.outerIterations,
                sd.result.innerIterations, sd.result.innerSolves, eU, eS);
    // The outer residual bounds the error times the conditioning of 𝔐̃ (~10-100 here).
    const double bound = 100 * sp.tolerance;
    EXPECT_LT(eU, bound);
    EXPECT_LT(eS, bound);
    iterations[preconditioned ? 0 : 1] = sd.result.outerIterations;
  }
  EXPECT_LE(iterations[0], iterations[1]);
}

// A sheared periodic bidisperse suspension with the Spectral Ewald far field: the SD solution
// matches the dense direct solve of 𝔐_Ewald⁻¹ + R^nf, 𝔐_Ewald the converged double Ewald sum of the
// test reference (test/reference/PeriodicFTSEwald.h), to the far-field tolerance.
TEST(StokesianDynamicsSolver, PeriodicShearedSuspensionWithTheSpectralEwaldFarField) {
  System system{System::Parameters{3, 0, "warning"}};
  const double eta = 0.9, L = 16, strain = 0.3;  // half the face spacing > the lubrication cutoff 2(a_i + a_j)
  const Box box = Box::periodic(real(L)).sheared(real(strain));
  const int n = 30;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  std::vector<Real3> x;
  std::vector<real> a;
  while (int(x.size()) < n) {
    const real ai = x.size() % 2 ? real(1.5) : real(1);
    const Real3 c{real(unit(rng) * L), real(unit(rng) * L), real(unit(rng) * L)};
    bool ok = true;
    for (std::size_t j = 0; j < x.size() && ok; ++j) {
      const Real3 d = box.minimumImage(c - x[j]);
      ok = std::sqrt(double(norm2(d))) > 1.05 * (ai + a[j]);
    }
    if (ok) x.push_back(c), a.push_back(ai);
  }
  ParticleData particles(system, n);
  particles.setPositions(x);
  particles.setRadii(a);
  NearFieldResistance near(particles);
  near.assemble(box, eta);
  SpectralEwaldFTS::Parameters ep;
  ep.tolerance = doublePrecision ? 1e-8 : 1e-5;
  SpectralEwaldFTS far(ep);
  far.setConfiguration(particles, box, eta);
  // The dense periodic reference, in storage order.
  namespace ref = stokesian::reference;
  ref::PeriodicFTSEwald::Parameters rp = ref::PeriodicFTSEwald::box(box);
  rp.viscosity = eta;
  const ref::PeriodicFTSEwald ewald(rp);
  const std::vector<Real3> xs = particles.positions().toHost();
  const std::vector<real> as = particles.radii().toHost();
  std::vector<ref::Vec3> xr;
  for (const Real3& r : xs) xr.push_back({double(r.x), double(r.y), double(r.z)});
  const std::vector<double> Md = ewald.dense(xr, std::vector<double>(as.begin(), as.end()));
  Eigen::MatrixXd M(11 * n, 11 * n);
  for (int r = 0; r < 11 * n; ++r)
    for (int c = 0; c < 11 * n; ++c) M(r, c) = Md[std::size_t(r) * 11 * n + c];
  const Problem pr = randomProblem(n, 21);
  const DenseSolution want = solveDense(M.inverse() + denseNearField(near), pr.forcing6, pr.strain);
  StokesianDynamicsSolver::Parameters sp;
  sp.tolerance = doublePrecision ? 1e-8 : 1e-4;
  const Solved sd = solveSD(particles, far, near, eta, pr, sp);
  const double eU = relative(sd.x, want.x), eS = relative(sd.S, want.S);
  std::printf("[ SD       ] periodic sheared N = %d (SE grid %d, P %d): outer %d, inner %d | U error %.1e, S error %.1e\n", n,
              far.chosen().grid, far.chosen().support, sd.result.outerIterations, sd.result.innerIterations, eU, eS);
  // SE's own error (its tolerance) and the outer residual, times the conditioning of 𝔐̃.
  const double bound = 100 * std::max(ep.tolerance, sp.tolerance);
  EXPECT_LT(eU, bound);
  EXPECT_LT(eS, bound);
}

TEST(StokesianDynamicsSolver, RejectsBadInput) {
  System system{System::Parameters{3, 0, "warning"}};
  ParticleData particles(system, 2);
  particles.setPositions({{0, 0, 0}, {real(2.5), 0, 0}});
  particles.setRadii(1);
  StokesianDynamicsSolver::Parameters sp;
  sp.tolerance = 2;
  EXPECT_THROW(StokesianDynamicsSolver(particles, sp), InvalidArgument);
  sp = {};
  sp.lambda = -1;
  EXPECT_THROW(StokesianDynamicsSolver(particles, sp), InvalidArgument);
  sp = {};
  sp.tolerance = 1e-17;  // below what GMRES can reach in either precision
  EXPECT_THROW(StokesianDynamicsSolver(particles, sp), InvalidArgument);
  NearFieldResistance near(particles);
  near.assemble(Box::periodic(50), 1);
  DenseGrandMobility far(particles, 1);
  StokesianDynamicsSolver solver(particles, StokesianDynamicsSolver::Parameters{});
  DeviceBuffer<Real3> F(std::vector<Real3>(3)), T(std::vector<Real3>(2)), U, W;
  DeviceBuffer<real> S;
  EXPECT_THROW(solver.solve(far, near, 1, F, T, {}, U, W, S), InvalidArgument);  // 3 forces for 2 spheres
  DeviceBuffer<Real3> F2(std::vector<Real3>(2));
  EXPECT_THROW(solver.solve(far, near, 0, F2, T, {}, U, W, S), InvalidArgument);  // viscosity 0
}

// SEASD-nf's Table 1 fits (λ = 2, y₂ = 0.5) at φ = 0.45 and 0.2 against the values the reading
// guide evaluates from them independently (shared/papers/notes/seasd-reading-guide.md §9, to the 3
// digits printed there), and the mean-field self mobility built on them.
TEST(MeanFieldDiffusivities, Table1FitsGiveTheGuideValues) {
  const auto table = seasd::bidisperseTable1();
  const double want45[4] = {0.535, 0.428, 0.872, 0.712}, want20[4] = {0.767, 0.699, 0.953, 0.881};
  for (int s = 0; s < 2; ++s) {
    EXPECT_NEAR(table[s].translation.at(0.45), want45[s], 6e-4) << "species " << s + 1;
    EXPECT_NEAR(table[s].rotation.at(0.45), want45[2 + s], 6e-4) << "species " << s + 1;
    EXPECT_NEAR(table[s].translation.at(0.2), want20[s], 6e-4) << "species " << s + 1;
    EXPECT_NEAR(table[s].rotation.at(0.2), want20[2 + s], 6e-4) << "species " << s + 1;
    EXPECT_DOUBLE_EQ(table[s].translation.at(0), 1.0);
  }
  const double eta = 0.7, a = 2;
  const seasd::MeanFieldSelfMobility m = seasd::meanFieldSelfMobility(table[1], a, eta, 0.45);
  EXPECT_NEAR(m.translation * 6 * pi * eta * a, 0.428, 6e-4);
  EXPECT_NEAR(m.rotation * 8 * pi * eta * a * a * a, 0.712, 6e-4);
  EXPECT_NEAR(m.strain, 3 / (20 * pi * eta * a * a * a), 1e-15);
  EXPECT_THROW(table[0].translation.at(0.7), InvalidArgument);  // beyond the fitted range
  EXPECT_THROW(seasd::meanFieldSelfMobility(table[0], -1, eta, 0.3), InvalidArgument);
}
