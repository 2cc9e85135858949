// DoublyPeriodicFCMMobility (Interactor/dpstokes) and its Chebyshev-grid spreading
// (dpstokes/ChebyshevSpreading.h): the particle side of DP-FCM, Hashemi et al., J. Chem. Phys. 158,
// 154101 (2023).
//  (a) S against a brute-force evaluation of the ES kernel with wall images (9) at the Chebyshev
//      node heights; ⟨S F, u⟩ = ⟨F, J u⟩ to round-off in the Clenshaw–Curtis inner product;
//      the Clenshaw–Curtis weights integrate polynomials exactly;
//  (b) translation invariance of the self mobility under shifts within a grid cell in x, y;
//  (c) open geometry: the self mobility against a computed reference, the continuum DP-FCM
//      mobility of the same ES blob (independent of the grid, the solver and the spreading: Fourier
//      sum in x, y of the free-space-in-z Stokes Green's function, kz integral by quadrature, the
//      solver's documented k = 0 convention); the continuum free-space limit gives 1/(6πηR_h) with
//      the requested R_h (Table II / re-tuned β);
//  (d) bottom wall: μ∥, μ⊥ vs height against the Rotne–Prager–Blake self mobility (Swan & Brady
//      2007) plus the periodic images of the point Blake tensor (the paper's periodized reference);
//  (e) symmetry and positive definiteness of the assembled mobility, all three geometries;
//  (f) Lanczos samples: covariance M (statistical, fixed seed, 4.5σ per entry);
//  (g) RFD divergence against the finite difference of μ⊥(z) (statistical); with rotations, the
//      rotational drift Σ_j ∂_{r_j}·M^{ΩF}_{ij} against finite differences of apply() (two spheres);
//  (h) bad input → InvalidArgument naming the value;
//  (i) rotations (Parameters::torques, Eqs. (7), (11) by ES-kernel derivatives): S_τ against the
//      finite difference of the imaged dipole envelope (the exact ∂_z of (9), footnote 48);
//      ⟨S_τ τ, u⟩ = τ·J_Ω u to round-off; open box: μ^rr → 1/(8πηR_h³) (Table I R_h), μ^tr = 0;
//      bottom wall: μ^rr∥, μ^rr⊥, μ^tr vs Swan & Brady 2007 (RigidMultiblobsWall's
//      single_wall_self_mobility_with_rotation) plus the periodic images of Eq. (59); the 6N × 6N
//      mobility symmetric positive definite in all three geometries;
//  (j) pair mobilities (Sec. IV, Figs. 5–8, 10) against the Rotne–Prager–Blake tensor of
//      test/reference/RotnePragerBlake.h (itself checked against an independent point Blake tensor
//      and its half-curls), periodized over images (PRPB): ν^tt (m = 4, 6), ν^rr, ν^tr, ν^rt,
//      the self μ^tr rolling sign vs height; slit: ν_12 = ν_21ᵀ and Fig. 10's far field (ν_⊥ < 0
//      from d ≈ 4 R_h, (ν_∥ − ν_⊥)/2 → 3H/(32πηd²)).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "ErrorTesting.h"
#include "DenseMatrixTesting.h"
#include "Interactor/dpstokes/ChebyshevSpreading.h"
#include "Interactor/dpstokes/DoublyPeriodicFCMMobility.h"
#include "reference/RotnePragerBlake.h"
#include "utils/Philox.h"
#include "stokesian.h"

using namespace stokesian;

namespace {

constexpr bool inDouble = std::is_same_v<real, double>;
constexpr double kPi = 3.14159265358979323846;
using Mob = DoublyPeriodicFCMMobility;

// One particle system + mobility; columns of M by applying unit forces.
struct MobilityRun {
  System system{System::Parameters{11, 0, "warning"}};
  ParticleData particles;
  SimulationState state;
  Mob mobility;
  MobilityRun(const Box& box, const std::vector<Real3>& r, Mob::Parameters p = {}, double eta = 1, real radius = 1)
      : particles(system, int(r.size())), mobility(p) {
    particles.setPositions(r);
    particles.setRadii(radius);
    state.box = box;
    state.viscosity = real(eta);
    mobility.setConfiguration(particles, state);
  }
  std::vector<Real3> apply(const std::vector<Real3>& F) {
    DeviceBuffer<Real3> f(F), u;
    mobility.apply(f, nullptr, u, nullptr);
    return u.toHost();
  }
  // Dense 3N × 3N mobility (row-major, double).
  std::vector<double> matrix() {
    const int n = particles.size(), m = 3 * n;
    std::vector<double> M(std::size_t(m) * m);
    for (int col = 0; col < m; ++col) {
      std::vector<Real3> F(n, Real3{0, 0, 0});
      (&F[col / 3].x)[col % 3] = 1;
      const std::vector<Real3> U = apply(F);
      for (int row = 0; row < m; ++row) M[std::size_t(row) * m + col] = (&U[row / 3].x)[row % 3];
    }
    return M;
  }
  // [U; Ω] for forces and torques (rotations enabled).
  void apply6(const std::vector<Real3>& F, const std::vector<Real3>& T, std::vector<Real3>& U, std::vector<Real3>& W) {
    DeviceBuffer<Real3> f(F), t(T), u, w;
    mobility.apply(f, &t, u, &w);
    U = u.toHost();
    W = w.toHost();
  }
  // Dense 6N × 6N mobility [U; Ω] = M [F; τ] (row-major, double; index 3i + c forces, 3N + 3i + c torques).
  std::vector<double> matrix6() {
    const int n = particles.size(), m = 6 * n;
    std::vector<double> M(std::size_t(m) * m);
    for (int col = 0; col < m; ++col) {
      std::vector<Real3> F(n, Real3{0, 0, 0}), T(n, Real3{0, 0, 0}), U, W;
      (&(col < 3 * n ? F : T)[(col % (3 * n)) / 3].x)[col % 3] = 1;
      apply6(F, T, U, W);
      for (int row = 0; row < m; ++row)
        M[std::size_t(row) * m + col] = row < 3 * n ? (&U[row / 3].x)[row % 3] : (&W[(row - 3 * n) / 3].x)[row % 3];
    }
    return M;
  }
  // Self mobility (xx, yy, zz) of particle 0 alone.
  Real3 self() {
    const Real3 ux = apply({{1, 0, 0}})[0], uy = apply({{0, 1, 0}})[0], uz = apply({{0, 0, 1}})[0];
    return {ux.x, uy.y, uz.z};
  }
};

Mob::Parameters torqueParameters(int m = 6) {
  Mob::Parameters p;
  p.torques = true;
  p.support = m;
  return p;
}

using stokesian::testing::messageOf;

// ---- (a) spreading -------------------------------------------------------------------------

struct HostGrid {
  ChebyshevGrid g;
  DeviceBuffer<real> z, w;
  std::vector<double> zHost, wHost;
  HostGrid(int nx, int ny, int nz, real L, real z0, real H, bool bottom, bool top) {
    g.nx = nx;
    g.ny = ny;
    g.nz = nz;
    g.Lx = L;
    g.Ly = real(0.8) * L;
    g.z0 = z0;
    g.H = H;
    g.imageBottom = bottom;
    g.imageTop = top;
    wHost = clenshawCurtisWeights(nz, H);
    std::vector<real> zr(nz), wr(nz);
    for (int k = 0; k < nz; ++k) {
      zHost.push_back(z0 + chebyshevNode(k, nz, H));
      zr[k] = real(zHost[k]);
      wr[k] = real(wHost[k]);
    }
    z.copyFromHost(zr);
    w.copyFromHost(wr);
    g.nodeZ = z.data();
    g.weights = w.data();
  }
};

TEST(ChebyshevSpreading, ClenshawCurtisIntegratesPolynomialsExactly) {
  for (int nz : {5, 16, 33}) {
    const double H = 2.5;
    const std::vector<double> w = clenshawCurtisWeights(nz, H);
    for (int p = 0; p < nz; ++p) {  // exact for degree ≤ nz − 1
      double s = 0;
      for (int k = 0; k < nz; ++k) s += w[k] * std::pow(chebyshevNode(k, nz, H), p);
      EXPECT_NEAR(s, std::pow(H, p + 1) / (p + 1), 1e-12 * std::pow(H, p + 1)) << "nz " << nz << " degree " << p;
    }
  }
}

TEST(ChebyshevSpreading, MatchesBruteForceKernelWithWallImages) {
  const int m = 5, nx = 24, ny = 20, nz = 21;
  const real L = 12, H = 6;
  for (int geo = 0; geo < 3; ++geo) {
    const bool bottom = geo >= 1, top = geo == 2;
    HostGrid hg(nx, ny, nz, L, real(-1), H, bottom, top);
    const real hx = hg.g.hx(), hy = hg.g.hy();
    const TensorKernel<ESKernel> k{ESKernel(m, real(1.9 * m), hx), ESKernel(m, real(1.8 * m), hy),
                                   ESKernel(m, real(1.9 * m), hx)};
    const double alpha = k.z.halfWidth();
    std::mt19937 gen(3 + geo);
    std::uniform_real_distribution<double> ux(-L, 2 * L), uf(-1, 1);
    std::vector<Real3> r, F;
    const double zLow = bottom ? -1 : -1 + alpha, zHigh = top ? 5 : 5 - alpha;
    std::uniform_real_distribution<double> uz(zLow, zHigh);
    for (int i = 0; i < 12; ++i) {
      double z = uz(gen);
      if (i == 0 && bottom) z = -1 + 0.3 * alpha;  // overlapping the walls: the image is active
      if (i == 1 && top) z = 5 - 0.4 * alpha;
      r.push_back({real(ux(gen)), real(ux(gen)), real(z)});
      F.push_back({real(uf(gen)), real(uf(gen)), real(uf(gen))});
    }
    DeviceBuffer<Real3> dr(r), dF(F);
    DeviceBuffer<real> grid(3 * std::size_t(hg.g.points()));
    grid.fillZero();
    spreadChebyshev(hg.g, k, dr.data(), dF.data(), int(r.size()), grid.data());
    const std::vector<real> got = grid.toHost();
    // Brute force: every node, the minimum-image distance in x, y, direct kernel values.
    const auto phi = [&](const ESKernel& e, double d) { return double(e(real(d))); };
    double worst = 0, scale = 0;
    std::vector<double> want(got.size(), 0.0);
    for (std::size_t p = 0; p < r.size(); ++p)
      for (int kk = 0; kk < nz; ++kk)
        for (int j = 0; j < ny; ++j)
          for (int i = 0; i < nx; ++i) {
            double dx = i * double(hx) - r[p].x, dy = j * double(hy) - r[p].y;
            dx -= double(L) * std::round(dx / double(L));
            dy -= double(hg.g.Ly) * std::round(dy / double(hg.g.Ly));
            const double z = hg.zHost[kk];
            double wz = phi(k.z, z - r[p].z);
            if (bottom) wz -= phi(k.z, z - (2 * -1.0 - r[p].z));
            if (top) wz -= phi(k.z, z - (2 * 5.0 - r[p].z));
            const double w = phi(k.x, dx) * phi(k.y, dy) * wz;
            const std::size_t node = i + nx * (j + std::size_t(ny) * kk);
            for (int c = 0; c < 3; ++c) want[c * hg.g.points() + node] += w * (&F[p].x)[c];
          }
    for (std::size_t q = 0; q < got.size(); ++q) {
      worst = std::max(worst, std::fabs(got[q] - want[q]));
      scale = std::max(scale, std::fabs(want[q]));
    }
    EXPECT_LT(worst, (inDouble ? 1e-12 : 2e-5) * scale) << "geometry " << geo;
    // The force density vanishes on the wall nodes (φ^W odd about the wall).
    if (bottom)
      for (int c = 0; c < 3; ++c)
        for (int q = 0; q < nx * ny; ++q)
          EXPECT_LE(std::fabs(got[c * hg.g.points() + (nz - 1) * nx * ny + q]), 1e-6 * scale);
  }
}

// The adjoint identity ⟨S v, u⟩ = v·J u for 40 random particles and values v and a random grid
// field u, ⟨·,·⟩ the grid inner product hx hy Σ w_k (Clenshaw–Curtis): returns {lhs, rhs, Σ|terms of lhs|}.
template <class Spread, class Interpolate>
std::vector<double> adjointIdentity(const HostGrid& hg, bool bottom, bool top, unsigned seed, Spread spread,
                                    Interpolate interpolate) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-1, 1), ux(0, 10), uz(bottom ? 0 : 1.2, top ? 7 : 5.8);
  const int n = 40;
  std::vector<Real3> r, F;
  for (int i = 0; i < n; ++i) {
    r.push_back({real(ux(gen)), real(ux(gen)), real(uz(gen))});
    F.push_back({real(u(gen)), real(u(gen)), real(u(gen))});
  }
  const std::size_t G = 3 * std::size_t(hg.g.points());
  std::vector<real> v(G);
  for (real& x : v) x = real(u(gen));
  DeviceBuffer<Real3> dr(r), dF(F), dU(n);
  DeviceBuffer<real> grid(G), dv(v);
  grid.fillZero();
  spread(dr.data(), dF.data(), n, grid.data());
  interpolate(dv.data(), dr.data(), n, dU.data());
  const std::vector<real> SF = grid.toHost();
  const std::vector<Real3> Jv = dU.toHost();
  double lhs = 0, rhs = 0, lhsAbs = 0;
  const int plane = hg.g.nx * hg.g.ny;
  const double area = double(hg.g.hx()) * hg.g.hy();
  for (std::size_t q = 0; q < G; ++q) {
    const double t = area * hg.wHost[(q % hg.g.points()) / plane] * SF[q] * v[q];
    lhs += t;
    lhsAbs += std::fabs(t);
  }
  for (int i = 0; i < n; ++i) rhs += double(F[i].x) * Jv[i].x + double(F[i].y) * Jv[i].y + double(F[i].z) * Jv[i].z;
  return {lhs, rhs, lhsAbs};
}

