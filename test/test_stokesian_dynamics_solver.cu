// StokesianDynamicsSolver (SEASD Eqs. (53)-(59)): the nested GMRES solution of the SD mobility
// problem against dense direct solves in double of the same resistance model, and the two-body
// exactness of SD (𝔐⁻¹ + R^nf = R^exact for two spheres in free space); the pressure moments by the
// ordering rule (SEASD Sec. 2.3) likewise; both inner preconditioners (block-Jacobi and the paper's
// IC0 after RCM, Sec. 4.1) giving the same solution, with their iterations and timings; SEASD-nf's
// Table 1 fits.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <chrono>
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
#include "io/InitialConfigurations.h"
#include "utils/Error.h"
#include "utils/SymmetricTraceless.h"
#include "ErrorTesting.h"
#include "ResistanceTesting.h"
#include "reference/AxisymmetricSpheres.h"
#include "reference/PeriodicFTSEwald.h"

using namespace stokesian;

namespace {

constexpr bool doublePrecision = sizeof(real) == 8;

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
  Eigen::VectorXd pressure;  // N, when requested
  StokesianDynamicsSolver::Result result;
};
Solved solveSD(ParticleData& particles, GrandMobility& far, const NearFieldResistance& near, double eta,
               const Problem& pr, StokesianDynamicsSolver::Parameters sp, bool withPressure = false) {
  StokesianDynamicsSolver solver(particles, sp);
  DeviceBuffer<Real3> F(pr.force), T(pr.torque), U, W;
  DeviceBuffer<real> S, Sp;
  Solved out;
  out.result = solver.solve(far, near, eta, F, T, pr.strain, 0, U, W, S, withPressure ? &Sp : nullptr);
  const std::vector<Real3> u = U.toHost(), w = W.toHost();
  const std::vector<real> s = S.toHost();
  const int n = particles.size();
  out.x.resize(6 * n), out.S.resize(5 * n);
  for (int i = 0; i < n; ++i) {
    const double v[6] = {u[i].x, u[i].y, u[i].z, w[i].x, w[i].y, w[i].z};
    for (int c = 0; c < 6; ++c) out.x(6 * i + c) = v[c];
    for (int c = 0; c < 5; ++c) out.S(5 * i + c) = s[5 * i + c];
  }
  if (withPressure) {
    const std::vector<real> p = Sp.toHost();
    out.pressure.resize(n);
    for (int i = 0; i < n; ++i) out.pressure(i) = p[i];
  }
  return out;
}

// ---- Pressure moments (SEASD Sec. 2.3) --------------------------------------------------------------

// The near-field pressure rows of a NearFieldResistance (PU, PE) as a dense N x 11N matrix,
// columns interleaved [U W x_E] per sphere (x_C = 0: no expansion).
Eigen::MatrixXd denseNearFieldPressure(const NearFieldResistance& R) {
  const lubrication::NearFieldMatrixHost h = R.toHost();
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(h.n, 11 * h.n);
  for (int i = 0; i < h.n; ++i)
    for (int k = h.rowStart[i]; k < h.rowStart[i + 1]; ++k) {
      const int j = h.column[k];
      for (int b = 0; b < 6; ++b) D(i, 11 * j + b) = h.pu[k * 6 + b];
      for (int b = 0; b < 5; ++b) D(i, 11 * j + 6 + b) = h.pe[k * 5 + b];
    }
  return D;
}

// From a compressible 𝔐 (row-major (12N)², rows 12i + [U Ω E P], columns 12j + [F T S s]): the FTS
// part (11N, interleaved) and the interaction pressure-moment rows 4πa_i³p'(x_i) = -(16/3)πηa_i³ P_i
// (GrandMobility.h; the factor is checked against Eq. (31) directly below), N x 11N.
struct CompressibleFarField {
  Eigen::MatrixXd M, pressure;
};
CompressibleFarField splitCompressible(const std::vector<double>& m12, const std::vector<real>& a, double eta) {
  const int n = int(a.size()), m = 12 * n;
  CompressibleFarField out{Eigen::MatrixXd(11 * n, 11 * n), Eigen::MatrixXd(n, 11 * n)};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int q = 0; q < 11; ++q) {
        for (int p = 0; p < 11; ++p) out.M(11 * i + p, 11 * j + q) = m12[std::size_t(12 * i + p) * m + 12 * j + q];
        const double ai = a[i];
        out.pressure(i, 11 * j + q) = -16.0 / 3 * pi * eta * ai * ai * ai * m12[std::size_t(12 * i + 11) * m + 12 * j + q];
      }
  return out;
}

// z = [x_i; x_E] per sphere (11N interleaved; x 6N interleaved, x_E = -E∞).
Eigen::VectorXd rigidBodyData(const Eigen::VectorXd& x6, const std::array<double, 5>& E) {
  const int n = int(x6.size()) / 6;
  Eigen::VectorXd z(11 * n);
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 6; ++c) z(11 * i + c) = x6(6 * i + c);
    for (int c = 0; c < 5; ++c) z(11 * i + 6 + c) = -E[c];
  }
  return z;
}

// The ordering rule in dense form: with x the dense solution and z = [x; x_E], the far-field
// moments [F^ff T^ff S^ff] = 𝔐⁻¹z (Eq. (56)), and s = (far-field pressure rows)·𝔐⁻¹z +
// (near-field pressure rows)·z.
Eigen::VectorXd densePressureMoments(const CompressibleFarField& far, const Eigen::MatrixXd& nearPressure,
                                     const Eigen::VectorXd& x6, const std::array<double, 5>& E) {
  const Eigen::VectorXd z = rigidBodyData(x6, E);
  return far.pressure * far.M.fullPivLu().solve(z) + nearPressure * z;
}

// x (6N interleaved) and x_E = -E∞ as NearFieldResistance's double vectors.
struct NearFieldInput {
  std::vector<double> uw, xE;
};
NearFieldInput nearFieldInput(const Eigen::VectorXd& x6, const std::array<double, 5>& E) {
  const int n = int(x6.size()) / 6;
  NearFieldInput in{std::vector<double>(x6.data(), x6.data() + 6 * n), std::vector<double>(5 * std::size_t(n))};
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 5; ++c) in.xE[5 * i + c] = -E[c];
  return in;
}

// Spheres on a jittered lattice (2 x 4 x 2 sites, spacing 3.4), radii 1 and 1.25: gaps 0.6-1.6 at the
// nearest sites, so that most neighbours are in lubrication range.
void jitteredLattice(ParticleData& particles, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-0.25, 0.25);
  std::vector<Real3> x;
  std::vector<real> a;
  for (int i = 0; i < particles.size(); ++i) {
    x.push_back({real(3.4 * (i % 2) + jitter(rng)), real(3.4 * ((i / 2) % 4) + jitter(rng)),
                 real(3.4 * (i / 8) + jitter(rng))});
    a.push_back(i % 3 == 1 ? real(1.25) : real(1));
  }
  particles.setPositions(x);
  particles.setRadii(a);
}

// A sheared periodic suspension of n random non-overlapping spheres (radii alternating 1 and
// largeRadius, gaps above 5% of contact), with the near field and the Spectral Ewald far field
// (tolerance 1e-8 in double, 1e-5 in float; optionally with pressure moments) configured, and the
// converged double Ewald reference (test/reference/PeriodicFTSEwald.h) with the positions and
// radii in storage order.
struct ShearedSuspension {
  const double eta = 0.9;
  Box box;
  ParticleData particles;
  NearFieldResistance near;
  SpectralEwaldFTS::Parameters farParameters;
  SpectralEwaldFTS far;
  stokesian::reference::PeriodicFTSEwald ewald;
  std::vector<stokesian::reference::Vec3> x;
  std::vector<double> a;