TEST(ChebyshevSpreading, InterpolationIsTheAdjointOfSpreading) {
  for (int geo = 0; geo < 3; ++geo) {
    const bool bottom = geo >= 1, top = geo == 2;
    HostGrid hg(30, 28, 25, 10, 0, 7, bottom, top);
    const TensorKernel<ESKernel> k{ESKernel(6, 10, hg.g.hx()), ESKernel(6, 10, hg.g.hy()), ESKernel(6, 10, hg.g.hx())};
    const std::vector<double> e = adjointIdentity(
        hg, bottom, top, 17 + geo,
        [&](const Real3* r, const Real3* F, int n, real* g) { spreadChebyshev(hg.g, k, r, F, n, g); },
        [&](const real* v, const Real3* r, int n, Real3* U) { interpolateChebyshev(hg.g, k, v, r, n, U); });
    const double lhs = e[0], rhs = e[1], lhsAbs = e[2];
    EXPECT_NEAR(lhs, rhs, (inDouble ? 1e-13 : 3e-6) * lhsAbs) << "geometry " << geo;
  }
}

// ---- kernel parameters --------------------------------------------------------------------

TEST(DoublyPeriodicFCMMobility, ChoosesGridFromTheRadiusAndKeepsIt) {
  // The c(β) fit reproduces Table II at the table's β to 0.1%.
  for (int m : {4, 5, 6}) {
    const Mob::KernelTableRow row = Mob::kernelTable(m);
    EXPECT_NEAR(Mob::monopoleRadiusFactor(row.betaOverM * m) * m, row.radiusOverH, 1e-3 * row.radiusOverH);
    EXPECT_NEAR(Mob::retunedBeta(m, 1.0), row.betaOverM * m, 1e-9);
  }
  // Table III row M (m = 4, β/m = 1.87, N = 150 at L = 128.8 for R_h = 1.0155): the re-tuning
  // reproduces the paper's β.
  {
    const double Rh = 1.0155, h = 128.8 / 150;
    EXPECT_NEAR(Mob::retunedBeta(4, Rh / 1.2047 / h) / 4, 1.87, 0.01);
  }
  MobilityRun run(Box::periodicXY(20, 20).bottomWall(0), {{1, 2, 3}}, {}, 1, real(1.3));
  const Mob::Chosen& c = run.mobility.chosen();
  EXPECT_EQ(c.support, 5);  // tolerance 1e-3 → m = 5 (Table II %error 0.05)
  EXPECT_DOUBLE_EQ(c.radius, double(real(1.3)));
  EXPECT_LE(c.spacing.x, c.tableSpacing * (1 + 1e-6));
  EXPECT_EQ(c.grid.x, PSEMobility::fftFriendlySize(int(std::ceil(20 / c.tableSpacing))));
  // The re-tuned β keeps R_h = m h c(β) (Eq. (56)) with the table-corrected fit.
  const Mob::KernelTableRow row = Mob::kernelTable(5);
  const double cTable = Mob::monopoleRadiusFactor(row.betaOverM * 5);
  EXPECT_NEAR(5 * c.spacing.x * Mob::monopoleRadiusFactor(c.betaX) * row.radiusOverH / (5 * cTable), 1.3, 1e-6);
  EXPECT_GE(c.height, 3 + 1.5 * c.alpha - 1e-6);
  std::printf("[ DP-FCM   ] R_h 1.3, L 20: m %d grid %d x %d x %d h %.4f (table %.4f) beta/m %.4f z in [%g, %g]\n",
              c.support, c.grid.x, c.grid.y, c.grid.z, double(c.spacing.x), c.tableSpacing, c.betaX / 5, c.z0,
              c.z0 + c.height);
}

// ---- (b) translation invariance ------------------------------------------------------------

TEST(DoublyPeriodicFCMMobility, SelfMobilityIsTranslationInvariantInXY) {
  for (int m : {4, 5, 6}) {
    Mob::Parameters p;
    p.support = m;
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<Real3> values;
    double h = 0, beta = 0;
    for (int s = 0; s < 10; ++s) {
      // A grid cell is ≤ R_h/1.2; shifts of up to one table spacing cover a cell.
      const double shift = s == 0 ? 0 : 1;
      MobilityRun run(Box::periodicXY(16, 16).bottomWall(0), {{real(shift * u(gen)), real(shift * u(gen)), 3}}, p);
      h = run.mobility.chosen().spacing.x;
      beta = run.mobility.chosen().betaX / m;
      values.push_back(run.self());
    }
    const double mu0 = 1 / (6 * kPi);
    double worst[3] = {0, 0, 0};
    for (const Real3& v : values)
      for (int c = 0; c < 3; ++c) worst[c] = std::max(worst[c], std::fabs((&v.x)[c] - (&values[0].x)[c]) / mu0);
    std::printf("[ DP-FCM   ] m %d (h %.3f, beta/m %.3f, table %.3f): max |mu(shift) - mu(0)| / mu0 = %.2e (xx) %.2e (yy) "
                "%.2e (zz)\n", m, h, beta, Mob::kernelTable(m).betaOverM, worst[0], worst[1], worst[2]);
    // Table II %error = 4σ/R_h at the table's β: 0.37 (m = 4), 0.05 (m = 5), 0.02 (m = 6). Here L = 16
    // forces n = 20, 21, 25 and β re-tuned away from the optimum (printed), which costs invariance:
    // measured 1.1e-2, 9e-4, 1.3e-4 (m = 4 at the table β, L = 24.9: 3.9e-3, as the table says).
    // Bounds: those measurements with ~40% headroom for other shift draws, plus float rounding.
    const double bound = (m == 4 ? 1.5e-2 : (m == 5 ? 1.3e-3 : 2e-4)) + (inDouble ? 0 : 2e-5);
    for (int c = 0; c < 3; ++c) EXPECT_LT(worst[c], bound) << "m " << m << " component " << c;
  }
}

// ---- (c) open geometry against the continuum DP-FCM mobility ------------------------------

// 1-D ES kernel and its cosine transform φ̂(k) = ∫ φ cos(kz) dz (table, linear interpolation).
struct Spectrum1D {
  double alpha, beta, norm, dk;
  std::vector<double> table;
  double phi(double z) const {
    const double q = 1 - (z / alpha) * (z / alpha);
    return q > 0 ? std::exp(beta * (std::sqrt(q) - 1)) / norm : 0;
  }
  Spectrum1D(double a, double b, double kmax) : alpha(a), beta(b), dk(2e-3 / a) {
    const int nq = 4000;  // z = α sin θ
    double s = 0;
    for (int i = 0; i <= nq; ++i) {
      const double t = -kPi / 2 + kPi * i / nq, w = (i == 0 || i == nq) ? 1 : (i % 2 ? 4 : 2);
      s += w * std::exp(b * (std::cos(t) - 1)) * std::cos(t);
    }
    norm = a * s * kPi / nq / 3;
    const int nk = int(kmax / dk) + 2;
    table.resize(nk);
    for (int j = 0; j < nk; ++j) {
      const double k = j * dk;
      double f = 0;
      for (int i = 0; i <= nq; ++i) {
        const double t = -kPi / 2 + kPi * i / nq, w = (i == 0 || i == nq) ? 1 : (i % 2 ? 4 : 2);
        f += w * std::exp(b * (std::cos(t) - 1)) * std::cos(t) * std::cos(k * a * std::sin(t));
      }
      table[j] = a * f * kPi / nq / 3 / norm;
    }
  }
  double operator()(double k) const {
    const double t = std::fabs(k) / dk;
    const std::size_t j = std::size_t(t);
    if (j + 1 >= table.size()) return 0;
    return table[j] + (t - j) * (table[j + 1] - table[j]);
  }
};

// Continuum DP self mobility (η = 1) of the tensor-product blob φ_x φ_y φ_z in an open,
// xy-periodic domain L × L:  μ_ab = (1/L²) Σ_k φ̂x² φ̂y² ∫ dkz/2π φ̂z² Ĝ_ab(k, kz), with
// Ĝ = (I − K̂K̂)/K² for k ≠ 0 and, for k = 0, the solver's convention û(0, z) = −(1/2)∫|z − z'| f̂
// (μ_xx gets −E|Z − Z'|/(2L²), Z, Z' ~ φ_z; μ_zz gets 0, ŵ(0) = 0).
Real3 continuumOpenSelf(const Spectrum1D& sx, const Spectrum1D& sy, const Spectrum1D& sz, double L, double kmax) {
  const int nkz = 3000;
  const double dkz = kmax / nkz;
  std::vector<double> z2(nkz + 1), kz(nkz + 1), wq(nkz + 1);
  for (int i = 0; i <= nkz; ++i) {
    kz[i] = i * dkz;
    z2[i] = sz(kz[i]) * sz(kz[i]);
    wq[i] = ((i == 0 || i == nkz) ? 1 : (i % 2 ? 4 : 2)) * dkz / 3 / kPi;  // ∫_{-∞}^{∞} dkz/2π = (1/π)∫_0^∞
  }
  const int N = int(kmax * L / (2 * kPi)) + 1;
  double xx = 0, zz = 0;
  for (int a = -N; a <= N; ++a)
    for (int b = -N; b <= N; ++b) {
      if (a == 0 && b == 0) continue;
      const double kx = 2 * kPi * a / L, ky = 2 * kPi * b / L, k2 = kx * kx + ky * ky;
      const double pxy = sx(kx) * sx(kx) * sy(ky) * sy(ky);
      if (pxy < 1e-300) continue;
      double sxx = 0, szz = 0;
      for (int i = 0; i <= nkz; ++i) {
        const double K2 = k2 + kz[i] * kz[i], q = wq[i] * z2[i] / K2;
        sxx += q * (1 - kx * kx / K2);
        szz += q * (1 - kz[i] * kz[i] / K2);
      }
      xx += pxy * sxx;
      zz += pxy * szz;
    }
  // E|Z − Z'| = 2 ∫ P(1 − P) dz, P the cumulative distribution of φ_z.
  const int nz = 20000;
  double P = 0, e = 0;
  const double dz = 2 * sz.alpha / nz;
  for (int i = 0; i < nz; ++i) {
    const double z = -sz.alpha + (i + 0.5) * dz;
    P += sz.phi(z) * dz;
    e += 2 * P * (1 - P) * dz;
  }
  return {real((xx - e / 2) / (L * L)), real(0), real(zz / (L * L))};
}

// Continuum free-space self mobility (η = 1): (1/8π³) ∫ dK ∫ dΩ |Φ̂(KΩ)|² (1 − Ω_x²) (K² cancels).
double continuumFreeSpaceXX(const Spectrum1D& sx, const Spectrum1D& sy, const Spectrum1D& sz, double kmax) {
  const int nK = 1500, nt = 64, np = 128;
  std::vector<double> gx(nt), gw(nt);  // Gauss–Legendre on cos θ ∈ [−1, 1] by Newton
  for (int i = 0; i < nt; ++i) {
    double x = std::cos(kPi * (i + 0.75) / (nt + 0.5)), dp = 0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1, p1 = x;
      for (int l = 2; l <= nt; ++l) {
        const double p2 = ((2 * l - 1) * x * p1 - (l - 1) * p0) / l;
        p0 = p1;
        p1 = p2;
      }
      dp = nt * (x * p1 - p0) / (x * x - 1);
      const double dx = p1 / dp;
      x -= dx;
      if (std::fabs(dx) < 1e-15) break;
    }
    gx[i] = x;
    gw[i] = 2 / ((1 - x * x) * dp * dp);
  }
  double s = 0;
  const double dK = kmax / nK;
  for (int a = 0; a <= nK; ++a) {
    const double K = a * dK, wK = ((a == 0 || a == nK) ? 1 : (a % 2 ? 4 : 2)) * dK / 3;
    double ang = 0;
    for (int i = 0; i < nt; ++i)
      for (int j = 0; j < np; ++j) {
        const double c = gx[i], sn = std::sqrt(1 - c * c), ph = 2 * kPi * (j + 0.5) / np;
        const double ox = sn * std::cos(ph), oy = sn * std::sin(ph), oz = c;
        const double f = sx(K * ox) * sy(K * oy) * sz(K * oz);
        ang += gw[i] * (2 * kPi / np) * f * f * (1 - ox * ox);
      }
    s += wK * ang;
  }
  return s / (8 * kPi * kPi * kPi);
}

TEST(DoublyPeriodicFCMMobility, OpenGeometryMatchesTheContinuumDPMobility) {
  for (int m : {5, 6}) {
    for (double L : {24.0, 48.0}) {
      Mob::Parameters p;
      p.support = m;
      MobilityRun run(Box::periodicXY(real(L), real(L)), {{real(0.3), real(-0.2), real(4)}}, p);
      const Mob::Chosen& c = run.mobility.chosen();
      const Real3 mu = run.self();
      // Beyond k ~ β/α only the algebraic tail of the jump e^{−β} at ±α is left: |φ̂|² ≲ e^{−2β}(2/kα)²
      // < 1e-9 of the peak at 3β/α.
      const double kmax = 3 * c.betaX / c.alpha;
      const Spectrum1D sx(c.alpha, c.betaX, kmax), sy(0.5 * m * double(c.spacing.y), c.betaY, kmax),
          sz(c.alpha, c.betaX, kmax);
      Real3 ref = continuumOpenSelf(sx, sy, sz, L, kmax);
      ref.x += real(c.height / (2 * L * L));  // the net-force constant C = H of the open geometry (header)
      static double mu0 = 0;  // independent of L: once per m (the first L)
      if (L == 24.0) mu0 = continuumFreeSpaceXX(sx, sy, sz, kmax);
      const double Rcont = 1 / (6 * kPi * mu0);
      const double exx = std::fabs(mu.x - ref.x) / ref.x, ezz = std::fabs(mu.z - ref.z) / ref.z;
      std::printf("[ DP-FCM   ] open m %d L %g (grid %dx%dx%d): 6 pi R mu_xx = %.5f (continuum %.5f, err %.1e), "
                  "mu_zz %.5f (%.5f, err %.1e); continuum free-space R_h %.5f; K_xx = (1 - mu/mu0) L/R = %.3f, "
                  "K_zz = %.3f\n",
                  m, L, c.grid.x, c.grid.y, c.grid.z, 6 * kPi * mu.x, 6 * kPi * ref.x, exx, 6 * kPi * mu.z,
                  6 * kPi * ref.z, ezz, Rcont, (1 - ref.x / mu0) * L, (1 - ref.z / mu0) * L);
      // Grid vs continuum: the grid-invariance error of the kernel (Table II %error/4 per σ; mean
      // offsets of the same size) plus the Chebyshev z resolution at h: 2e-3 (m = 5), 1e-3 (m = 6).
      const double tol = m == 5 ? 2e-3 : 1e-3;
      EXPECT_LT(exx, tol) << "m " << m << " L " << L;
      EXPECT_LT(ezz, tol) << "m " << m << " L " << L;
      // The continuum blob has the requested radius R_h = 1 (Table II calibration, re-tuned β): the
      // table's R_h is the discrete-grid value (Fig. 1 protocol), within its quoted 3 digits.
      if (L == 24.0) EXPECT_NEAR(Rcont, 1.0, 2e-3) << "m " << m;
    }
  }
}

// ---- (d) bottom wall against periodized Rotne–Prager–Blake -----------------------------------

// Point Blake tensor (η = 1) between source and target at the same height h, horizontal offset
// (x, y): G_xx = (1/8π)[1/r + x²/r³ − 1/R − x²/R³ − 2h²(1/R³ − 3x²/R⁵)],
// G_zz = (1/8π)[1/r − 1/R − 2h²/R³ − 24h⁴/R⁵], r = √(x² + y²), R = √(r² + 4h²) (Blake 1971; the
// ρ → 0 limits without the Stokeslet give −9/16 a/h and −9/8 a/h of 1/(6πa), the RPB first terms).
void blake(double x, double y, double h, double& gxx, double& gzz) {
  const double r2 = x * x + y * y, r = std::sqrt(r2), R2 = r2 + 4 * h * h, R = std::sqrt(R2), R3 = R2 * R, R5 = R3 * R2;
  gxx = (1 / r + x * x / (r2 * r) - 1 / R - x * x / R3 - 2 * h * h * (1 / R3 - 3 * x * x / R5)) / (8 * kPi);
  gzz = (1 / r - 1 / R - 2 * h * h / R3 - 24 * h * h * h * h / R5) / (8 * kPi);
}
// Periodic images n ≠ 0 of the point Blake tensor, |n| ≤ 200, plus the far-field tail of xx
// (3h²x²/(2πρ⁵) integrated beyond ρ = 200.5 L: 3h²/(2 L² ρ_c)); the zz tail (ρ⁻⁵) is negligible.
void blakeImages(double L, double h, double& dxx, double& dzz) {
  const int N = 200;
  dxx = dzz = 0;
  for (int a = -N; a <= N; ++a)
    for (int b = -N; b <= N; ++b) {
      if ((a == 0 && b == 0) || a * a + b * b > N * N) continue;
      double gxx, gzz;
      blake(a * L, b * L, h, gxx, gzz);
      dxx += gxx;
      dzz += gzz;
    }
  dxx += 3 * h * h / (2 * L * L * (N + 0.5) * L);
}

TEST(DoublyPeriodicFCMMobility, BottomWallMatchesPeriodizedRotnePragerBlake) {
  const double L = 50, R = 1, mu0 = 1 / (6 * kPi * R);
  Mob::Parameters p;
  p.support = 6;
  std::printf("[ DP-FCM   ] bottom wall, L = %g R_h, m = 6: z/R  mu_par/mu0 (ref, rel err)  mu_perp/mu0 (ref, rel err)\n", L);
  for (double z : {1.5, 2.0, 3.0, 4.0, 6.0, 8.0}) {
    MobilityRun run(Box::periodicXY(real(L), real(L)).bottomWall(0), {{real(0.7), real(1.1), real(z)}}, p);
    const Real3 mu = run.self();
    const double s = R / z;
    // Swan & Brady 2007 (RPY sphere + Blake image system, h ≥ a). Faxén's exact-sphere series has
    // an extra −45/256 s⁴ in μ∥ (printed for comparison; FCM blobs are RPY-like, not rigid spheres).
    const double rpbPar = 1 - 9.0 / 16 * s + 1.0 / 8 * std::pow(s, 3) - 1.0 / 16 * std::pow(s, 5);
    const double faxenPar = rpbPar - 45.0 / 256 * std::pow(s, 4);
    const double rpbPerp = 1 - 9.0 / 8 * s + 1.0 / 2 * std::pow(s, 3) - 1.0 / 8 * std::pow(s, 5);
    double dxx, dzz;
    blakeImages(L, z, dxx, dzz);
    const double refPar = rpbPar + dxx / mu0, refPerp = rpbPerp + dzz / mu0;
    const double ePar = std::fabs(0.5 * (mu.x + mu.y) / mu0 - refPar) / refPar;
    const double ePerp = std::fabs(mu.z / mu0 - refPerp) / refPerp;
    std::printf("[ DP-FCM   ]   %.1f  %.5f (%.5f, %.1e)  %.5f (%.5f, %.1e)  [images %+.1e %+.1e; Faxen par %.5f]\n",
                z, 0.5 * (mu.x + mu.y) / mu0, refPar, ePar, mu.z / mu0, refPerp, ePerp, dxx / mu0, dzz / mu0,
                faxenPar + dxx / mu0);
    // FCM is not RPY: the wall interaction is that of the blob with its image at 2z, where the ES
    // blob and the RPY sphere differ at O((R/2z)³) (App. B: ≲ 1% in the pair mobility) and the
    // RPB series is truncated at (R/z)⁵. Bounds: 3% at z = 1.5 R (the series' edge; the paper shows
    // visible differences below 2R_h), 1% at 2–3 R, 0.3% from 4 R.
    const double tol = z < 2 ? 3e-2 : (z < 4 ? 1e-2 : 3e-3);
    EXPECT_LT(ePar, tol) << "z " << z;
    EXPECT_LT(ePerp, tol) << "z " << z;
  }
}

// ---- (e) symmetry and positive definiteness ------------------------------------------------

TEST(DoublyPeriodicFCMMobility, AssembledMobilityIsSymmetricPositiveDefinite) {
  const double L = 14;
  const Box boxes[3] = {Box::periodicXY(real(L), real(L)), Box::periodicXY(real(L), real(L)).bottomWall(0),
                        Box::periodicXY(real(L), real(L)).slit(0, 7)};
  for (int geo = 0; geo < 3; ++geo) {
    std::mt19937 gen(23 + geo);
    std::uniform_real_distribution<double> ux(-L / 2, L / 2), uz(geo == 0 ? 0 : 0.3, geo == 2 ? 6.7 : 5);
    std::vector<Real3> r;
    for (int i = 0; i < 7; ++i) r.push_back({real(ux(gen)), real(ux(gen)), real(uz(gen))});
   for (double zeta : {1.0, 2.0}) {
    Mob::Parameters p;
    p.zResolution = zeta;
    MobilityRun run(boxes[geo], r, p);
    const std::vector<double> M = run.matrix();
    const stokesian::testing::SymmetryCheck check = stokesian::testing::checkSymmetryAndDefiniteness(M, 21);
    const double asym = check.asymmetry, big = check.scale, pivot = check.smallestPivot;
    const bool pd = check.positiveDefinite;
    std::printf("[ DP-FCM   ] %s, N = 7, zResolution %g (nz %d): max|M - M^T| / max|M| = %.1e, Cholesky smallest "
                "pivot / max|M| = %.2e\n", boxes[geo].describe().c_str(), zeta, run.mobility.chosen().grid.z,
                asym / big, pivot / big);
    // J = Sᵀ W exactly (ChebyshevSpreading tests); the remaining asymmetry is that of the z
    // discretisation: Clenshaw–Curtis on nz nodes is exact only to degree nz − 1, not for the
    // products f·u of two grid fields, so L is self-adjoint in ⟨·,·⟩ only to the resolution of the
    // kernel in z. Measured (double and float alike): 6e-4 at the paper's nz rule (ζ = 1), 2e-7 at
    // ζ = 2, 3e-8 at ζ = 4: a discretisation error, not a bug.
    const double bound = zeta == 1 ? 1.5e-3 : (inDouble ? 1e-6 : 2e-5);
    EXPECT_LT(asym / big, bound) << boxes[geo].describe() << " zeta " << zeta;
    EXPECT_TRUE(pd) << boxes[geo].describe();
   }
  }
}

// ---- (f) Lanczos sample covariance ----------------------------------------------------------

// Var(Ĉ_ij) = (M_ii M_jj + M_ij²)/samples for Gaussian samples; the worst entry in standard errors.
double worstCovarianceDeviation(const std::vector<double>& M, const std::vector<double>& C, int m, int samples) {
  double worst = 0;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      const double sd = std::sqrt((M[i * m + i] * M[j * m + j] + M[i * m + j] * M[i * m + j]) / samples);
      worst = std::max(worst, std::fabs(C[i * m + j] - M[i * m + j]) / sd);
    }
  return worst;
}

// With the self-mobility scaling of the Lanczos operator (the default; D^(1/2) sqrt(D^(-1/2) M
// D^(-1/2)) W has covariance M for any positive D) and without: translation above a wall; and
// the 6N sample with rotations in a slit, heights near both walls so that D varies.
TEST(DoublyPeriodicFCMMobility, BrownianSamplesHaveCovarianceM) {
  for (const bool scaled : {true, false}) {
    Mob::Parameters p;
    p.scaleLanczosBySelfMobility = scaled;
    MobilityRun run(Box::periodicXY(12, 12).bottomWall(0), {{0, 0, real(1.6)}, {real(2.1), real(0.4), real(2.5)}}, p);
    const std::vector<double> M = run.matrix();
    const int m = 6, samples = 3000;
    std::vector<double> C(m * m, 0.0);
    DeviceBuffer<Real3> u;
    int iterations = 0;
    for (int s = 0; s < samples; ++s) {
      run.mobility.sampleSqrtMobility(99, std::uint64_t(s), u, nullptr);
      iterations = std::max(iterations, run.mobility.report().lanczosIterations);
      const std::vector<Real3> v = u.toHost();
      for (int i = 0; i < m; ++i)
        for (int j = 0; j < m; ++j) C[i * m + j] += double((&v[i / 3].x)[i % 3]) * (&v[j / 3].x)[j % 3] / samples;
    }
    // 21 distinct entries at 4.5σ: a false alarm has probability ~1.4e-4 (deterministic here:
    // fixed seed). A factor 2 in the scaling would be ~50σ off.
    const double worst = worstCovarianceDeviation(M, C, m, samples);
    std::printf("[ DP-FCM   ] Lanczos (%s): %d samples, at most %d iterations, worst |C - M| = %.2f sigma\n",
                scaled ? "self-mobility scaled" : "unscaled", samples, iterations, worst);
    EXPECT_LT(worst, 4.5) << (scaled ? "scaled" : "unscaled");
  }
  // 6N, rotations (m = 5), slit of height 5 with the two blobs 1.3 R_h from either wall.
  MobilityRun run(Box::periodicXY(10, 10).slit(0, 5), {{0, 0, real(1.3)}, {real(2.3), real(0.4), real(3.7)}},
                  torqueParameters(5));
  const std::vector<double> M = run.matrix6();
  const int m = 12, samples = 2000;
  std::vector<double> C(m * m, 0.0);
  DeviceBuffer<Real3> u, w;
  for (int s = 0; s < samples; ++s) {
    run.mobility.sampleSqrtMobility(98, std::uint64_t(s), u, &w);
    const std::vector<Real3> U = u.toHost(), W = w.toHost();
    std::vector<double> v;
    for (const Real3& x : U) v.insert(v.end(), {double(x.x), double(x.y), double(x.z)});
    for (const Real3& x : W) v.insert(v.end(), {double(x.x), double(x.y), double(x.z)});
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) C[i * m + j] += v[i] * v[j] / samples;
  }
  // 78 distinct entries at 4.8σ: a false alarm has probability ~1.2e-4.
  const double worst = worstCovarianceDeviation(M, C, m, samples);
  std::printf("[ DP-FCM   ] Lanczos with rotations in a slit (scaled): worst |C - M| = %.2f sigma\n", worst);
  EXPECT_LT(worst, 4.8);
}

// ---- (g) RFD divergence ---------------------------------------------------------------------

// Both estimators: addDivergence's central difference, and applyWithNoiseAndDrift's one-sided
// difference that shares M(q) with M·F (velocity − M F, with a non-zero F so that the shared
// product is exercised; kT = 1, no noise).
TEST(DoublyPeriodicFCMMobility, RandomFiniteDifferenceGivesTheDivergence) {
  const double z = 2, eps = 0.05;
  const Box box = Box::periodicXY(12, 12).bottomWall(0);
  const double plus = MobilityRun(box, {{0, 0, real(z + eps)}}).self().z, minus = MobilityRun(box, {{0, 0, real(z - eps)}}).self().z;
  const double want = (plus - minus) / (2 * eps);  // (∇·M)_z = ∂μ_zz/∂z for one particle
  const double mu0 = 1 / (6 * kPi);
  // The analytic derivative of the Swan–Brady (RPY + Blake) perpendicular self mobility,
  // μ⊥/μ0 = 1 - 9/8 s + 1/2 s³ - 1/8 s⁵ (s = R/z): dμ⊥/dz = μ0 (9/8 R/z² - 3/2 R³/z⁴ + 5/8 R⁵/z⁶).
  // FCM blobs differ from RPY spheres near the wall (~1% in μ⊥ at z = 2 R, more in its slope) and
  // the periodic images of this L = 12 R box add to the slope: bounded at 5%.
  const double analytic = mu0 * (9.0 / 8 / (z * z) - 1.5 / std::pow(z, 4) + 5.0 / 8 / std::pow(z, 6));
  EXPECT_GT(want, 0.1 * mu0);  // the divergence is not trivially zero here
  MobilityRun run(box, {{0, 0, real(z)}});
  const std::vector<Real3> force{{real(0.3), real(-0.2), real(-1.5)}};
  const Real3 mf = run.apply(force)[0];
  for (const bool shared : {false, true}) {
    const int samples = 2000;
    double mean[3] = {0, 0, 0}, sq[3] = {0, 0, 0};
    for (int s = 0; s < samples; ++s) {
      Real3 d;
      if (shared) {
        DeviceBuffer<Real3> f(force), u;
        run.mobility.applyWithNoiseAndDrift(f, nullptr, 0, 1, 7, std::uint64_t(s), u, nullptr);
        d = u.toHost()[0] - mf;
      } else {
        DeviceBuffer<Real3> drift(std::vector<Real3>{{0, 0, 0}});
        run.mobility.addDivergence(7, std::uint64_t(s), drift);
        d = drift.toHost()[0];
      }
      for (int c = 0; c < 3; ++c) {
        mean[c] += (&d.x)[c] / samples;
        sq[c] += (&d.x)[c] * (&d.x)[c] / samples;
      }
    }
    const char* what = shared ? "one-sided, shared M(q)" : "central";
    std::printf("[ DP-FCM   ] RFD (%s) at z = %g: <D> = (%.2e, %.2e, %.4e), finite difference d mu_zz/dz = %.4e, "
                "Swan-Brady %.4e\n", what, z, mean[0], mean[1], mean[2], want, analytic);
    for (int c = 0; c < 3; ++c) {
      const double se = std::sqrt((sq[c] - mean[c] * mean[c]) / samples);
      const double expected = c == 2 ? want : 0;
      // 5 standard errors of the sample mean, plus the finite-difference reference's own error
      // (O(eps²) and the grid rebuilt at z ± eps: ~1e-3 of μ0); with the shared product also the
      // float rounding of M(q)·(F − W̃/δ) (~1e-6 of its 1/δ scale: ~1e-3 of μ0 in float).
      const double extra = shared && !inDouble ? 2e-3 * mu0 : 0;
      EXPECT_LT(std::fabs(mean[c] - expected), 5 * se + 1e-3 * mu0 + extra) << what << " component " << c;
    }
    EXPECT_NEAR(mean[2], analytic, 0.05 * analytic + 5 * std::sqrt((sq[2] - mean[2] * mean[2]) / samples)) << what;
  }
}