  ShearedSuspension(System& system, int n, double L, double strain, double largeRadius, unsigned seed, bool pressure)
      : box(Box::periodic(real(L)).sheared(real(strain))),
        particles(system, n),
        near(particles),
        farParameters(farFieldParameters(pressure)),
        far(farParameters),
        ewald(referenceParameters(box, eta)) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unit(-0.5, 0.5);
    std::vector<Real3> xs;
    std::vector<real> as;
    while (int(xs.size()) < n) {
      const real ai = xs.size() % 2 ? real(largeRadius) : real(1);
      const Real3 c{real(unit(rng) * L), real(unit(rng) * L), real(unit(rng) * L)};
      bool ok = true;
      for (std::size_t j = 0; j < xs.size() && ok; ++j) ok = std::sqrt(double(norm2(box.minimumImage(c - xs[j])))) > 1.05 * (ai + as[j]);
      if (ok) xs.push_back(c), as.push_back(ai);
    }
    particles.setPositions(xs);
    particles.setRadii(as);
    near.assemble(box, eta);
    far.setConfiguration(particles, box, eta);
    for (const Real3& r : particles.positions().toHost()) x.push_back({double(r.x), double(r.y), double(r.z)});
    for (real r : particles.radii().toHost()) a.push_back(r);
  }
  // The converged double Ewald grand mobility, 11N x 11N in storage order.
  Eigen::MatrixXd denseReference() const {
    const int n = particles.size();
    const std::vector<double> Md = ewald.dense(x, a);
    Eigen::MatrixXd M(11 * n, 11 * n);
    for (int r = 0; r < 11 * n; ++r)
      for (int c = 0; c < 11 * n; ++c) M(r, c) = Md[std::size_t(r) * 11 * n + c];
    return M;
  }
  static SpectralEwaldFTS::Parameters farFieldParameters(bool pressure) {
    SpectralEwaldFTS::Parameters p;
    p.tolerance = doublePrecision ? 1e-8 : 1e-5;
    p.pressure = pressure;
    return p;
  }
  static stokesian::reference::PeriodicFTSEwald::Parameters referenceParameters(const Box& box, double eta) {
    stokesian::reference::PeriodicFTSEwald::Parameters p = stokesian::reference::PeriodicFTSEwald::box(box);
    p.viscosity = eta;
    return p;
  }
};

double relative(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).norm() / b.norm(); }

// Two spheres of radii 1 and 2 at s = 2r/(a1 + a2) along an oblique direction, in a box large enough
// to be free space for the near field (only the pair within s < 4 matters), with R^nf and R^exact
// (subtractFarField = false) assembled.
struct TwoSpheresAtGap {
  ParticleData particles;
  NearFieldResistance near, exact;
  TwoSpheresAtGap(System& system, double s, double eta)
      : particles(system, 2), near(particles, parameters(true)), exact(particles, parameters(false)) {
    const double a1 = 1, a2 = 2, r = s * (a1 + a2) / 2;
    const Double3 d{0.48, -0.6, 0.64};  // unit
    particles.setPositions({{0, 0, 0}, {real(r * d.x), real(r * d.y), real(r * d.z)}});
    particles.setRadii(std::vector<real>{real(a1), real(a2)});
    const Box box = Box::periodic(200);
    near.assemble(box, eta);
    exact.assemble(box, eta);
  }
  static NearFieldResistance::Parameters parameters(bool subtractFarField) {
    NearFieldResistance::Parameters p;
    p.subtractFarField = subtractFarField;
    return p;
  }
};

}  // namespace