// ---- (h) bad input -----------------------------------------------------------------------------

TEST(DoublyPeriodicFCMMobility, RejectsBadInput) {
  const auto expectMessage = [](const std::function<void()>& f, const std::vector<std::string>& pieces) {
    const std::string m = messageOf(f);
    for (const std::string& p : pieces) EXPECT_NE(m.find(p), std::string::npos) << "'" << p << "' not in: " << m;
  };
  const Box wall = Box::periodicXY(10, 10).bottomWall(0);
  expectMessage([&] { MobilityRun r(Box::periodic(10), {{0, 0, 1}}); }, {"periodic in x and y", "Box"});
  expectMessage([&] { MobilityRun r(Box::periodicXY(10, 10).sheared(real(0.2)), {{0, 0, 1}}); }, {"sheared"});
  expectMessage([&] { MobilityRun r(Box::periodicXY(10, 10).topWall(5), {{0, 0, 1}}); }, {"top wall alone"});
  expectMessage([&] { MobilityRun r(wall, {{0, 0, 1}, {1, 1, real(-0.25)}}); }, {"particle 1", "z = -0.25", "below the bottom wall"});
  expectMessage([&] { MobilityRun r(Box::periodicXY(10, 10).slit(0, 4), {{0, 0, real(4.5)}}); }, {"z = 4.5", "above the top wall"});
  expectMessage([&] { Mob::Parameters p; p.tolerance = 1e-5; Mob m(p); }, {"tolerance = 1e-05"});
  expectMessage([&] { Mob::Parameters p; p.support = 7; Mob m(p); }, {"support m = 7"});
  expectMessage([&] { Mob::Parameters p; p.heightMargin = 0.5; Mob m(p); }, {"heightMargin = 0.5"});
  expectMessage(
      [&] {
        System system{System::Parameters{1, 0, "warning"}};
        ParticleData particles(system, 2);
        particles.setPositions({{0, 0, 1}, {1, 1, 2}});
        particles.setRadii({1, real(1.5)});
        SimulationState state;
        state.box = wall;
        Mob m;
        m.setConfiguration(particles, state);
      },
      {"equal radii", "1.5"});
  expectMessage(
      [&] {
        MobilityRun run(wall, {{0, 0, 1}});
        DeviceBuffer<Real3> f(std::vector<Real3>(2, Real3{0, 0, 0})), u;
        run.mobility.apply(f, nullptr, u, nullptr);
      },
      {"2 forces for 1 particles"});
  expectMessage([&] { Mob::retunedBeta(4, 2.0); }, {"h_table/h = 2", "[4, 18]"});
}

// ---- (i) rotations --------------------------------------------------------------------------

TEST(ChebyshevSpreading, TorqueSpreadingIsTheCurlOfTheImagedDipoleEnvelope) {
  // S_τ τ = ½ ∇_x Δ^W_D(x_g − r) × τ against a brute-force evaluation with central differences of
  // the kernel functors in the NODE coordinate, Δ^W_D of (9) with its images: this checks the
  // derivative, its truncation (footnote 47; only the discarded edge tail, |φ'| ≲ e^{−β}, and the
  // difference across the e^{−β} jump at ±α differ) and the image sign of ∂_z (the exact ∂_z of
  // Δ^W_D; the "positive" image sign read literally, i.e. −∇_r Δ^W_D, differs from this by O(1) near
  // a wall: measured 1.4 of the peak).
  const int m = 6, nx = 24, ny = 24, nz = 25;
  for (int geo = 0; geo < 3; ++geo) {
    const bool bottom = geo >= 1, top = geo == 2;
    HostGrid hg(nx, ny, nz, 12, 0, 6, bottom, top);
    const real hx = hg.g.hx(), hy = hg.g.hy();
    const TensorKernel<ESKernel> k{ESKernel(m, real(2.216 * m), hx), ESKernel(m, real(2.216 * m), hy),
                                   ESKernel(m, real(2.216 * m), hx)};
    const DipoleKernel D = DipoleKernel::of(k);
    const Real3 r{real(3.3), real(4.1), real(bottom ? 0.6 : 2.9)}, tau{real(0.3), real(-0.8), real(0.5)};
    DeviceBuffer<Real3> dr(std::vector<Real3>{r}), dt(std::vector<Real3>{tau});
    DeviceBuffer<real> grid(3 * std::size_t(hg.g.points()));
    grid.fillZero();
    spreadTorquesChebyshev(hg.g, D, dr.data(), dt.data(), 1, grid.data());
    const std::vector<real> got = grid.toHost();
    const double delta = inDouble ? 1e-6 : 1e-3;
    const auto phi = [](const ESKernel& e, double d) { return double(e(real(d))); };
    const auto dphi = [&](const ESKernel& e, double d) { return (phi(e, d + delta) - phi(e, d - delta)) / (2 * delta); };
    const auto phiW = [&](double z) {
      double v = phi(k.z, z - r.z);
      if (bottom) v -= phi(k.z, z + r.z);
      if (top) v -= phi(k.z, z - (12.0 - r.z));
      return v;
    };
    double worst = 0, scale = 0;
    for (int kk = 0; kk < nz; ++kk)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          double dx = i * double(hx) - r.x, dy = j * double(hy) - r.y;
          dx -= 12.0 * std::round(dx / 12.0);
          dy -= double(hg.g.Ly) * std::round(dy / double(hg.g.Ly));
          const double z = hg.zHost[kk], wz = phiW(z), dz = (phiW(z + delta) - phiW(z - delta)) / (2 * delta);
          const double gx = dphi(k.x, dx) * phi(k.y, dy) * wz, gy = phi(k.x, dx) * dphi(k.y, dy) * wz,
                       gz = phi(k.x, dx) * phi(k.y, dy) * dz;
          const double want[3] = {0.5 * (gy * tau.z - gz * tau.y), 0.5 * (gz * tau.x - gx * tau.z),
                                  0.5 * (gx * tau.y - gy * tau.x)};
          const std::size_t node = i + nx * (j + std::size_t(ny) * kk);
          for (int c = 0; c < 3; ++c) {
            // Skip the two nodes at most per axis within δ of the support edge (FD across the jump).
            const bool edge = std::fabs(std::fabs(dx) - k.x.halfWidth()) < 2 * delta ||
                              std::fabs(std::fabs(dy) - k.y.halfWidth()) < 2 * delta;
            if (edge) continue;
            worst = std::max(worst, std::fabs(got[c * hg.g.points() + node] - want[c]));
            scale = std::max(scale, std::fabs(want[c]));
          }
        }
    std::printf("[ DP-FCM   ] torque spreading vs brute-force curl of the imaged envelope, geometry %d: max err / max = "
                "%.1e\n", geo, worst / scale);
    // Central difference O(δ²) plus float rounding ε/δ ~ 1e-4 of the peak, the truncated tail.
    EXPECT_LT(worst, 2e-3 * scale) << "geometry " << geo;
  }
}

TEST(ChebyshevSpreading, RotationInterpolationIsTheAdjointOfTorqueSpreading) {
  for (int geo = 0; geo < 3; ++geo) {
    const bool bottom = geo >= 1, top = geo == 2;
    HostGrid hg(30, 28, 25, 10, 0, 7, bottom, top);
    const DipoleKernel D = DipoleKernel::of(
        {ESKernel(6, real(13.3), hg.g.hx()), ESKernel(6, real(13.3), hg.g.hy()), ESKernel(6, real(13.3), hg.g.hx())});
    const std::vector<double> e = adjointIdentity(
        hg, bottom, top, 31 + geo,
        [&](const Real3* r, const Real3* T, int n, real* g) { spreadTorquesChebyshev(hg.g, D, r, T, n, g); },
        [&](const real* v, const Real3* r, int n, Real3* W) { interpolateRotationChebyshev(hg.g, D, v, r, n, W); });
    const double lhs = e[0], rhs = e[1], lhsAbs = e[2];
    std::printf("[ DP-FCM   ] <S_tau tau, u> - tau.J_Omega u, geometry %d: %.1e of sum|terms|\n", geo,
                std::fabs(lhs - rhs) / lhsAbs);
    EXPECT_NEAR(lhs, rhs, (inDouble ? 1e-13 : 3e-6) * lhsAbs) << "geometry " << geo;
  }
}

// The warp-per-particle path (CUDA's default) against the portable thread-per-particle loop, all
// four operators, bottom wall and slit, w = 6 and 4, and a fine slit grid where windows near the
// walls span more than 32 planes (the warp path's chunks of 32). On the CPU both run the portable
// loop: there only the dispatch is checked. 301 particles (not a multiple of a block's 8 warps), a
// third within α of each wall (clipped windows, active images), one on each wall (φ^W = 0: nothing
// spread), one on a node, one on the periodic edges, x, y over three periods (wrapped windows).
TEST(ChebyshevSpreading, TunedMatchesPortable) {
  struct Case {
    int m, nx, ny, nz;
    bool top;
    const char* name;
  };
  const Case cases[] = {{6, 30, 28, 25, false, "bottom wall, w = 6"}, {6, 30, 28, 25, true, "slit, w = 6"},
                        {4, 24, 20, 19, false, "bottom wall, w = 4"}, {4, 24, 20, 19, true, "slit, w = 4"},
                        {6, 24, 20, 81, true, "slit, w = 6, more than 32 planes"}};
  const real L = 10, z0 = -1, H = 6;
  const double tol = inDouble ? 1e-12 : 1e-5;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    HostGrid hg(c.nx, c.ny, c.nz, L, z0, H, true, c.top);
    const real hx = hg.g.hx(), hy = hg.g.hy();
    const auto es = [&](double betaPerPoint) {
      return TensorKernel<ESKernel>{ESKernel(c.m, real(betaPerPoint * c.m), hx),
                                    ESKernel(c.m, real(betaPerPoint * c.m), hy),
                                    ESKernel(c.m, real(betaPerPoint * c.m), hx)};
    };
    const TensorKernel<ESKernel> k = es(1.9);
    const DipoleKernel D = DipoleKernel::of(es(2.216));
    const double alpha = k.z.halfWidth();
    std::mt19937 gen(71 + c.m + c.nz + c.top);
    std::uniform_real_distribution<double> ux(-L, 2 * L), uf(-1, 1), unit(0, 1);
    const int n = 301;
    std::vector<Real3> r, F, T;
    int widest = 0;
    for (int i = 0; i < n; ++i) {
      double x = ux(gen), y = ux(gen), z;
      if (i % 3 == 0) z = z0 + alpha * unit(gen);
      else if (i % 3 == 1 && c.top) z = z0 + H - alpha * unit(gen);
      else z = z0 + H * unit(gen);
      if (i == 0) z = z0;
      if (i == 1) z = z0 + H;  // the slit's top wall; the open top of the grid otherwise
      if (i == 2) z = z0 + alpha;
      if (i == 3) x = y = 0;
      if (i == 4) {
        x = L;
        y = 2 * double(hg.g.Ly);
      }
      r.push_back({real(x), real(y), real(z)});
      F.push_back({real(uf(gen)), real(uf(gen)), real(uf(gen))});
      T.push_back({real(uf(gen)), real(uf(gen)), real(uf(gen))});
      const detail::ChebyshevWindow w = detail::chebyshevWindow(hg.g, c.m, c.m, real(alpha), r.back());
      widest = std::max(widest, w.kLast - w.kFirst + 1);
    }
    if (c.nz > 32) EXPECT_GT(widest, 32) << "no window exercises the chunks of 32 planes";
    const std::size_t G = 3 * std::size_t(hg.g.points());
    std::vector<real> field(G);
    for (real& v : field) v = real(uf(gen));
    DeviceBuffer<Real3> dr(r), dF(F), dT(T), dU(n);
    DeviceBuffer<real> grid(G), dField(field);
    // max |a − b| / max |a| over the components.
    const auto relativeDifference = [](const auto& a, const auto& b) {
      double diff = 0, largest = 0;
      for (std::size_t q = 0; q < a.size(); ++q) {
        diff = std::max(diff, std::fabs(double(a[q]) - double(b[q])));
        largest = std::max(largest, std::fabs(double(a[q])));
      }
      return diff / largest;
    };
    const auto components = [](const std::vector<Real3>& v) {
      std::vector<real> out;
      for (const Real3& x : v) out.insert(out.end(), {x.x, x.y, x.z});
      return out;
    };
    const auto spreadWith = [&](SpreadingAlgorithm algorithm, bool torques) {
      grid.fillZero();
      if (torques) spreadTorquesChebyshev(hg.g, D, dr.data(), dT.data(), n, grid.data(), {}, algorithm);
      else spreadChebyshev(hg.g, k, dr.data(), dF.data(), n, grid.data(), {}, algorithm);
      return grid.toHost();
    };
    const auto interpolateWith = [&](SpreadingAlgorithm algorithm, bool rotation) {
      if (rotation) interpolateRotationChebyshev(hg.g, D, dField.data(), dr.data(), n, dU.data(), {}, algorithm);
      else interpolateChebyshev(hg.g, k, dField.data(), dr.data(), n, dU.data(), {}, algorithm);
      return components(dU.toHost());
    };
    for (bool dipole : {false, true}) {
      const char* s = dipole ? "S_tau" : "S";
      const char* j = dipole ? "J_Omega" : "J";
      EXPECT_LE(relativeDifference(spreadWith(SpreadingAlgorithm::portable, dipole),
                                   spreadWith(SpreadingAlgorithm::tuned, dipole)), tol) << s;
      EXPECT_LE(relativeDifference(interpolateWith(SpreadingAlgorithm::portable, dipole),
                                   interpolateWith(SpreadingAlgorithm::tuned, dipole)), tol) << j;
    }
  }
}

// One particle: the 6 × 6 self block from unit forces and torques.
struct SelfBlock {
  double tt[3][3], tr[3][3], rt[3][3], rr[3][3];  // [velocity component][force/torque component]
  explicit SelfBlock(MobilityRun& run) {
    for (int b = 0; b < 3; ++b) {
      for (int torque = 0; torque < 2; ++torque) {
        std::vector<Real3> F(1, Real3{0, 0, 0}), T(1, Real3{0, 0, 0}), U, W;
        (&(torque ? T : F)[0].x)[b] = 1;
        run.apply6(F, T, U, W);
        for (int a = 0; a < 3; ++a) {
          (torque ? tr : tt)[a][b] = (&U[0].x)[a];
          (torque ? rr : rt)[a][b] = (&W[0].x)[a];
        }
      }
    }
  }
};

TEST(DoublyPeriodicFCMMobility, RotationalSelfMobilityInAnOpenBoxIsThatOfTableI) {
  // Table I: R_h = 1 for the dipole as for the monopole (3 digits). An open DP box has a genuine
  // O(R³/L²) rotational correction for τ ∥ the plane (a periodic sheet of rotlets drives a mean
  // shear: the k = 0 mode), none at that order for τ_z; so μ∥ is extrapolated in 1/L² from
  // L = 24, 48 and μ_zz is taken at L = 48.
  const double mur0 = 1 / (8 * kPi), mut0 = 1 / (6 * kPi);
  double par[2] = {0, 0}, perp[2] = {0, 0};
  const double Ls[2] = {24, 48};
  for (int i = 0; i < 2; ++i) {
    MobilityRun run(Box::periodicXY(real(Ls[i]), real(Ls[i])), {{real(0.3), real(-0.2), real(4)}}, torqueParameters());
    const SelfBlock s(run);
    par[i] = 0.5 * (s.rr[0][0] + s.rr[1][1]);
    perp[i] = s.rr[2][2];
    double coupling = 0, offdiag = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        coupling = std::max({coupling, std::fabs(s.tr[a][b]), std::fabs(s.rt[a][b])});
        if (a != b) offdiag = std::max(offdiag, std::fabs(s.rr[a][b]));
      }
    std::printf("[ DP-FCM   ] open L %g, m 6 (grid %d x %d x %d, beta_D/m %.4f): 8 pi mu_rr par %.5f perp %.5f; "
                "max|mu_tr|, |mu_rt| / (1/6 pi) = %.1e, max|offdiag mu_rr| / mu_r0 = %.1e\n",
                Ls[i], run.mobility.chosen().grid.x, run.mobility.chosen().grid.y, run.mobility.chosen().grid.z,
                run.mobility.chosen().dipoleBetaX / 6, par[i] / mur0, perp[i] / mur0, coupling / mut0, offdiag / mur0);
    // Rotation–translation coupling vanishes by symmetry (the open grid is centred on the
    // particle in z; in x, y it is broken only by the grid: Table I %error scale, ~1e-3).
    EXPECT_LT(coupling / mut0, 2e-3) << "L " << Ls[i];
    EXPECT_LT(offdiag / mur0, 2e-3) << "L " << Ls[i];
  }
  const double parInf = (par[1] * Ls[1] * Ls[1] - par[0] * Ls[0] * Ls[0]) / (Ls[1] * Ls[1] - Ls[0] * Ls[0]);
  const double ePar = std::fabs(parInf / mur0 - 1), ePerp = std::fabs(perp[1] / mur0 - 1);
  std::printf("[ DP-FCM   ] open: mu_rr par (L -> inf, 1/L^2) / mu_r0 = %.5f (err %.1e), perp (L 48) %.5f (err %.1e)\n",
              parInf / mur0, ePar, perp[1] / mur0, ePerp);
  // R_h³: Table I R_h to 3 digits (×3 in the cube), the fits to 0.04%, %error_D 0.21 (4σ): 0.5%.
  EXPECT_LT(ePar, 5e-3);
  EXPECT_LT(ePerp, 5e-3);
}

TEST(DoublyPeriodicFCMMobility, RotationNearABottomWallMatchesSwanBrady) {
  // Swan & Brady, Phys. Fluids 19, 113306 (2007), as coded in RigidMultiblobsWall
  // (mobility.single_wall_self_mobility_with_rotation): with s = R/h,
  //   μ^rr∥ = (1/8πηR³)(1 − 5/16 s³)   [= 1/(8πηR³) − (15/64) s³/(6πηR³)]
  //   μ^rr⊥ = (1/8πηR³)(1 − 1/8 s³)    [= 1/(8πηR³) − (3/32) s³/(6πηR³)]
  //   |M^rt_lm| = (3/32) s⁴ /(6πηR²) for (l, m) = (x, y), (y, x).
  // Sign: here U_x/τ_y > 0 and U_y/τ_x < 0, i.e. a sphere spun about ŷ translates along +x, the
  // direction it would roll on the wall (the microroller mechanism, Sec. V C). RigidMultiblobsWall
  // agrees: its single_wall_mobility_trans_times_torque adds +(1/8)(a/h)⁴/(8πηa²) = +(3/32)s⁴/(6πηa²)
  // to U_x/τ_y (and −… to U_y/τ_x; rot_times_force the transpose), i.e. M^tr_lm = +(3/32)s⁴ ε_zlm
  // /(6πηa²) with l the velocity index. An earlier note here read that as the opposite sign; it is
  // the same. test/reference/RotnePragerBlake.h codes it, checked against the half-curl of the
  // point Blake tensor (ReferenceRotnePragerBlakeIsConsistent), and SelfRotationTranslation...
  // checks the sign against PRPB.
  // The leading wall terms of the point rotlet's image (1/8 = (1/2)³ for τ_z). Periodic images in
  // x, y: negligible for rr at L = 96 (rotlet images decay faster than ρ⁻³); for tr the image pair
  // term of Eq. (59)–(60), ην^tr_yx ≈ (1/6π) 3 r̂_z r̂_x²/|r|², r = (Δx, Δy, 2z), summed (|n| ≤ 200
  // plus the tail z/(L² ρ_c)), which grows like z/L³ (the paper's plateau, Fig. 5).
  const double L = 96, R = 1, mur0 = 1 / (8 * kPi), mut0 = 1 / (6 * kPi);
  std::printf("[ DP-FCM   ] bottom wall, L = %g, m = 6: z  rr_par/mu0r (SB, err)  rr_perp/mu0r (SB, err)  "
              "tr_yx*6pi (SB+images, err) |tr_xy + tr_yx|, |rt - tr^T|\n", L);
  for (double z : {2.0, 3.0, 4.0}) {
    Mob::Parameters p = torqueParameters();
    p.zResolution = 2;  // symmetry M^rt = (M^tr)ᵀ to ~5 digits (the paper's check), not 3
    MobilityRun run(Box::periodicXY(real(L), real(L)).bottomWall(0), {{real(0.7), real(1.1), real(z)}}, p);
    const SelfBlock b(run);
    const double s = R / z;
    const double sbPar = 1 - 5.0 / 16 * s * s * s, sbPerp = 1 - 1.0 / 8 * s * s * s;
    double images = 0;
    const int N = 200;
    for (int i = -N; i <= N; ++i)
      for (int j = -N; j <= N; ++j) {
        if ((i == 0 && j == 0) || i * i + j * j > N * N) continue;
        const double dx = i * L, dy = j * L, dz = 2 * z, r2 = dx * dx + dy * dy + dz * dz;
        images += 3 * dz * dx * dx / (r2 * r2 * std::sqrt(r2)) / (6 * kPi);
      }
    images += z / (L * L * (N + 0.5) * L);
    const double sbTr = 3.0 / 32 * s * s * s * s * mut0 / (R * R) + images;
    const double par = 0.5 * (b.rr[0][0] + b.rr[1][1]) / mur0, perp = b.rr[2][2] / mur0;
    const double tryx = 0.5 * (b.tr[0][1] - b.tr[1][0]);  // U_x/τ_y and −U_y/τ_x (rolling sign)
    const double ePar = std::fabs(par - sbPar) / (1 - sbPar), ePerp = std::fabs(perp - sbPerp) / (1 - sbPerp);
    const double eTr = std::fabs(tryx - sbTr) / sbTr;
    double asym = 0;
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) asym = std::max(asym, std::fabs(b.rt[a][c] - b.tr[c][a]));
    std::printf("[ DP-FCM   ]   %.0f  %.5f (%.5f, %.1e of the wall term)  %.5f (%.5f, %.1e)  %.3e (%.3e, images %.1e; %.1e)"
                "  %.1e  %.1e\n", z, par, sbPar, ePar, perp, sbPerp, ePerp, tryx / mut0, sbTr / mut0, images / mut0, eTr,
                std::fabs(b.tr[0][1] + b.tr[1][0]) / mut0, asym / mut0);
    // Rolling sign (above): U_x/τ_y > 0, U_y/τ_x < 0.
    EXPECT_LT(b.tr[1][0], 0) << "z " << z;
    EXPECT_GT(b.tr[0][1], 0) << "z " << z;
    // rr: measured |μ/μ0r − SB| = 1.2e-3 (∥), 2.3e-3 (⊥) at every z: a z-independent offset, the
    // blob's R_h³ calibration (Table I %error_D 0.21, the open-box test: 1.3–1.7e-3), so the wall
    // terms themselves agree; bound 4e-3 of μ0r (the wall term is 3.9e-2 ∥, 1.6e-2 ⊥ at z = 2).
    // tr: measured 8%, 9%, 5% below SB + images at z = 2, 3, 4 (SB keeps only the (R/h)⁴ term;
    // the FCM blob is not an RPY sphere; Eq. (59) is the far-field image term): bound 15%.
    EXPECT_LT(std::fabs(par - sbPar), 4e-3) << "z " << z;
    EXPECT_LT(std::fabs(perp - sbPerp), 4e-3) << "z " << z;
    EXPECT_LT(eTr, 0.15) << "z " << z;
    // M^rt = (M^tr)ᵀ (the paper: to 5 digits).
    EXPECT_LT(asym / mut0, inDouble ? 1e-6 : 2e-5) << "z " << z;
  }
  // All components → 0 as the blob reaches the wall (Δ^W_D → 0 with its exact gradient).
  MobilityRun run(Box::periodicXY(24, 24).bottomWall(0), {{0, 0, real(1e-3)}}, torqueParameters());
  const SelfBlock b(run);
  double worst = 0;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) worst = std::max({worst, std::fabs(b.rr[a][c]) / mur0, std::fabs(b.tr[a][c]) / mut0});
  std::printf("[ DP-FCM   ] at the wall (z = 1e-3 R): max |mu_rr|/mu_r0, |mu_tr|/mu_t0 = %.1e\n", worst);
  EXPECT_LT(worst, 1e-2);
}

TEST(DoublyPeriodicFCMMobility, AssembledMobilityWithRotationsIsSymmetricPositiveDefinite) {
  const double L = 14;
  const Box boxes[3] = {Box::periodicXY(real(L), real(L)), Box::periodicXY(real(L), real(L)).bottomWall(0),
                        Box::periodicXY(real(L), real(L)).slit(0, 7)};
  for (int geo = 0; geo < 3; ++geo) {
    std::mt19937 gen(41 + geo);
    std::uniform_real_distribution<double> ux(-L / 2, L / 2), uz(geo == 0 ? 0 : 0.3, geo == 2 ? 6.7 : 5);
    std::vector<Real3> r;
    for (int i = 0; i < 4; ++i) r.push_back({real(ux(gen)), real(ux(gen)), real(uz(gen))});
    for (double zeta : {1.0, 2.0}) {
      Mob::Parameters p = torqueParameters();
      p.zResolution = zeta;
      MobilityRun run(boxes[geo], r, p);
      EXPECT_TRUE(run.mobility.hasTorques());
      const std::vector<double> M = run.matrix6();
      const stokesian::testing::SymmetryCheck check = stokesian::testing::checkSymmetryAndDefiniteness(M, 24);
      const double asym = check.asymmetry, big = check.scale, pivot = check.smallestPivot;
      const bool pd = check.positiveDefinite;
      std::printf("[ DP-FCM   ] %s, N = 4 with rotations, zResolution %g (nz %d): max|M - M^T| / max|M| = %.1e, "
                  "Cholesky smallest pivot / max|M| = %.2e\n", boxes[geo].describe().c_str(), zeta,
                  run.mobility.chosen().grid.z, asym / big, pivot / big);
      // J = Sᵀ W and J_Ω = S_τᵀ W exactly; what is left is L's self-adjointness at the z
      // resolution (translation-only test above: 6e-4 at ζ = 1, 2e-7 at ζ = 2).
      const double bound = zeta == 1 ? 1.5e-3 : (inDouble ? 1e-6 : 2e-5);
      EXPECT_LT(asym / big, bound) << boxes[geo].describe() << " zeta " << zeta;
      EXPECT_TRUE(pd) << boxes[geo].describe();
    }
  }
  // Brownian sample with rotations: finite, 6N Lanczos.
  MobilityRun run(boxes[1], {{0, 0, real(1.6)}, {real(2.1), real(0.4), real(2.5)}}, torqueParameters());
  DeviceBuffer<Real3> u, w;
  run.mobility.sampleSqrtMobility(5, 0, u, &w);
  ASSERT_EQ(w.size(), 2u);
  for (const Real3& v : w.toHost()) EXPECT_TRUE(std::isfinite(double(v.x)) && std::isfinite(double(v.z)));
  EXPECT_GT(run.mobility.report().lanczosIterations, 0);
}