// Two spheres (λ = 2) in free space, in lubrication range: 𝔐 = M^ff_2body exactly, so SD's
// 𝔐⁻¹ + R^nf is the exact two-sphere resistance (the tabulated series of NearFieldResistance with
// subtractFarField = false) and the SD velocities and stresslets must be those of R^exact.
TEST(StokesianDynamicsSolver, TwoSpheresRecoverTheExactTwoBodyResistance) {
  System system{System::Parameters{3, 0, "warning"}};
  const double eta = 0.8;
  for (double s : {2.02, 2.5, 3.5}) {
    TwoSpheresAtGap pair(system, s, eta);
    ParticleData& particles = pair.particles;
    const NearFieldResistance &near = pair.near, &exact = pair.exact;
    const Problem pr = randomProblem(2, 5);
    StokesianDynamicsSolver::Parameters sp;
    sp.tolerance = doublePrecision ? 1e-9 : 1e-4;
    DenseGrandMobility far(particles, eta);
    const Solved sd = solveSD(particles, far, near, eta, pr, sp);
    const DenseSolution want = solveDense(stokesian::testing::denseNearField(exact), pr.forcing6, pr.strain);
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

// Three collinear spheres (radii 1, 2, 1; neighbour gaps s = 2r/(a_i + a_j)) in free space against
// the exact axisymmetric multipole solution (test/reference/AxisymmetricSpheres.h, converged in
// its order N): (i) the outer sphere translating along the line, the others held, (ii) all three
// held in an axisymmetric extension E∞ = (3/2)(dd - I/3). The exact hydrodynamic forces are given
// to SD's mobility problem (F on the fluid = -F^H), which must return the prescribed velocities.
// SD is exact for two spheres; for three it misses the three-body terms beyond the FTS far field
// (Durlofsky, Brady & Bossis 1987; Wilson, J. Comput. Phys. 245, 302 (2013), finds SD's largest
// errors near gaps of 0.1 a). Measured here (printed): 4-5% of the velocity scale in the
// entrained third sphere at neighbour gaps s = 2.1-2.5 (the moving and the held neighbour exact
// to 0.4%), 0.15% once the third sphere is far (s = 12: two-body exactness plus the far field).
// Bounds 6% and 0.3%.
TEST(StokesianDynamicsSolver, ThreeCollinearSpheresAgainstTheExactMultipoleSolution) {
  using stokesian::reference::AxisymmetricSpheres;
  System system{System::Parameters{3, 0, "warning"}};
  const std::vector<double> radii = {1, 2, 1};
  const Double3 d{0.48, -0.6, 0.64};  // unit: the line of centres
  for (const std::array<double, 2> gaps : {std::array<double, 2>{2.5, 2.5}, {2.1, 2.1}, {2.1, 12.0}}) {
    std::vector<double> z = {0};
    for (int k = 1; k < 3; ++k) z.push_back(z.back() + gaps[k - 1] * (radii[k - 1] + radii[k]) / 2);
    ParticleData particles(system, 3);
    std::vector<Real3> x;
    for (double zk : z) x.push_back({real(zk * d.x), real(zk * d.y), real(zk * d.z)});
    particles.setPositions(x);
    particles.setRadii(std::vector<real>(radii.begin(), radii.end()));
    NearFieldResistance near(particles);
    near.assemble(Box::periodic(300), 1.0);
    DenseGrandMobility far(particles, 1.0);
    StokesianDynamicsSolver::Parameters sp;
    sp.tolerance = doublePrecision ? 1e-9 : 1e-4;
    StokesianDynamicsSolver solver(particles, sp);
    for (const bool strain : {false, true}) {
      // The exact problem, at two orders (convergence of the reference).
      std::vector<double> forces[2];
      const int orders[2] = {40, 60};
      for (int o = 0; o < 2; ++o) {
        AxisymmetricSpheres exact(radii, z, orders[o]);
        exact.solve([&](int k, double rho, double zl, double& vr, double& vz) {
          if (strain) vr = rho / 2, vz = -(zl + z[k]);  // minus the ambient (-rho/2, z)
          else vr = 0, vz = k == 0 ? 1.0 : 0.0;
        });
        for (int k = 0; k < 3; ++k) forces[o].push_back(exact.force(k));
      }
      double drift = 0, scale = 0;
      for (int k = 0; k < 3; ++k)
        drift = std::max(drift, std::abs(forces[1][k] - forces[0][k])), scale = std::max(scale, std::abs(forces[1][k]));
      ASSERT_LT(drift, 1e-6 * scale) << "reference not converged at s = " << gaps[0];
      std::vector<Real3> F;
      for (int k = 0; k < 3; ++k) F.push_back({real(-forces[1][k] * d.x), real(-forces[1][k] * d.y), real(-forces[1][k] * d.z)});
      double e[3][3], E5[5];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) e[i][j] = strain ? 1.5 * ((&d.x)[i] * (&d.x)[j] - (i == j ? 1.0 / 3 : 0.0)) : 0.0;
      symmetricTracelessFromMatrix(e, E5);
      const StokesianDynamicsSolver::StrainRate E{E5[0], E5[1], E5[2], E5[3], E5[4]};
      DeviceBuffer<Real3> dF(F), dT(std::vector<Real3>(3)), U, W;
      DeviceBuffer<real> S;
      solver.solve(far, near, 1.0, dF, dT, E, 0, U, W, S);
      // Prescribed: U - U∞ = (1, 0, 0) along d (translation), or -U∞(x_k) = -z_k d (held in the
      // extension, whose ambient velocity on the axis is z e_z).
      const std::vector<Real3> u = U.toHost();
      double error = 0;
      const double velocityScale = strain ? z.back() : 1.0;
      for (int k = 0; k < 3; ++k) {
        const double want = strain ? -z[k] : (k == 0 ? 1.0 : 0.0);
        const Real3 w{real(want * d.x), real(want * d.y), real(want * d.z)};
        error = std::max(error, std::sqrt(double(norm2(u[k] - w))) / velocityScale);
      }
      std::printf("[ SD       ] three collinear spheres (1, 2, 1), s = %.2f, %.2f, %s: exact F^H %+.5f %+.5f %+.5f | SD velocity "
                  "error %.2e of the velocity scale\n",
                  gaps[0], gaps[1], strain ? "held in extension" : "end sphere translating", forces[1][0], forces[1][1], forces[1][2], error);
      EXPECT_LT(error, gaps[1] < 4 ? 0.06 : 3e-3) << "s = " << gaps[0] << ", " << gaps[1] << (strain ? " extension" : " translation");
    }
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
  const Eigen::MatrixXd R = stokesian::testing::denseFreeSpaceMobility(particles, eta).inverse() + stokesian::testing::denseNearField(near);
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
  const int n = 30;
  // L = 16: half the face spacing > the lubrication cutoff 2(a_i + a_j).
  ShearedSuspension s(system, n, /*L=*/16, /*strain=*/0.3, /*largeRadius=*/1.5, /*seed=*/4, /*pressure=*/false);
  const double eta = s.eta;
  ParticleData& particles = s.particles;
  NearFieldResistance& near = s.near;
  SpectralEwaldFTS& far = s.far;
  const SpectralEwaldFTS::Parameters& ep = s.farParameters;
  const Problem pr = randomProblem(n, 21);
  const DenseSolution want =
      solveDense(s.denseReference().inverse() + stokesian::testing::denseNearField(near), pr.forcing6, pr.strain);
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
  EXPECT_THROW(solver.solve(far, near, 1, F, T, {}, 0, U, W, S), InvalidArgument);  // 3 forces for 2 spheres
  DeviceBuffer<Real3> F2(std::vector<Real3>(2));
  EXPECT_THROW(solver.solve(far, near, 0, F2, T, {}, 0, U, W, S), InvalidArgument);  // viscosity 0
}

// Two spheres (λ = 2) in free space in lubrication range: the SD pressure moments (far-field part
// from the solved F^ff, S^ff, near-field part from R^nf on x) are the exact two-sphere ones, i.e.
// NearFieldResistance's R^exact pressure rows (subtractFarField = false) applied to the SD solution.
// This holds because the far-field pressure subtracted in R^nf (NearFieldResistance.h, step (3): the
// free-space p' of the F, S of the inverted two-body far field, no Faxén terms) is exactly what
// DenseGrandMobility's pressure rows give for the F^ff, S^ff of Eq. (56), 𝔐 being that two-body far
// field; and also the pressure moment of the dense R^exact solution.
TEST(StokesianDynamicsSolver, TwoSpheresPressureMomentsAreTheExactTwoBodyOnes) {
  System system{System::Parameters{3, 0, "warning"}};
  const double eta = 0.8;
  for (double s : {2.02, 2.5, 3.5}) {
    TwoSpheresAtGap pair(system, s, eta);
    ParticleData& particles = pair.particles;
    const NearFieldResistance &near = pair.near, &exact = pair.exact;
    const Problem pr = randomProblem(2, 7);
    StokesianDynamicsSolver::Parameters sp;
    sp.tolerance = doublePrecision ? 1e-9 : 1e-4;
    DenseGrandMobility far(particles, eta);
    const Solved sd = solveSD(particles, far, near, eta, pr, sp, true);
    // R^exact's pressure rows on the SD solution (isolates the pressure from the velocity error).
    const NearFieldInput in = nearFieldInput(sd.x, pr.strain);
    DeviceBuffer<double> uw(in.uw), xE(in.xE), p(std::vector<double>(2));
    exact.applyPressure(uw.data(), xE.data(), nullptr, p.data());
    const std::vector<double> ph = p.toHost();
    const Eigen::VectorXd onSD = Eigen::Map<const Eigen::VectorXd>(ph.data(), 2);
    const DenseSolution want = solveDense(stokesian::testing::denseNearField(exact), pr.forcing6, pr.strain);
    const Eigen::VectorXd exactMoments = denseNearFieldPressure(exact) * rigidBodyData(want.x, pr.strain);
    const double eOnSD = relative(sd.pressure, onSD), eExact = relative(sd.pressure, exactMoments);
    std::printf("[ SD       ] two spheres s = %.2f: pressure moments %+.4e %+.4e | vs R^exact on the SD solution %.1e, "
                "vs the exact solution %.1e\n",
                s, sd.pressure(0), sd.pressure(1), eOnSD, eExact);
    // Consistency is to the outer residual; the exact solution also carries the velocity error of
    // the two-sphere exactness test (tables ~1e-6, float solves ~1e-4).
    EXPECT_LT(eOnSD, doublePrecision ? 1e-7 : 1e-3) << "s = " << s;
    EXPECT_LT(eExact, doublePrecision ? 1e-5 : 2e-3) << "s = " << s;
  }
}

// The far-field pressure rows themselves: DenseGrandMobility::pressureMoments against a direct
// double evaluation of Eqs. (28), (31), 4πa_i³p'(x_i) = a_i³ Σ_j [F_j·r/r³ + 3 r·S_j·r/r⁵],
// r = x_i - x_j (F, S on the fluid: the physical Stokeslet and stresslet pressures), for well
// separated spheres; torques make no pressure.
TEST(StokesianDynamicsSolver, FarFieldPressureMomentsAreEquation31) {
  System system{System::Parameters{3, 0, "warning"}};
  const double eta = 1.3;
  const int n = 8;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(-0.5, 0.5);
  std::normal_distribution<double> g;
  std::vector<Real3> x;
  std::vector<real> a;
  for (int i = 0; i < n; ++i) {
    x.push_back({real(9 * (i % 2) + unit(rng)), real(9 * ((i / 2) % 2) + unit(rng)), real(9 * (i / 4) + unit(rng))});
    a.push_back(real(1 + 0.5 * (i % 3)));
  }
  ParticleData particles(system, n);
  particles.setPositions(x);
  particles.setRadii(a);
  DenseGrandMobility far(particles, eta);
  ASSERT_TRUE(far.hasPressure());
  const GrandMobilitySegments seg{n};
  std::vector<real> in(seg.size());
  for (real& v : in) v = real(g(rng));
  std::vector<double> want(n, 0.0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const double r[3] = {double(x[i].x) - x[j].x, double(x[i].y) - x[j].y, double(x[i].z) - x[j].z};
      const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2], rr = std::sqrt(r2);
      double S[3][3], s5[5];
      for (int k = 0; k < 5; ++k) s5[k] = in[seg.stresslet() + 5 * j + k];
      symmetricTracelessToMatrix(s5, S);
      double fr = 0, rSr = 0;
      for (int b = 0; b < 3; ++b) {
        fr += in[seg.force() + 3 * j + b] * r[b];
        for (int c = 0; c < 3; ++c) rSr += r[b] * S[b][c] * r[c];
      }
      const double ai = a[i];
      want[i] += ai * ai * ai * (fr / (r2 * rr) + 3 * rSr / (r2 * r2 * rr));
    }
  DeviceBuffer<real> inDevice(in), out;
  out.resize(n);
  far.pressureMoments(inDevice.data(), out.data());
  const std::vector<real> got = out.toHost();
  double error = 0, scale = 0;
  for (int i = 0; i < n; ++i) error = std::max(error, std::abs(got[i] - want[i])), scale = std::max(scale, std::abs(want[i]));
  std::printf("[ SD       ] free-space pressure rows vs Eq. (31): max error %.1e of max |4 pi a^3 p'| %.2e\n", error, scale);
  EXPECT_LT(error, (doublePrecision ? 1e-12 : 1e-5) * scale);
  // Torques alone make no pressure.
  for (int k = 0; k < seg.size(); ++k)
    if (k < seg.torque() || k >= seg.stresslet()) in[k] = 0;
  inDevice.copyFromHost(in);
  far.pressureMoments(inDevice.data(), out.data());
  for (real v : out.toHost()) EXPECT_EQ(v, real(0));
}

// N = 16 polydisperse spheres in free space, close pairs: the SD pressure moments against the dense
// double reference of the same resistance problem with the same ordering rule (far-field pressure
// rows on the dense-solved far-field moments 𝔐⁻¹[x; x_E], plus the near-field pressure rows on
// [x; x_E]).
TEST(StokesianDynamicsSolver, PressureMomentsFollowTheOrderingRuleInFreeSpace) {
  System system{System::Parameters{3, 0, "warning"}};
  const double eta = 1.1;
  const int n = 16;
  ParticleData particles(system, n);
  jitteredLattice(particles, 17);
  NearFieldResistance near(particles);
  near.assemble(Box::periodic(300), eta);
  const std::vector<Real3> xs = particles.positions().toHost();
  const std::vector<real> as = particles.radii().toHost();
  std::vector<Double3> xd;
  for (const Real3& r : xs) xd.push_back({double(r.x), double(r.y), double(r.z)});
  const FreeSpaceFTSMobility free(xd, std::vector<double>(as.begin(), as.end()), eta);
  const CompressibleFarField ff = splitCompressible(free.denseWithPressure(), as, eta);
  const Problem pr = randomProblem(n, 13);
  const DenseSolution want = solveDense(ff.M.inverse() + stokesian::testing::denseNearField(near), pr.forcing6, pr.strain);
  const Eigen::VectorXd wantP = densePressureMoments(ff, denseNearFieldPressure(near), want.x, pr.strain);
  StokesianDynamicsSolver::Parameters sp;
  sp.tolerance = doublePrecision ? 1e-8 : 1e-4;
  DenseGrandMobility far(particles, eta);
  const Solved sd = solveSD(particles, far, near, eta, pr, sp, true);
  const double eU = relative(sd.x, want.x), eP = relative(sd.pressure, wantP);
  std::printf("[ SD       ] free space N = %d: outer %d | U error %.1e, pressure-moment error %.1e (|s| = %.2e)\n", n,
              sd.result.outerIterations, eU, eP, wantP.norm());
  EXPECT_LT(eU, 100 * sp.tolerance);
  EXPECT_LT(eP, 100 * sp.tolerance);
}

// A sheared periodic box with the Spectral Ewald far field and its pressure option: the pressure
// rows (pressureMoments on random moments) and the SD pressure moments against the dense double
// Ewald reference (test/reference/PeriodicFTSEwald.h, densePressure) with the same ordering rule.
TEST(StokesianDynamicsSolver, PeriodicPressureMomentsWithTheSpectralEwaldFarField) {
  System system{System::Parameters{3, 0, "warning"}};
  const int n = 16;
  // L = 13: half the face spacing at the largest strain (L/√5) > the lubrication cutoff 2(a_i + a_j) + skin.
  ShearedSuspension s(system, n, /*L=*/13, /*strain=*/0.3, /*largeRadius=*/1.25, /*seed=*/8, /*pressure=*/true);
  const double eta = s.eta;
  ParticleData& particles = s.particles;
  NearFieldResistance& near = s.near;
  SpectralEwaldFTS& far = s.far;
  const SpectralEwaldFTS::Parameters& ep = s.farParameters;
  std::mt19937 rng(8);
  const std::vector<real> as = particles.radii().toHost();
  const CompressibleFarField ff = splitCompressible(s.ewald.densePressure(s.x, s.a), as, eta);

  // The pressure rows alone, on random moments (segment layout in, interleaved reference).
  std::normal_distribution<double> g;
  const GrandMobilitySegments seg{n};
  std::vector<real> moments(seg.size());
  for (real& v : moments) v = real(g(rng));
  Eigen::VectorXd interleaved(11 * n);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 11; ++c)
      interleaved(11 * i + c) = moments[c < 3 ? 3 * i + c : c < 6 ? seg.torque() + 3 * i + c - 3 : seg.stresslet() + 5 * i + c - 6];
  DeviceBuffer<real> momentsDevice(moments), rows;
  rows.resize(n);
  far.pressureMoments(momentsDevice.data(), rows.data());
  const std::vector<real> rh = rows.toHost();
  Eigen::VectorXd got(n);
  for (int i = 0; i < n; ++i) got(i) = rh[i];
  const double eRows = relative(got, ff.pressure * interleaved);

  const Problem pr = randomProblem(n, 23);
  const DenseSolution want = solveDense(ff.M.inverse() + stokesian::testing::denseNearField(near), pr.forcing6, pr.strain);
  const Eigen::VectorXd wantP = densePressureMoments(ff, denseNearFieldPressure(near), want.x, pr.strain);
  StokesianDynamicsSolver::Parameters sp;
  sp.tolerance = doublePrecision ? 1e-8 : 1e-4;
  const Solved sd = solveSD(particles, far, near, eta, pr, sp, true);
  const double eU = relative(sd.x, want.x), eP = relative(sd.pressure, wantP);
  std::printf("[ SD       ] periodic sheared N = %d (SE grid %d, P %d): pressure rows error %.1e | outer %d, U error %.1e, "
              "pressure-moment error %.1e\n",
              n, far.chosen().grid, far.chosen().support, eRows, sd.result.outerIterations, eU, eP);
  // SE's own error (its tolerance) and the outer residual, times the conditioning of 𝔐̃.
  EXPECT_LT(eRows, 10 * ep.tolerance);
  const double bound = 100 * std::max(ep.tolerance, sp.tolerance);
  EXPECT_LT(eU, bound);
  EXPECT_LT(eP, bound);
}

// Pressure moments from a far field without the capability: InvalidArgument naming it, before any
// work (SpectralEwaldFTS without Parameters::pressure, and any GrandMobility that does not override).
TEST(StokesianDynamicsSolver, RejectsPressureMomentsWithoutThePressureCapability) {
  System system{System::Parameters{3, 0, "warning"}};
  ParticleData particles(system, 2);
  particles.setPositions({{0, 0, 0}, {real(2.5), 0, 0}});
  particles.setRadii(1);
  const Box box = Box::periodic(20);
  NearFieldResistance near(particles);
  near.assemble(box, 1);
  StokesianDynamicsSolver solver(particles, StokesianDynamicsSolver::Parameters{});
  DeviceBuffer<Real3> F(std::vector<Real3>(2)), T(std::vector<Real3>(2)), U, W;
  DeviceBuffer<real> S, Sp;
  SpectralEwaldFTS ewald(SpectralEwaldFTS::Parameters{});
  ewald.setConfiguration(particles, box, 1);
  EXPECT_FALSE(ewald.hasPressure());
  const std::string m = stokesian::testing::messageOf([&] { solver.solve(ewald, near, 1, F, T, {}, 0, U, W, S, &Sp); });
  EXPECT_NE(m.find("SpectralEwaldFTS"), std::string::npos) << m;
  EXPECT_NE(m.find("Parameters::pressure"), std::string::npos) << m;
  DeviceBuffer<real> in(std::vector<real>(22)), out(std::vector<real>(2));
  EXPECT_NE(stokesian::testing::messageOf([&] { ewald.pressureMoments(in.data(), out.data()); }).find("Parameters::pressure"),
            std::string::npos);

  struct Incompressible : GrandMobility {  // delegates the FTS product, keeps the defaults
    DenseGrandMobility& dense;
    explicit Incompressible(DenseGrandMobility& d) : dense(d) {}
    void setConfiguration(ParticleData& p, const Box& box, double eta) override { dense.setConfiguration(p, box, eta); }
    int numberOfSpheres() const override { return dense.numberOfSpheres(); }
    void applySegments(const real* in, real* out) override { dense.applySegments(in, out); }
    std::string name() const override { return "IncompressibleTestMobility"; }
  };
  DenseGrandMobility dense(particles, 1);
  Incompressible incompressible(dense);
  const std::string m2 = stokesian::testing::messageOf([&] { solver.solve(incompressible, near, 1, F, T, {}, 0, U, W, S, &Sp); });
  EXPECT_NE(m2.find("IncompressibleTestMobility"), std::string::npos) << m2;
  EXPECT_NE(stokesian::testing::messageOf([&] { incompressible.pressureMoments(in.data(), out.data()); }).find("IncompressibleTestMobility"),
            std::string::npos);
  // Without the request it solves as before.
  EXPECT_NO_THROW(solver.solve(incompressible, near, 1, F, T, {}, 0, U, W, S));
}