TEST(DoublyPeriodicFCMMobility, TorqueKernelTableAndRejections) {
  // The fits reproduce Table I at the table's β (guide §3: 1.5591/1.7293 monopole, 1.5605/1.7311 dipole).
  for (int m : {5, 6}) {
    const Mob::TorqueKernelTableRow row = Mob::torqueKernelTable(m);
    EXPECT_NEAR(Mob::monopoleRadiusFactor(row.monopoleBetaOverM * m) * m, row.radiusOverH, 1e-3 * row.radiusOverH);
    EXPECT_NEAR(Mob::dipoleRadiusFactor(row.dipoleBetaOverM * m) * m, row.radiusOverH, 1e-3 * row.radiusOverH);
    EXPECT_NEAR(Mob::retunedTorqueBeta(m, 1.0, true), row.dipoleBetaOverM * m, 1e-9);
  }
  // Table III row "M and D" (m = 6, N = 216 at L = 128.8, R_h = 1.0155): β_M/m 1.38, β_D/m 2.3.
  const double ratio = 1.0155 / 1.7305 / (128.8 / 216);
  EXPECT_NEAR(Mob::retunedTorqueBeta(6, ratio, false) / 6, 1.38, 0.02);
  EXPECT_NEAR(Mob::retunedTorqueBeta(6, ratio, true) / 6, 2.3, 0.03);
  const std::string msg = messageOf([] {
    Mob::Parameters p;
    p.torques = true;
    p.support = 4;
    Mob m(p);
  });
  EXPECT_NE(msg.find("support m = 4"), std::string::npos) << msg;
  Mob::Parameters p;
  p.torques = true;
  MobilityRun run(Box::periodicXY(12, 12).bottomWall(0), {{0, 0, 2}}, p);
  EXPECT_EQ(run.mobility.chosen().support, 6);  // tolerance 1e-3: no Table I row qualifies → m = 6
  EXPECT_TRUE(run.mobility.chosen().torques);
}

// ---- (j) pair mobilities against Rotne–Prager–Blake (Sec. IV, Figs. 5–8; Fig. 10) ----------------
// Reference: test/reference/RotnePragerBlake.h (Swan & Brady 2007; receiver i, source j), periodized
// like the paper's PRPB by the direct image sum (rpbPeriodized below).

using stokesian::reference::RPBBlocks;
using stokesian::reference::rotnePragerBlakePair;
using stokesian::reference::rotnePragerBlakeSelf;

// Point Blake (1971) tensor, η = 1: velocity at x per unit point force at y above the wall z = 0,
// 8π G_ab = δ_ab/r + r_a r_b/r³ − δ_ab/R − R_a R_b/R³ + 2h s_b ∂_{R_b}[h R_a/R³ − δ_az/R − R_a R_z/R³],
// r = x − y, R = x − y* (y* the mirror image, h = y_z), s_b = +1 (b = x, y), −1 (b = z). Coded
// independently of the reference header, to check it.
void blakeTensor(const double x[3], const double y[3], double G[3][3]) {
  const double h = y[2], r[3] = {x[0] - y[0], x[1] - y[1], x[2] - y[2]}, R[3] = {x[0] - y[0], x[1] - y[1], x[2] + h};
  const double rn = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]), Rn = std::sqrt(R[0] * R[0] + R[1] * R[1] + R[2] * R[2]);
  const double r3 = rn * rn * rn, R3 = Rn * Rn * Rn, R5 = R3 * Rn * Rn;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      const double d = a == b ? 1 : 0;
      double g = d / rn + r[a] * r[b] / r3 - d / Rn - R[a] * R[b] / R3;
      const double D = h * (d / R3 - 3 * R[a] * R[b] / R5) + (a == 2 ? R[b] / R3 : 0) -
                       (d * R[2] + (b == 2 ? R[a] : 0)) / R3 + 3 * R[a] * R[2] * R[b] / R5;
      g += 2 * h * (b == 2 ? -1 : 1) * D;
      G[a][b] = g / (8 * kPi);
    }
}
double levi(int a, int b, int c) { return (a - b) * (b - c) * (c - a) / 2.0; }
// Point-particle blocks from G by central differences: rt_ab = ½ ε_acd ∂_{x_c} G_db (Ω = ½ ∇ × u at
// the receiver), tr_ab = ½ ε_bcd ∂_{y_c} G_ad (a point torque is the force couple ½ ∇ × (τ δ)),
// rr_ab = ½ ε_acd ∂_{x_c} tr_db.
RPBBlocks pointBlake(const double x[3], const double y[3]) {
  RPBBlocks p;
  blakeTensor(x, y, p.tt);
  const double dl = 1e-3;
  auto G = [&](int cx, double sx, int cy, double sy, double out[3][3]) {
    double xs[3] = {x[0], x[1], x[2]}, ys[3] = {y[0], y[1], y[2]};
    if (cx >= 0) xs[cx] += sx;
    if (cy >= 0) ys[cy] += sy;
    blakeTensor(xs, ys, out);
  };
  double dGx[3][3][3], dGy[3][3][3], d2[3][3][3][3];  // [c][.][.], [c][e][.][.]
  for (int c = 0; c < 3; ++c) {
    double gp[3][3], gm[3][3];
    G(c, dl, -1, 0, gp);
    G(c, -dl, -1, 0, gm);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) dGx[c][a][b] = (gp[a][b] - gm[a][b]) / (2 * dl);
    G(-1, 0, c, dl, gp);
    G(-1, 0, c, -dl, gm);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) dGy[c][a][b] = (gp[a][b] - gm[a][b]) / (2 * dl);
    for (int e = 0; e < 3; ++e) {
      double pp[3][3], pm[3][3], mp[3][3], mm[3][3];
      G(c, dl, e, dl, pp);
      G(c, dl, e, -dl, pm);
      G(c, -dl, e, dl, mp);
      G(c, -dl, e, -dl, mm);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) d2[c][e][a][b] = (pp[a][b] - pm[a][b] - mp[a][b] + mm[a][b]) / (4 * dl * dl);
    }
  }
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      double rt = 0, tr = 0, rr = 0;
      for (int c = 0; c < 3; ++c)
        for (int d = 0; d < 3; ++d) {
          rt += 0.5 * levi(a, c, d) * dGx[c][d][b];
          tr += 0.5 * levi(b, c, d) * dGy[c][a][d];
          for (int e = 0; e < 3; ++e)
            for (int f = 0; f < 3; ++f) rr += 0.25 * levi(a, c, d) * levi(b, e, f) * d2[c][e][d][f];
        }
      p.rt[a][b] = rt;
      p.tr[a][b] = tr;
      p.rr[a][b] = rr;
    }
  return p;
}
double blockMax(const double m[3][3]) {
  double s = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) s = std::max(s, std::fabs(m[a][b]));
  return s;
}
double blockDiff(const double m[3][3], const double n[3][3], bool transpose = false) {
  double s = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) s = std::max(s, std::fabs(m[a][b] - (transpose ? n[b][a] : n[a][b])));
  return s;
}

TEST(DoublyPeriodicFCMMobility, ReferenceRotnePragerBlakeIsConsistent) {
  const double mu0 = 1 / (6 * kPi), mur0 = 1 / (8 * kPi);
  // (i) Self blocks: the Swan–Brady self series (s = a/h), rolling sign of the couplings.
  for (double h : {1.0, 1.5, 2.0, 4.0}) {
    const double r[3] = {0.3, -0.7, h}, s = 1 / h;
    const RPBBlocks b = rotnePragerBlakeSelf(r, 1);
    double want[4][3][3] = {};
    want[0][0][0] = want[0][1][1] = mu0 * (1 - 9.0 / 16 * s + 1.0 / 8 * std::pow(s, 3) - 1.0 / 16 * std::pow(s, 5));
    want[0][2][2] = mu0 * (1 - 9.0 / 8 * s + 1.0 / 2 * std::pow(s, 3) - 1.0 / 8 * std::pow(s, 5));
    want[1][0][1] = 3.0 / 32 * std::pow(s, 4) * mu0;  // tr: U_x/τ_y > 0 (rolling)
    want[1][1][0] = -want[1][0][1];
    want[2][1][0] = want[1][0][1];  // rt = trᵀ
    want[2][0][1] = -want[1][0][1];
    want[3][0][0] = want[3][1][1] = mur0 * (1 - 5.0 / 16 * std::pow(s, 3));
    want[3][2][2] = mur0 * (1 - 1.0 / 8 * std::pow(s, 3));
    EXPECT_LT(blockDiff(b.tt, want[0]), 1e-13) << h;
    EXPECT_LT(blockDiff(b.tr, want[1]), 1e-13) << h;
    EXPECT_LT(blockDiff(b.rt, want[2]), 1e-13) << h;
    EXPECT_LT(blockDiff(b.rr, want[3]), 1e-13) << h;
  }
  // The test's point Blake tensor agrees with the (xx, zz) one of the self-mobility test.
  {
    const double x[3] = {2.5, 0, 3}, y[3] = {0, 0, 3};
    double G[3][3], gxx, gzz;
    blakeTensor(x, y, G);
    blake(-2.5, 0, 3, gxx, gzz);
    EXPECT_NEAR(G[0][0], gxx, 1e-14);
    EXPECT_NEAR(G[2][2], gzz, 1e-14);
  }
  // (ii) Reciprocity ν_ij = ν_jiᵀ (tt, rr; tr_ij = rt_jiᵀ holds by construction); radius 1.3, η 0.7.
  std::mt19937 gen(12);
  std::uniform_real_distribution<double> u(-6, 6), uz(1.3, 8);
  double worst = 0;
  for (int t = 0; t < 20; ++t) {
    const double ri[3] = {u(gen), u(gen), uz(gen)}, rj[3] = {u(gen), u(gen), uz(gen)};
    const RPBBlocks p = rotnePragerBlakePair(ri, rj, 1.3, 0.7), q = rotnePragerBlakePair(rj, ri, 1.3, 0.7);
    worst = std::max({worst, blockDiff(p.tt, q.tt, true) / blockMax(p.tt), blockDiff(p.rr, q.rr, true) / blockMax(p.rr),
                      blockDiff(p.tr, q.rt, true) / blockMax(p.tr)});
  }
  EXPECT_LT(worst, 1e-12);
  // (iii) Far field: RPB → the point Blake tensor and its half-curls, the difference the Faxén
  // O(a²/ρ²) terms; receiver and source at different heights (h-dependent wall terms). A sign or
  // index-order error would be O(1); the measured differences fall like ρ⁻² (×4 per doubling).
  std::printf("[ DP-FCM   ] RPB reference vs point Blake tensor (+ half-curls, finite differences), max|diff|/max|block|:\n");
  double prev[4] = {0, 0, 0, 0};
  for (double scale : {1.0, 2.0, 4.0}) {
    const double ri[3] = {0.3, -0.4, 3 * scale}, rj[3] = {0.3 + 12 * scale, 4 * scale - 0.4, 5 * scale};
    const RPBBlocks p = rotnePragerBlakePair(ri, rj, 1), g = pointBlake(ri, rj);
    const double e[4] = {blockDiff(p.tt, g.tt) / blockMax(g.tt), blockDiff(p.tr, g.tr) / blockMax(g.tr),
                         blockDiff(p.rt, g.rt) / blockMax(g.rt), blockDiff(p.rr, g.rr) / blockMax(g.rr)};
    std::printf("[ DP-FCM   ]   |ri - rj| = %.1f a: tt %.1e  tr %.1e  rt %.1e  rr %.1e\n", 13.3 * scale, e[0], e[1], e[2], e[3]);
    // tt, tr, rt: a²/ρ² = 5.6e-3 at ρ = 13.3 a, with O(1) Faxén coefficients (a²/3 ∇², a²/6 ∇² of
    // the image terms); measured 1.6e-2, 1.5e-2, 7.7e-3, falling ×4 per doubling. rr: Swan & Brady's
    // rr wall term is exactly the half-curl of the point result (no Faxén term at that order):
    // agreement to the finite differences (~1e-8 .. 2e-7, round-off/δ² growing as rr decays).
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT(e[k], 3e-2 / (scale * scale)) << "block " << k << " scale " << scale;
      if (scale > 1) EXPECT_LT(e[k], 0.3 * prev[k]) << "block " << k << " scale " << scale;  // ∝ ρ⁻²
      prev[k] = e[k];
    }
    EXPECT_LT(e[3], 2e-6) << "rr, scale " << scale;
  }
}

// PRPB: Σ over the periodic images n (|n| ≤ N, a disk) of the source, lattice period L.
RPBBlocks rpbPeriodized(const double ri[3], const double rj[3], double L, bool self, bool withCentral = true, int N = 100) {
  RPBBlocks s;
  for (int a = -N; a <= N; ++a)
    for (int b = -N; b <= N; ++b) {
      if (a * a + b * b > N * N) continue;
      const bool central = a == 0 && b == 0;
      if (central && !withCentral) continue;
      const double rs[3] = {rj[0] + a * L, rj[1] + b * L, rj[2]};
      const RPBBlocks p = central && self ? rotnePragerBlakeSelf(ri, 1) : rotnePragerBlakePair(ri, rs, 1);
      for (int c = 0; c < 3; ++c)
        for (int d = 0; d < 3; ++d) {
          s.tt[c][d] += p.tt[c][d];
          s.tr[c][d] += p.tr[c][d];
          s.rt[c][d] += p.rt[c][d];
          s.rr[c][d] += p.rr[c][d];
        }
    }
  return s;
}