// ---- An imposed uniform expansion E_c (SEASD Sec. 2.3; κ_s of Eq. (84)) -------------------------

namespace {

// The dense compressible resistance problem with an expansion rate Ec, in double, interleaved per
// sphere: the far field (M: 11N FTS mobility, source: its pressure-moment column 11N x N, pressure:
// the rows 4πa³p', N x 11N; all absent for a purely pairwise R^exact) and the near field (R: 11N,
// rowsP: its pressure rows N x 11N on [U W x_E], rowsC: on x_C, N x N). The force-expansion and
// stresslet-expansion columns are built here as rowsP^T/3 (reciprocity: E_c is conjugate to s/3,
// PressureMomentFunctions.h, checked there against an independent multipole solution):
//     Y(z) = M⁻¹(z - source s_iso) + R z + rowsP^T x_C/3,  Y_FT = F^P,  S = Y_S,
//     s = s_iso + pressure M⁻¹(z - source s_iso) + rowsP z + rowsC x_C,
// z = [x; x_E], x_C = -Ec, s_iso = (16/3)πηa³x_C; without a far field s_iso is already in rowsC
// (R^exact's X^T_11 -> 1 is the isolated sphere) and is not added again.
struct CompressibleModel {
  const CompressibleFarField* far = nullptr;
  Eigen::MatrixXd farSource;
  Eigen::MatrixXd R, rowsP, rowsC;
};
struct CompressibleSolution {
  Eigen::VectorXd x, S, s;
};
CompressibleSolution solveCompressibleDense(const CompressibleModel& m, const std::vector<real>& a, double eta,
                                            const Eigen::VectorXd& forcing6, const std::array<double, 5>& E, double Ec) {
  const int n = int(a.size());
  const Eigen::VectorXd xC = Eigen::VectorXd::Constant(n, -Ec);
  Eigen::VectorXd iso(n);
  for (int i = 0; i < n; ++i) iso(i) = 16.0 / 3 * pi * eta * a[i] * a[i] * a[i] * xC(i);
  Eigen::MatrixXd A = m.R;
  Eigen::VectorXd b = m.rowsP.transpose() * xC / 3;
  Eigen::MatrixXd farInverse;
  if (m.far) {
    farInverse = m.far->M.inverse();
    A += farInverse;
    b -= farInverse * (m.farSource * iso);
  }
  // Y = A z + b with z = [x; -E∞] per sphere: solve the FT rows for x.
  std::vector<int> ft, st;
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 6; ++c) ft.push_back(11 * i + c);
    for (int c = 0; c < 5; ++c) st.push_back(11 * i + 6 + c);
  }
  Eigen::VectorXd zE = rigidBodyData(Eigen::VectorXd::Zero(6 * n), E);
  Eigen::MatrixXd AFU(6 * n, 6 * n);
  Eigen::VectorXd rhs(6 * n);
  const Eigen::VectorXd known = A * zE + b;
  for (int r = 0; r < 6 * n; ++r) {
    for (int c = 0; c < 6 * n; ++c) AFU(r, c) = A(ft[r], ft[c]);
    rhs(r) = forcing6(r) - known(ft[r]);
  }
  CompressibleSolution out;
  out.x = AFU.fullPivLu().solve(rhs);
  const Eigen::VectorXd z = rigidBodyData(out.x, E), Y = A * z + b;
  out.S.resize(5 * n);
  for (int r = 0; r < 5 * n; ++r) out.S(r) = Y(st[r]);
  out.s = m.rowsP * z + m.rowsC * xC;
  if (m.far) out.s += iso + m.far->pressure * (farInverse * (z - m.farSource * iso));
  return out;
}

// The pressure-moment column of a compressible 𝔐 (row-major (12N)², GrandMobilityFTS.h): rows
// 12i + [U Ω E], column 12j + 11, as an 11N x N matrix.
Eigen::MatrixXd sourceColumn(const std::vector<double>& m12, int n) {
  const std::size_t m = 12 * std::size_t(n);
  Eigen::MatrixXd out(11 * n, n);
  for (int i = 0; i < n; ++i)
    for (int p = 0; p < 11; ++p)
      for (int j = 0; j < n; ++j) out(11 * i + p, j) = m12[(12 * std::size_t(i) + p) * m + 12 * std::size_t(j) + 11];
  return out;
}

// The near field's x_C rows (PC) as an N x N matrix.
Eigen::MatrixXd denseNearFieldExpansion(const NearFieldResistance& R) {
  const lubrication::NearFieldMatrixHost h = R.toHost();
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(h.n, h.n);
  for (int i = 0; i < h.n; ++i)
    for (int k = h.rowStart[i]; k < h.rowStart[i + 1]; ++k) D(i, h.column[k]) = h.pc[k];
  return D;
}

CompressibleModel nearFieldModel(const NearFieldResistance& near) {
  CompressibleModel m;
  m.R = stokesian::testing::denseNearField(near);
  m.rowsP = denseNearFieldPressure(near);
  m.rowsC = denseNearFieldExpansion(near);
  return m;
}

struct SolvedCompressible {
  Eigen::VectorXd x, S, s;
  StokesianDynamicsSolver::Result result;
};
SolvedCompressible solveSDWithExpansion(ParticleData& particles, GrandMobility& far, const NearFieldResistance& near,
                                        double eta, const Problem& pr, double Ec, double tolerance) {
  StokesianDynamicsSolver::Parameters sp;
  sp.tolerance = tolerance;
  StokesianDynamicsSolver solver(particles, sp);
  DeviceBuffer<Real3> F(pr.force), T(pr.torque), U, W;
  DeviceBuffer<real> S, Sp;
  SolvedCompressible out;
  out.result = solver.solve(far, near, eta, F, T, pr.strain, Ec, U, W, S, &Sp);
  const std::vector<Real3> u = U.toHost(), w = W.toHost();
  const std::vector<real> sh = S.toHost(), ph = Sp.toHost();
  const int n = particles.size();
  out.x.resize(6 * n), out.S.resize(5 * n), out.s.resize(n);
  for (int i = 0; i < n; ++i) {
    const double v[6] = {u[i].x, u[i].y, u[i].z, w[i].x, w[i].y, w[i].z};
    for (int c = 0; c < 6; ++c) out.x(6 * i + c) = v[c];
    for (int c = 0; c < 5; ++c) out.S(5 * i + c) = sh[5 * i + c];
    out.s(i) = ph[i];
  }
  return out;
}

}  // namespace

// Two spheres (λ = 2) in free space with an imposed expansion (and forces, torques, strain): SD with
// the dense two-body far field recovers the exact two-sphere expansion problem, whose forces and
// stresslets come from R^exact's pressure rows by reciprocity and whose pressure moments are
// R^exact's (X^T with the isolated sphere). This checks the far-field source flows (sourceFlows,
// subtracted again in R^nf by NearFieldResistance.h's step (1)) and addExpansion together. An
// isolated sphere has s = -(16/3)πηa³E_c exactly and no velocity.
TEST(StokesianDynamicsSolver, TwoSpheresInAnExpansionRecoverTheExactTwoBodyProblem) {
  System system{System::Parameters{3, 0, "warning"}};
  const double eta = 0.8, Ec = 0.7;
  const double tolerance = doublePrecision ? 1e-9 : 1e-4;
  for (double s : {2.02, 2.5, 3.5}) {
    TwoSpheresAtGap pair(system, s, eta);
    ParticleData& particles = pair.particles;
    const NearFieldResistance &near = pair.near, &exact = pair.exact;
    DenseGrandMobility far(particles, eta);
    for (const bool forced : {false, true}) {
      Problem pr = randomProblem(2, 11);
      if (!forced) pr.force.assign(2, Real3{}), pr.torque.assign(2, Real3{}), pr.forcing6.setZero(), pr.strain = {};
      const SolvedCompressible sd = solveSDWithExpansion(particles, far, near, eta, pr, Ec, tolerance);
      const CompressibleSolution want =
          solveCompressibleDense(nearFieldModel(exact), particles.radii().toHost(), eta, pr.forcing6, pr.strain, Ec);
      const double eU = relative(sd.x, want.x), eS = relative(sd.S, want.S), eP = relative(sd.s, want.s);
      std::printf("[ SD       ] two spheres s = %.2f, E_c = %.1f%s: outer %d | U error %.1e, S error %.1e, s error %.1e "
                  "(s = %+.4e %+.4e)\n",
                  s, Ec, forced ? " + F, T, E" : "", sd.result.outerIterations, eU, eS, eP, sd.s(0), sd.s(1));
      const double bound = doublePrecision ? 1e-5 : 3e-3;  // the tables' interpolation; float solves
      EXPECT_LT(eU, bound) << "s = " << s;
      EXPECT_LT(eS, bound) << "s = " << s;
      EXPECT_LT(eP, bound) << "s = " << s;
    }
  }
  // One isolated sphere: the dilute limit of κ_s (κ_s - κ₀ = (4/3)η₀φ).
  ParticleData one(system, 1);
  one.setPositions({{0, 0, 0}});
  one.setRadii(real(1.5));
  NearFieldResistance near(one);
  near.assemble(Box::open(), eta);
  DenseGrandMobility far(one, eta);
  Problem pr = randomProblem(1, 3);
  pr.force.assign(1, Real3{}), pr.torque.assign(1, Real3{}), pr.forcing6.setZero(), pr.strain = {};
  const SolvedCompressible sd = solveSDWithExpansion(one, far, near, eta, pr, Ec, tolerance);
  EXPECT_NEAR(sd.s(0), -16.0 / 3 * pi * eta * 1.5 * 1.5 * 1.5 * Ec, 1e-5 * std::abs(sd.s(0)));
  EXPECT_LT(sd.x.norm(), 1e-6);
}

// A sheared periodic box with the Spectral Ewald far field (pressure option): velocities,
// stresslets and pressure moments with an expansion against the dense double Ewald reference
// (PeriodicFTSEwald::densePressure, its source column) with R^nf; and the same rejection as for
// pressure moments when the far field has no pressure capability.
TEST(StokesianDynamicsSolver, PeriodicExpansionWithTheSpectralEwaldFarField) {
  System system{System::Parameters{3, 0, "warning"}};
  const int n = 16;
  const double Ec = -0.4;
  ShearedSuspension s(system, n, /*L=*/13, /*strain=*/0.3, /*largeRadius=*/1.25, /*seed=*/8, /*pressure=*/true);
  const std::vector<real> as = s.particles.radii().toHost();
  const std::vector<double> m12 = s.ewald.densePressure(s.x, s.a);
  const CompressibleFarField ff = splitCompressible(m12, as, s.eta);
  CompressibleModel model = nearFieldModel(s.near);
  model.far = &ff;
  model.farSource = sourceColumn(m12, n);
  const Problem pr = randomProblem(n, 29);
  const CompressibleSolution want = solveCompressibleDense(model, as, s.eta, pr.forcing6, pr.strain, Ec);
  const double tolerance = doublePrecision ? 1e-8 : 1e-4;
  const SolvedCompressible sd = solveSDWithExpansion(s.particles, s.far, s.near, s.eta, pr, Ec, tolerance);
  const double eU = relative(sd.x, want.x), eS = relative(sd.S, want.S), eP = relative(sd.s, want.s);
  std::printf("[ SD       ] periodic sheared N = %d, E_c = %.1f: outer %d | U error %.1e, S error %.1e, s error %.1e\n", n,
              Ec, sd.result.outerIterations, eU, eS, eP);
  const double bound = 100 * std::max(s.farParameters.tolerance, tolerance);
  EXPECT_LT(eU, bound);
  EXPECT_LT(eS, bound);
  EXPECT_LT(eP, bound);
  // Without the expansion's source flows the result differs (the test can fail): the Q s_iso term
  // of the far field matters at this density.
  CompressibleModel noSources = model;
  noSources.farSource.setZero();
  const CompressibleSolution wrong = solveCompressibleDense(noSources, as, s.eta, pr.forcing6, pr.strain, Ec);
  EXPECT_GT(relative(wrong.x, want.x), 10 * bound);

  SpectralEwaldFTS incompressible(SpectralEwaldFTS::Parameters{});
  incompressible.setConfiguration(s.particles, s.box, s.eta);
  StokesianDynamicsSolver solver(s.particles, StokesianDynamicsSolver::Parameters{});
  DeviceBuffer<Real3> F(pr.force), T(pr.torque), U, W;
  DeviceBuffer<real> S;
  const std::string m = stokesian::testing::messageOf([&] { solver.solve(incompressible, s.near, s.eta, F, T, {}, Ec, U, W, S); });
  EXPECT_NE(m.find("expansion rate"), std::string::npos) << m;
  EXPECT_NE(m.find("SpectralEwaldFTS"), std::string::npos) << m;
}