// Pair blocks of the DP-FCM from unit forcing of particle `source`, read at particle `receiver`.
RPBBlocks fcmPair(MobilityRun& run, int receiver, int source, bool torques) {
  RPBBlocks out;
  const int n = run.particles.size();
  for (int col = 0; col < (torques ? 6 : 3); ++col) {
    std::vector<Real3> F(n, Real3{0, 0, 0}), T(n, Real3{0, 0, 0}), U, W;
    (&(col < 3 ? F : T)[source].x)[col % 3] = 1;
    if (torques) {
      run.apply6(F, T, U, W);
    } else {
      U = run.apply(F);
    }
    for (int a = 0; a < 3; ++a) {
      (col < 3 ? out.tt : out.tr)[a][col % 3] = (&U[receiver].x)[a];
      if (torques) (col < 3 ? out.rt : out.rr)[a][col % 3] = (&W[receiver].x)[a];
    }
  }
  return out;
}

TEST(DoublyPeriodicFCMMobility, PairMobilityAtEqualHeightMatchesPeriodizedRotnePragerBlake) {
  // Fig. 6: two blobs at the same height z, separated by d along x; force on particle 2 (source),
  // velocity of particle 1 (receiver). L = 64 R_h; the periodic images are not subtracted from
  // DP-FCM but added to the reference (PRPB, |n| ≤ 100; printed "img"), as in the paper.
  const double L = 64, mu0 = 1 / (6 * kPi);
  const int comp[5][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 2}, {2, 0}};
  const char* names[5] = {"xx", "yy", "zz", "xz", "zx"};
  for (int m : {6, 4}) {
    Mob::Parameters p;
    p.support = m;
    std::printf("[ DP-FCM   ] pair tt, bottom wall, L = %g, m = %d: 6 pi eta R nu (PRPB; |FCM - PRPB|/mu0, rel)\n", L, m);
    for (double z : {1.5, 3.0, 6.0}) {
      for (double d : {3.0, 4.0, 8.0}) {
        const double r1[3] = {0.37, 0.21, z}, r2[3] = {0.37 + d, 0.21, z};
        MobilityRun run(Box::periodicXY(real(L), real(L)).bottomWall(0),
                        {{real(r1[0]), real(r1[1]), real(z)}, {real(r2[0]), real(r2[1]), real(z)}}, p);
        const RPBBlocks f = fcmPair(run, 0, 1, false), ref = rpbPeriodized(r1, r2, L, false);
        const RPBBlocks img = rpbPeriodized(r1, r2, L, false, false);
        std::printf("[ DP-FCM   ]   z %.1f d %.0f:", z, d);
        for (int k = 0; k < 5; ++k) {
          const int a = comp[k][0], b = comp[k][1];
          const double got = f.tt[a][b], want = ref.tt[a][b], err = std::fabs(got - want) / mu0;
          std::printf("  %s %+.4f (%+.4f; %.1e, %.1e)", names[k], got / mu0, want / mu0, err, err * mu0 / std::fabs(want));
          // Bounds (units of μ0 = 1/(6πηR_h)): the FCM blob is not the RPY sphere. Its pair
          // mobility differs from RPY at O((R/d)³) of μ0 (App. B: f, g within ~1% at d ~ 3–4 R,
          // i.e. ~2e-3 μ0), and its wall interaction (blob–image at 2z) differs from RPB as in
          // the self test (≤ 1e-2 μ0 at z = 1.5, the (R/z)⁵ truncation of Swan–Brady; the paper
          // shows visible differences below 2R_h); m = 4's grid non-invariance (Table II 0.37%) is
          // of relative size, ≲ 1e-3 μ0 here.
          // Measured (printed): at most 2.6e-3 (z = 1.5, d = 3), 2.0e-3 (z ≥ 3, d = 3), ≤ 1.5e-3 at
          // d ≥ 4, m = 4 and m = 6 alike; bounds 6e-3 (z < 2) and 4e-3.
          const double tol = z < 2 ? 6e-3 : 4e-3;
          EXPECT_LT(err, tol) << names[k] << " z " << z << " d " << d << " m " << m;
        }
        std::printf("  [img xx %+.1e zz %+.1e]\n", img.tt[0][0] / mu0, img.tt[2][2] / mu0);
      }
    }
  }
}

TEST(DoublyPeriodicFCMMobility, RotationPairMobilityMatchesPeriodizedRotnePragerBlake) {
  // Figs. 7–8: m = 6 with torques, the Fig. 6 geometry (same z, d along x). Forcing on particle 2
  // (F and τ), response of particle 1, plus τ on particle 1 for the symmetry ν^rt_12 = (ν^tr_21)ᵀ.
  const double L = 64, mu0 = 1 / (6 * kPi), mur0 = 1 / (8 * kPi), mutr0 = 1 / (6 * kPi);
  std::printf("[ DP-FCM   ] pair rr (units 1/8 pi eta R^3) and tr (units 1/6 pi eta R^2), bottom wall, L = %g, m = 6: "
              "FCM (PRPB; |FCM - PRPB| in those units)\n", L);
  for (double z : {2.0, 4.0}) {
    for (double d : {3.0, 4.0, 8.0}) {
      const double r1[3] = {0.37, 0.21, z}, r2[3] = {0.37 + d, 0.21, z};
      MobilityRun run(Box::periodicXY(real(L), real(L)).bottomWall(0),
                      {{real(r1[0]), real(r1[1]), real(z)}, {real(r2[0]), real(r2[1]), real(z)}}, torqueParameters());
      const RPBBlocks f = fcmPair(run, 0, 1, true), back = fcmPair(run, 1, 0, true);
      const RPBBlocks ref = rpbPeriodized(r1, r2, L, false);
      std::printf("[ DP-FCM   ]   z %.0f d %.0f: rr xx %+.5f (%+.5f; %.1e) yy %+.5f (%+.5f; %.1e) zz %+.5f (%+.5f; %.1e) "
                  "xz %+.5f (%+.5f; %.1e) zx %+.5f (%+.5f; %.1e)\n", z, d,
                  f.rr[0][0] / mur0, ref.rr[0][0] / mur0, std::fabs(f.rr[0][0] - ref.rr[0][0]) / mur0,
                  f.rr[1][1] / mur0, ref.rr[1][1] / mur0, std::fabs(f.rr[1][1] - ref.rr[1][1]) / mur0,
                  f.rr[2][2] / mur0, ref.rr[2][2] / mur0, std::fabs(f.rr[2][2] - ref.rr[2][2]) / mur0,
                  f.rr[0][2] / mur0, ref.rr[0][2] / mur0, std::fabs(f.rr[0][2] - ref.rr[0][2]) / mur0,
                  f.rr[2][0] / mur0, ref.rr[2][0] / mur0, std::fabs(f.rr[2][0] - ref.rr[2][0]) / mur0);
      std::printf("[ DP-FCM   ]              tr xy %+.5f (%+.5f; %.1e) yx %+.5f (%+.5f; %.1e) yz %+.5f (%+.5f; %.1e) "
                  "zy %+.5f (%+.5f; %.1e)  max|tr - ref| %.1e; tt xx %+.4f (%+.4f)\n",
                  f.tr[0][1] / mutr0, ref.tr[0][1] / mutr0, std::fabs(f.tr[0][1] - ref.tr[0][1]) / mutr0,
                  f.tr[1][0] / mutr0, ref.tr[1][0] / mutr0, std::fabs(f.tr[1][0] - ref.tr[1][0]) / mutr0,
                  f.tr[1][2] / mutr0, ref.tr[1][2] / mutr0, std::fabs(f.tr[1][2] - ref.tr[1][2]) / mutr0,
                  f.tr[2][1] / mutr0, ref.tr[2][1] / mutr0, std::fabs(f.tr[2][1] - ref.tr[2][1]) / mutr0,
                  blockDiff(f.tr, ref.tr) / mutr0, f.tt[0][0] / mu0, ref.tt[0][0] / mu0);
      // Bounds. rr: the pair values are O((R/d)³) μr0 (≤ 0.033 here); the FCM dipole blob
      // differs from the RPY sphere at higher order and by the Table I R_h³ calibration (~2e-3
      // relative), the wall terms as in the self test: measured ≤ 1.8e-4 μr0, bound 5e-4 μr0.
      // tr, rt: O((R/d)²) μtr0 couplings (≤ 0.08 here), FCM vs RPB a few % of them (the self
      // coupling: 5–9%, previous test): measured ≤ 5.2e-4 μtr0 (z = 2, d = 3), bound 1.2e-3 μtr0.
      EXPECT_LT(blockDiff(f.rr, ref.rr) / mur0, 5e-4) << "z " << z << " d " << d;
      EXPECT_LT(blockDiff(f.tr, ref.tr) / mutr0, 1.2e-3) << "z " << z << " d " << d;
      EXPECT_LT(blockDiff(f.rt, ref.rt) / mutr0, 1.2e-3) << "z " << z << " d " << d;
      // ν^rt_12 = (ν^tr_21)ᵀ (zResolution 1: L self-adjoint to ~6e-4 of max|M|, the symmetry tests).
      EXPECT_LT(blockDiff(f.rt, back.tr, true), 1.5e-3 * mu0) << "z " << z << " d " << d;
      // Signs of the dominant couplings agree with the reference.
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
          if (std::fabs(ref.tr[a][b]) > 5e-3 * mutr0) EXPECT_GT(f.tr[a][b] * ref.tr[a][b], 0) << a << b << " z " << z << " d " << d;
    }
  }
}

TEST(DoublyPeriodicFCMMobility, SelfRotationTranslationCouplingHasTheRollingSign) {
  // Fig. 5: μ^tr_yx vs height, one blob, L = 64, m = 6. The code's convention [U; Ω] = M [F; τ]:
  // tr[a][b] = U_a/τ_b. A torque about +ŷ makes the sphere move along +x̂ (U_x/τ_y > 0), the
  // direction it would roll on the wall (U = Ω × a ẑ: U_x = a Ω_y); Swan & Brady / the reference
  // header: U_x/τ_y = +(3/32)(R/h)⁴/(6πηR²) self, plus the periodic images (PRPB: the paper's
  // plateau, which grows like z/L³).
  const double L = 64, mut0 = 1 / (6 * kPi);
  std::printf("[ DP-FCM   ] self mu_tr, bottom wall, L = %g, m = 6: z  6 pi eta R^2 (U_x/tau_y, -U_y/tau_x)  PRPB  "
              "(RPB alone)  rel err vs PRPB\n", L);
  for (double z : {1.5, 2.0, 3.0, 5.0, 8.0}) {
    const double r[3] = {0.37, 0.21, z};
    MobilityRun run(Box::periodicXY(real(L), real(L)).bottomWall(0), {{real(r[0]), real(r[1]), real(z)}}, torqueParameters());
    Mob::Parameters p2 = torqueParameters();
    p2.zResolution = 2;
    MobilityRun run2(Box::periodicXY(real(L), real(L)).bottomWall(0), {{real(r[0]), real(r[1]), real(z)}}, p2);
    const RPBBlocks f = fcmPair(run, 0, 0, true), f2 = fcmPair(run2, 0, 0, true), ref = rpbPeriodized(r, r, L, true),
                    alone = rotnePragerBlakeSelf(r, 1);
    const double err = std::fabs(f.tr[0][1] - ref.tr[0][1]) / ref.tr[0][1];
    const double err2 = std::fabs(f2.tr[0][1] - ref.tr[0][1]) / ref.tr[0][1];
    std::printf("[ DP-FCM   ]   %.1f  %+.4e %+.4e  %+.4e  (%+.4e)  %.1e  [zResolution 2: %+.4e, %.1e; nz %d -> %d]\n", z,
                f.tr[0][1] / mut0, -f.tr[1][0] / mut0, ref.tr[0][1] / mut0, alone.tr[0][1] / mut0, err, f2.tr[0][1] / mut0,
                err2, run.mobility.chosen().grid.z, run2.mobility.chosen().grid.z);
    EXPECT_GT(f.tr[0][1], 0) << "z " << z;  // rolling sign
    EXPECT_LT(f.tr[1][0], 0) << "z " << z;
    EXPECT_GT(ref.tr[0][1], 0) << "z " << z;  // and the reference agrees
    EXPECT_GT(f.rt[1][0], 0) << "z " << z;    // Ω_y/F_x > 0: pushed along +x̂, it turns as if rolling
    EXPECT_GT(f2.tr[0][1], 0) << "z " << z;
    // Magnitude. zResolution 2 (z converged): measured 9.4%, 7.5%, 6.0%, 3.7%, 5.1% below/off PRPB
    // at z = 1.5, 2, 3, 5, 8 (the blob is not an RPY sphere; SB keeps only the (R/h)⁴ self term):
    // bound 12%. zResolution 1 (the paper's nz rule): the same plus an absolute z-resolution error
    // of up to 1.9e-4 μt0 (measured at z = 5, where the coupling is near its periodic minimum,
    // ~5e-4 μt0, so 36% relative: Fig. 5's "small numerical oscillations" for m = 6): bound
    // 12% + 3e-4 μt0.
    EXPECT_LT(err2, 0.12) << "z " << z;
    EXPECT_LT(std::fabs(f.tr[0][1] - ref.tr[0][1]), 0.12 * ref.tr[0][1] + 3e-4 * mut0) << "z " << z;
  }
}