// ---- The inner preconditioner: block-Jacobi or IC0 after RCM (SEASD Sec. 4.1) -------------------

namespace {

StokesianDynamicsSolver::Parameters withInnerPreconditioner(StokesianDynamicsSolver::Parameters sp,
                                                           StokesianDynamicsSolver::InnerPreconditioner inner) {
  sp.innerPreconditioner = inner;
  return sp;
}
const char* innerName(StokesianDynamicsSolver::InnerPreconditioner inner) {
  using Inner = StokesianDynamicsSolver::InnerPreconditioner;
  return inner == Inner::blockJacobi ? "block-Jacobi" : inner == Inner::incompleteCholesky ? "IC0 RCM     " : "IC0 colours ";
}
// Wall time of solve() (with its set-up: IC0's factorisation on the host, the solver's buffers).
double millisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

// The sheared periodic bidisperse N = 30 problem (ShearedSuspension: L = 16, strain 0.3, radii 1 and
// 1.5, seed 4; random forcing 21) solved with two solver settings, each checked against the dense
// direct solve with the double Ewald reference to the far-field and solver tolerances (times the
// conditioning of 𝔐̃, ~100), and against each other to 100 × the solver tolerance.
std::array<Solved, 2> solveShearedWithTwoSettings(System& system,
                                                  const std::array<StokesianDynamicsSolver::Parameters, 2>& settings,
                                                  const std::array<const char*, 2>& names) {
  const int n = 30;
  ShearedSuspension s(system, n, /*L=*/16, /*strain=*/0.3, /*largeRadius=*/1.5, /*seed=*/4, /*pressure=*/false);
  const Problem pr = randomProblem(n, 21);
  const DenseSolution want =
      solveDense(s.denseReference().inverse() + stokesian::testing::denseNearField(s.near), pr.forcing6, pr.strain);
  std::array<Solved, 2> sd;
  for (int k = 0; k < 2; ++k) {
    const double bound = 100 * std::max(s.farParameters.tolerance, settings[k].tolerance);
    const auto start = std::chrono::steady_clock::now();
    sd[k] = solveSD(s.particles, s.far, s.near, s.eta, pr, settings[k]);
    std::printf("[ SD       ] periodic sheared N = %d, %s: outer %d, inner %d (%d solves), lambda_IC %g, %.1f ms | "
                "U error %.1e, S error %.1e\n",
                n, names[k], sd[k].result.outerIterations, sd[k].result.innerIterations, sd[k].result.innerSolves,
                sd[k].result.incompleteCholeskyShift, millisecondsSince(start), relative(sd[k].x, want.x),
                relative(sd[k].S, want.S));
    EXPECT_LT(relative(sd[k].x, want.x), bound) << names[k];
    EXPECT_LT(relative(sd[k].S, want.S), bound) << names[k];
  }
  EXPECT_LT(relative(sd[1].x, sd[0].x), 100 * settings[0].tolerance);
  EXPECT_LT(relative(sd[1].S, sd[0].S), 100 * settings[0].tolerance);
  return sd;
}
constexpr StokesianDynamicsSolver::InnerPreconditioner innerPreconditioners[3] = {
    StokesianDynamicsSolver::InnerPreconditioner::blockJacobi, StokesianDynamicsSolver::InnerPreconditioner::incompleteCholesky,
    StokesianDynamicsSolver::InnerPreconditioner::incompleteCholeskyMulticolour};

}  // namespace

// The dense-reference problems (free space: 16 spheres on the jittered lattice, DenseGrandMobility;
// periodic: the sheared bidisperse N = 30 suspension with Spectral Ewald) solved with either inner
// preconditioner: the same solution (to the tolerance, and each against the dense direct solve),
// and IC0 needs no more inner iterations than block-Jacobi. Plain IC0 exists here (no shift).
// The IC0 factor is kept per near-field assembly: one solver used for configuration A, then B (moved
// and re-assembled), then B again does exactly the inner iterations of a fresh solver on B (a
// stale factor of A would still converge, with other counts), and the same answer.
TEST(StokesianDynamicsSolver, IncompleteCholeskyFactorFollowsTheAssembly) {
  System system{System::Parameters{3, 0, "warning"}};
  StokesianDynamicsSolver::Parameters sp = withInnerPreconditioner(StokesianDynamicsSolver::Parameters{},
                                                                   StokesianDynamicsSolver::InnerPreconditioner::incompleteCholesky);
  sp.tolerance = doublePrecision ? 1e-8 : 1e-4;
  const double eta = 1.1;
  const int n = 16;
  ParticleData particles(system, n);
  NearFieldResistance near(particles);
  const Problem pr = randomProblem(n, 37);
  DeviceBuffer<Real3> F(pr.force), T(pr.torque), U, W, U2, W2;
  DeviceBuffer<real> S, S2;
  StokesianDynamicsSolver reused(particles, sp);
  jitteredLattice(particles, 41);
  near.assemble(Box::periodic(300), eta);
  DenseGrandMobility far(particles, eta);
  reused.solve(far, near, eta, F, T, pr.strain, 0, U, W, S);
  jitteredLattice(particles, 43);
  near.assemble(Box::periodic(300), eta);
  far.setConfiguration(particles, eta);
  const StokesianDynamicsSolver::Result onB = reused.solve(far, near, eta, F, T, pr.strain, 0, U, W, S);
  const StokesianDynamicsSolver::Result again = reused.solve(far, near, eta, F, T, pr.strain, 0, U2, W2, S2);
  StokesianDynamicsSolver fresh(particles, sp);
  const StokesianDynamicsSolver::Result freshOnB = fresh.solve(far, near, eta, F, T, pr.strain, 0, U2, W2, S2);
  EXPECT_EQ(onB.innerIterations, freshOnB.innerIterations);
  EXPECT_EQ(again.innerIterations, freshOnB.innerIterations);
  EXPECT_EQ(onB.outerIterations, freshOnB.outerIterations);
  const std::vector<Real3> u = U.toHost(), u2 = U2.toHost();
  for (int i = 0; i < n; ++i) EXPECT_LE(std::sqrt(double(norm2(u[i] - u2[i]))), 1e-5 * std::sqrt(double(norm2(u[i])))) << i;
}