TEST(DoublyPeriodicFCMMobility, SlitPairMobilityIsSymmetricAndChangesSignInTheFarField) {
  // (1) Reciprocity ν_12 = ν_21ᵀ in a slit, particles at different heights.
  for (double zeta : {1.0, 2.0}) {
    Mob::Parameters p;
    p.support = 6;
    p.zResolution = zeta;
    MobilityRun run(Box::periodicXY(24, 24).slit(0, 8), {{real(0.3), real(0.2), real(2.5)}, {real(3.4), real(1.4), real(5.1)}}, p);
    const RPBBlocks a = fcmPair(run, 0, 1, false), b = fcmPair(run, 1, 0, false);
    const double asym = blockDiff(a.tt, b.tt, true), big = blockMax(a.tt);
    std::printf("[ DP-FCM   ] slit H = 8, L = 24, zResolution %g: max|nu_12 - nu_21^T| / max|nu_12| = %.1e\n", zeta, asym / big);
    // Measured 2.9e-5 (ζ = 1), 3e-7 (ζ = 2); the general bounds of the symmetry tests (L self-adjoint
    // to the z resolution): 1.5e-3 and 1e-6 / 2e-5 (float).
    EXPECT_LT(asym / big, zeta == 1 ? 1.5e-3 : (inDouble ? 1e-6 : 2e-5)) << zeta;
  }
  // (2) Fig. 10 geometry: both at the midplane z = H/2 = 4 R_h, d along x, H = 8 R_h, L = 128 R_h
  // (the paper: L = 512). ν_∥ = ν_xx, ν_⊥ = ν_yy. Far field (Liron & Mochon; lubrication, the
  // depth-averaged flow of a point force is a 2D source dipole): ν = (3H/32πηd²)(2 d̂d̂ − I), so
  // ν_∥ → +3H/(32πηd²), ν_⊥ → −3H/(32πηd²): ν_⊥ < 0 (backflow) beyond a few R_h.
  // Periodicity: the k = 0 (net-force) mode adds the same uniform velocity to both components,
  // u0 = (F/ηL²)(H/4 − E|Z − Z'|/2) (∂²û/∂z² = −f̂/η, no slip at both walls, both blobs at H/2;
  // Z, Z' ~ the blob's z kernel), subtracted here; the k ≠ 0 images add an isotropic O(H/L²)
  // constant (square lattice) and O(H d²/L⁴): both cancel in (ν_∥ − ν_⊥)/2, which is compared with
  // the asymptote times the blob's lubrication weight (1 − 4⟨ζ²⟩/H²)² (force and receiver both
  // average the Poiseuille profile z(H − z) over the kernel).
  const double L = 128, H = 8;
  Mob::Parameters p;
  p.support = 6;
  std::printf("[ DP-FCM   ] slit H = %g, L = %g, m = 6, both at z = H/2: d  6 pi eta R nu_par, nu_perp (k=0 removed)  "
              "(nu_par - nu_perp)/2 / [3H/(32 pi eta d^2) w]\n", H, L);
  double weight = 0, u0 = 0;
  std::vector<double> perp;
  const std::vector<double> ds = {2.5, 3, 4, 5, 6, 8, 16, 24};
  for (double d : ds) {
    MobilityRun run(Box::periodicXY(real(L), real(L)).slit(0, real(H)),
                    {{real(0.37), real(0.21), real(H / 2)}, {real(0.37 + d), real(0.21), real(H / 2)}}, p);
    if (weight == 0) {
      const Mob::Chosen& c = run.mobility.chosen();
      const Spectrum1D sz(c.alpha, c.betaX, 0.0);
      const int nz = 20000;
      const double dz = 2 * sz.alpha / nz;
      double P = 0, e = 0, var = 0;
      for (int i = 0; i < nz; ++i) {
        const double zz = -sz.alpha + (i + 0.5) * dz;
        P += sz.phi(zz) * dz;
        e += 2 * P * (1 - P) * dz;
        var += zz * zz * sz.phi(zz) * dz;
      }
      u0 = (H / 4 - e / 2) / (L * L);
      weight = (1 - 4 * var / (H * H)) * (1 - 4 * var / (H * H));
      std::printf("[ DP-FCM   ]   kernel alpha %.3f: <zeta^2> %.4f, E|Z-Z'| %.4f, weight %.4f, k=0 mode u0 = %.3e (%.1e mu0)\n",
                  c.alpha, var, e, weight, u0, u0 * 6 * kPi);
    }
    const RPBBlocks f = fcmPair(run, 0, 1, false);
    const double par = f.tt[0][0] - u0, per = f.tt[1][1] - u0, asym = 3 * H / (32 * kPi * d * d);
    const double ratio = 0.5 * (par - per) / (asym * weight);
    perp.push_back(per);
    std::printf("[ DP-FCM   ]   %4.1f  %+.5f %+.5f  %.4f\n", d, par * 6 * kPi, per * 6 * kPi, ratio);
    EXPECT_GT(par, 0) << d;
    // Lubrication far field: the next slit mode decays like e^{−4.2 d/H} (2e-4 at d = 2H), the
    // blob's in-plane shape enters at O((R/d)²): 3% at d ≥ 2H.
    if (d >= 2 * H) EXPECT_NEAR(ratio, 1, 0.03) << d;
  }
  // Sign change of ν_⊥: positive at contact distances, negative (backflow) from d ≳ 4 R_h on
  // (the guide's reading of Fig. 10; measured: +0.049 μ0 at d = 3, −0.0062 μ0 at d = 4, the zero
  // between 3 and 4 R_h). The residual periodic constant is ≲ 3H/(16ηL²) = 9e-5 (η = 1 units of
  // perp), below the −1.5e-4 threshold; |ν_⊥| ≥ 3.3e-4 at d ≥ 4.
  EXPECT_GT(perp[0], 0);  // d = 2.5
  EXPECT_GT(perp[1], 0);  // d = 3
  for (std::size_t i = 0; i < ds.size(); ++i)
    if (ds[i] >= 4) EXPECT_LT(perp[i], -1.5e-4) << ds[i];
}

// ---- (g') rotational RFD drift -------------------------------------------------------------------

TEST(DoublyPeriodicFCMMobility, RandomFiniteDifferenceGivesTheRotationalDrift) {
  // addDivergence's angularDrift: (1/δ)[M(q + δW/2) − M(q − δW/2)] [W; 0], Ω rows, has the mean
  // (∇·M)^Ω_i = Σ_j Σ_b ∂_{r_jb} M^{ΩF}_{ia,jb}. The reference: central finite differences
  // (h = 0.05 R_h) of DP-FCM's own deterministic apply() with rotations, unit force on (j, b),
  // at q ± h e_jb. One sphere above a wall: M^{ΩF}_{az} = 0 by the symmetry about the wall normal
  // (a normal force does not turn it), so (∇·M)^Ω = ∂_z M^{ΩF}_{·z} = 0 (checked on the reference);
  // the drift is a pair effect, checked here on two spheres at different heights (no symmetry).
  // Statistics: per component, |mean − reference| < 5 standard errors of the sample mean (fixed
  // seeds: reproducible) + the reference's own error (O(h²) and the grid rebuilt at z ± h: 2% of
  // the largest reference component, plus 1e-5 μt0 for the grid's translation-invariance wiggle).
  const Box box = Box::periodicXY(12, 12).bottomWall(0);
  const Mob::Parameters p = torqueParameters(6);
  const double h = 0.05, mut0 = 1 / (6 * kPi);
  // Ω (all particles) for a unit force on (j, b) at configuration x.
  const auto omegaColumn = [&](std::vector<Real3> x, int j, int b) {
    MobilityRun run(box, x, p);
    std::vector<Real3> F(x.size(), Real3{0, 0, 0}), T(x.size(), Real3{0, 0, 0}), U, W;
    (&F[j].x)[b] = 1;
    run.apply6(F, T, U, W);
    return W;
  };
  const auto reference = [&](const std::vector<Real3>& x) {
    std::vector<Double3> d(x.size(), Double3{0, 0, 0});
    for (std::size_t j = 0; j < x.size(); ++j)
      for (int b = 0; b < 3; ++b) {
        std::vector<Real3> xp = x, xm = x;
        (&xp[j].x)[b] += real(h);
        (&xm[j].x)[b] -= real(h);
        const std::vector<Real3> wp = omegaColumn(xp, int(j), b), wm = omegaColumn(xm, int(j), b);
        for (std::size_t i = 0; i < x.size(); ++i) {
          d[i].x += (double(wp[i].x) - wm[i].x) / (2 * h);
          d[i].y += (double(wp[i].y) - wm[i].y) / (2 * h);
          d[i].z += (double(wp[i].z) - wm[i].z) / (2 * h);
        }
      }
    return d;
  };
  {
    const std::vector<Double3> single = reference({{real(0.3), real(0.2), real(1.5)}});
    std::printf("[ DP-FCM   ] one sphere at z = 1.5: FD (div M)^Omega = (%.2e, %.2e, %.2e) / mu_t0\n", single[0].x / mut0,
                single[0].y / mut0, single[0].z / mut0);
    for (int c = 0; c < 3; ++c) EXPECT_LT(std::fabs((&single[0].x)[c]) / mut0, 2e-4) << "component " << c;
  }
  const std::vector<Real3> x{{real(0.3), real(0.2), real(1.4)}, {real(2.3), real(1.1), real(2.2)}};
  const std::vector<Double3> want = reference(x);
  MobilityRun run(box, x, p);
  // 200 samples (standard error ~1e-2 μt0): the mean is a loose check (see below) and CI time is
  // better spent on the exact check; 1000 samples took ~75 s on 2 cores for a 2x tighter bound.
  const int samples = 200;
  double mean[2][3] = {}, sq[2][3] = {}, meanT[2][3] = {};
  for (int s = 0; s < samples; ++s) {
    DeviceBuffer<Real3> drift(std::vector<Real3>(2, Real3{0, 0, 0})), angular(std::vector<Real3>(2, Real3{0, 0, 0}));
    run.mobility.addDivergence(7, std::uint64_t(s), drift, &angular);
    const std::vector<Real3> d = angular.toHost(), t = drift.toHost();
    for (int i = 0; i < 2; ++i)
      for (int c = 0; c < 3; ++c) {
        const double v = (&d[i].x)[c];
        mean[i][c] += v / samples;
        sq[i][c] += v * v / samples;
        meanT[i][c] += double((&t[i].x)[c]) / samples;
      }
  }
  double scale = 0;
  for (int i = 0; i < 2; ++i)
    for (int c = 0; c < 3; ++c) scale = std::max(scale, std::fabs((&want[i].x)[c]));
  double largestZ = 0;
  for (int i = 0; i < 2; ++i) {
    std::printf("[ DP-FCM   ] pair, sphere %d: RFD <D^Omega> = (%+.3e, %+.3e, %+.3e), FD reference (%+.3e, %+.3e, %+.3e) "
                "[/mu_t0]; translational <D> = (%+.2e, %+.2e, %+.2e)\n",
                i, mean[i][0] / mut0, mean[i][1] / mut0, mean[i][2] / mut0, want[i].x / mut0, want[i].y / mut0,
                want[i].z / mut0, meanT[i][0] / mut0, meanT[i][1] / mut0, meanT[i][2] / mut0);
    for (int c = 0; c < 3; ++c) {
      const double se = std::sqrt((sq[i][c] - mean[i][c] * mean[i][c]) / samples);
      const double ref = (&want[i].x)[c];
      largestZ = std::max(largestZ, std::fabs(ref) / se);
      std::printf("[ DP-FCM   ]   sphere %d component %d: |mean - reference| = %.1e, standard error %.1e\n", i, c,
                  std::fabs(mean[i][c] - ref) / mut0, se / mut0);
      EXPECT_LT(std::fabs(mean[i][c] - ref), 5 * se + 0.02 * scale + 1e-5 * mut0)
          << "sphere " << i << " component " << c << " (se " << se << ")";
    }
  }
  // The pair drift is small (≲ 1e-3 μt0 here: it vanishes in free space, ε_abc ∂_b (r_c/r³) = 0, and
  // is a wall-image effect) against the per-sample spread of the estimator, so the statistical
  // check above bounds it only loosely; the exact check below verifies that the estimator is the
  // Ω rows of the same two displaced solves.
  std::printf("[ DP-FCM   ] largest |reference| = %.1f standard errors of the RFD mean\n", largestZ);
  // Exact: one sample against (1/δ)[Ω(q + δW/2) − Ω(q − δW/2)] of apply() with [W; 0], W the
  // documented Philox stream (RandomPurpose::MobilityDivergence, words 1–3, keyed on the id), the
  // grid kept (the displaced configurations fit the grid built at q, as inside addDivergence).
  for (std::uint64_t step : {3u, 11u}) {
    DeviceBuffer<Real3> drift(std::vector<Real3>(2, Real3{0, 0, 0})), angular(std::vector<Real3>(2, Real3{0, 0, 0}));
    run.mobility.addDivergence(7, step, drift, &angular);
    const std::vector<Real3> D = drift.toHost(), DW = angular.toHost();
    std::vector<Real3> W(2), zero(2, Real3{0, 0, 0});
    for (int i = 0; i < 2; ++i) {
      Philox rng(7, step, std::uint32_t(i), RandomPurpose::MobilityDivergence);
      const Real4 g = rng.normal4();
      W[i] = {g.x, g.y, g.z};
    }
    const real delta = real(Mob::rfdStep() * 1.0), half = real(0.5) * delta;
    std::vector<Real3> U[2], O[2];
    for (int side = 0; side < 2; ++side) {
      std::vector<Real3> xs(2);
      for (int i = 0; i < 2; ++i) xs[i] = x[i] + (side == 0 ? half : -half) * W[i];
      run.particles.setPositions(xs);
      run.mobility.setConfiguration(run.particles, run.state);
      run.apply6(W, zero, U[side], O[side]);
    }
    run.particles.setPositions(x);
    run.mobility.setConfiguration(run.particles, run.state);
    double worst = 0, size = 0;
    for (int i = 0; i < 2; ++i)
      for (int c = 0; c < 3; ++c) {
        const double manual = (double((&O[0][i].x)[c]) - (&O[1][i].x)[c]) / delta;
        const double manualT = (double((&U[0][i].x)[c]) - (&U[1][i].x)[c]) / delta;
        worst = std::max({worst, std::fabs(manual - (&DW[i].x)[c]), std::fabs(manualT - (&D[i].x)[c])});
        size = std::max({size, std::fabs(manual), std::fabs(manualT)});
      }
    std::printf("[ DP-FCM   ] step %llu: one RFD sample vs the two solves by hand: max |diff| = %.1e (sample size %.1e)\n",
                (unsigned long long)step, worst, size);
    // The same arithmetic up to round-off: the displaced positions may differ in the last bit
    // between the host's x ± (δ/2)W and the device's (a fused multiply-add), which the division by
    // δ = 1e-3 amplifies to ~1e-4 relative in float.
    EXPECT_LE(worst, (sizeof(real) == 8 ? 1e-6 : 1e-3) * size + 1e-9);
  }
}

}  // namespace