// (The free-space case also with IC0 in the multicolour order.)
TEST(StokesianDynamicsSolver, IncompleteCholeskyInnerSolvesGiveTheBlockJacobiSolution) {
  System system{System::Parameters{3, 0, "warning"}};
  StokesianDynamicsSolver::Parameters sp;
  sp.tolerance = doublePrecision ? 1e-8 : 1e-4;
  {
    const double eta = 1.1;
    const int n = 16;
    ParticleData particles(system, n);
    jitteredLattice(particles, 29);
    NearFieldResistance near(particles);
    near.assemble(Box::periodic(300), eta);
    const Problem pr = randomProblem(n, 31);
    const DenseSolution want = solveDense(
        stokesian::testing::denseFreeSpaceMobility(particles, eta).inverse() + stokesian::testing::denseNearField(near),
        pr.forcing6, pr.strain);
    Solved sd[3];
    for (int k = 0; k < 3; ++k) {
      DenseGrandMobility far(particles, eta);
      const auto start = std::chrono::steady_clock::now();
      sd[k] = solveSD(particles, far, near, eta, pr, withInnerPreconditioner(sp, innerPreconditioners[k]));
      std::printf("[ SD       ] free space N = %d, inner %s: outer %d, inner %d (%d solves), lambda_IC %g, %.1f ms | U "
                  "error %.1e, S error %.1e\n",
                  n, innerName(innerPreconditioners[k]), sd[k].result.outerIterations, sd[k].result.innerIterations,
                  sd[k].result.innerSolves, sd[k].result.incompleteCholeskyShift, millisecondsSince(start),
                  relative(sd[k].x, want.x), relative(sd[k].S, want.S));
      EXPECT_LT(relative(sd[k].x, want.x), 100 * sp.tolerance);
      EXPECT_LT(relative(sd[k].S, want.S), 100 * sp.tolerance);
    }
    for (int k = 1; k < 3; ++k) {  // both IC0 orders
      EXPECT_LT(relative(sd[k].x, sd[0].x), 100 * sp.tolerance) << innerName(innerPreconditioners[k]);
      EXPECT_LT(relative(sd[k].S, sd[0].S), 100 * sp.tolerance) << innerName(innerPreconditioners[k]);
      EXPECT_LE(sd[k].result.innerIterations, sd[0].result.innerIterations) << innerName(innerPreconditioners[k]);
      EXPECT_EQ(sd[k].result.incompleteCholeskyShift, 0) << innerName(innerPreconditioners[k]);
    }
  }
  {
    const std::array<Solved, 2> sd = solveShearedWithTwoSettings(
        system, {withInnerPreconditioner(sp, innerPreconditioners[0]), withInnerPreconditioner(sp, innerPreconditioners[1])},
        {innerName(innerPreconditioners[0]), innerName(innerPreconditioners[1])});
    EXPECT_LE(sd[1].result.innerIterations, sd[0].result.innerIterations);
  }
  sp.innerPreconditioner = StokesianDynamicsSolver::InnerPreconditioner::incompleteCholesky;
  ParticleData particles(system, 2);
  sp.incompleteCholeskyShift = 0;
  EXPECT_NE(stokesian::testing::messageOf([&] { StokesianDynamicsSolver(particles, sp); }).find("incompleteCholeskyShift"),
            std::string::npos);
}

namespace {
// 100 hard spheres (a = 1) at φ = 0.4 in a periodic box, with the near field and the Spectral Ewald
// far field (tolerance 1e-6 in double, 1e-4 in float) configured. Centre distances >= 2.02 a:
// float's 1e-4 inner tolerance is out of block-Jacobi's reach for gaps near the tables' minimum
// (R̃'s condition number ~ 1/ξ; IC0 still converges there).
struct DenseHardSpheres {
  const int n = 100;
  const double phi = 0.4, eta = 1;
  Box box;
  ParticleData particles;
  NearFieldResistance near;
  SpectralEwaldFTS far;
  DenseHardSpheres(System& system, std::uint64_t seed)
      : box(Box::periodic(real(std::cbrt(n * 4 * pi / 3 / phi)))), particles(system, n), near(particles),
        far(farFieldParameters()) {
    const std::vector<real> radii(n, real(1));
    particles.setPositions(randomHardSpheres(box, radii, seed, 20, 1.01));
    particles.setRadii(radii);
    near.assemble(box, eta);
    far.setConfiguration(particles, box, eta);
  }
  static SpectralEwaldFTS::Parameters farFieldParameters() {
    SpectralEwaldFTS::Parameters p;
    p.tolerance = doublePrecision ? 1e-6 : 1e-4;
    return p;
  }
};
}  // namespace

// 100 hard spheres at φ = 0.4 in a periodic box (randomHardSpheres, gaps >= 1% of a), Spectral
// Ewald far field: both inner preconditioners at the production tolerance 1e-3 and a tight one,
// timed (CPU wall time of solve(), IC0's host factorisation included). The solutions agree to the
// tolerance; IC0 needs fewer inner iterations.
TEST(StokesianDynamicsSolver, IncompleteCholeskyAtHighVolumeFraction) {
  System system{System::Parameters{3, 0, "warning"}};
  DenseHardSpheres s(system, 3);
  const Problem pr = randomProblem(s.n, 41);
  for (double tolerance : {1e-3, doublePrecision ? 1e-6 : 1e-4}) {
    StokesianDynamicsSolver::Parameters sp;
    sp.tolerance = tolerance;
    // Block-Jacobi's inner GMRES stagnates with the default GMRES(30) and 500 iterations here.
    sp.restart = 100;
    sp.maxInnerIterations = 20000;
    Solved sd[2];
    for (int k = 0; k < 2; ++k) {
      const auto start = std::chrono::steady_clock::now();
      sd[k] = solveSD(s.particles, s.far, s.near, s.eta, pr, withInnerPreconditioner(sp, innerPreconditioners[k]));
      const double milliseconds = millisecondsSince(start);
      std::printf("[ SD       ] phi = %.2f N = %d tolerance %.0e, inner %s: outer %d, inner %d (%d solves, %.1f per solve), "
                  "lambda_IC %g, %.1f ms\n",
                  s.phi, s.n, tolerance, innerName(innerPreconditioners[k]), sd[k].result.outerIterations,
                  sd[k].result.innerIterations, sd[k].result.innerSolves,
                  double(sd[k].result.innerIterations) / sd[k].result.innerSolves, sd[k].result.incompleteCholeskyShift,
                  milliseconds);
    }
    const double difference = relative(sd[1].x, sd[0].x), differenceS = relative(sd[1].S, sd[0].S);
    std::printf("[ SD       ]   IC0 vs block-Jacobi: U difference %.1e, S difference %.1e\n", difference, differenceS);
    EXPECT_LT(difference, 100 * tolerance);
    EXPECT_LT(differenceS, 100 * tolerance);
    EXPECT_LT(sd[1].result.innerIterations, sd[0].result.innerIterations);
  }
}

// The relaxed inner tolerance (Parameters::relaxInnerTolerance) keeps the solution: against the
// dense double Ewald reference (sheared periodic N = 30, bidisperse) both settings meet the same
// bound and agree with each other to the tolerance; on 100 spheres at φ = 0.4 (production
// tolerance 1e-3 and a tight one) relaxing saves inner iterations.
TEST(StokesianDynamicsSolver, RelaxedInnerToleranceKeepsTheSolutionWithFewerInnerIterations) {
  System system{System::Parameters{3, 0, "warning"}};
  StokesianDynamicsSolver::Parameters sp;
  sp.tolerance = doublePrecision ? 1e-8 : 1e-4;
  {
    StokesianDynamicsSolver::Parameters fixed = sp;
    fixed.relaxInnerTolerance = false;
    sp.relaxInnerTolerance = true;
    const std::array<Solved, 2> sd = solveShearedWithTwoSettings(system, {fixed, sp}, {"fixed inner tolerance", "relaxed"});
    EXPECT_LT(sd[1].result.innerIterations, sd[0].result.innerIterations);
  }
  DenseHardSpheres dense(system, 5);
  const Problem pr = randomProblem(dense.n, 43);
  for (double tolerance : {1e-3, doublePrecision ? 1e-6 : 1e-4}) {
    sp.tolerance = tolerance;
    Solved sd[2];
    for (int relax = 0; relax < 2; ++relax) {
      sp.relaxInnerTolerance = relax == 1;
      const auto start = std::chrono::steady_clock::now();
      sd[relax] = solveSD(dense.particles, dense.far, dense.near, dense.eta, pr, sp);
      std::printf("[ SD       ] phi = %.2f N = %d tolerance %.0e, %s inner tolerance: outer %d, inner %d (%d solves), "
                  "%.1f ms\n",
                  dense.phi, dense.n, tolerance, relax ? "relaxed" : "fixed  ", sd[relax].result.outerIterations,
                  sd[relax].result.innerIterations, sd[relax].result.innerSolves, millisecondsSince(start));
    }
    EXPECT_LT(relative(sd[1].x, sd[0].x), 100 * tolerance);
    EXPECT_LT(relative(sd[1].S, sd[0].S), 100 * tolerance);
    EXPECT_LT(sd[1].result.innerIterations, sd[0].result.innerIterations);
  }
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
