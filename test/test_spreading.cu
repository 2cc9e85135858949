// Spreading S and interpolation J (utils/Spreading.h) with the Gaussian and ES kernels
// (utils/Kernels.h), in orthorhombic and Lees–Edwards boxes:
//  * exact adjointness ⟨S u, v⟩_grid = ⟨u, J v⟩ (vector and scalar values, both algorithms);
//  * h³ Σ_g S(1) = 1 to the kernels' truncation / quadrature accuracy;
//  * S of a few particles against a direct double-precision evaluation of the Cartesian kernel
//    at every node and every lattice image (the window rule of Spreading.h stated in Cartesian terms);
//  * the self term J S = ∫Φ², exact shifts under whole-cell translations, and bounded variation
//    under fractional ones;
//  * tuned (CUDA warp-per-particle) against portable (one thread per particle) results;
//  * bad input → InvalidArgument naming the value.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "core/Box.h"
#include "utils/Buffer.h"
#include "utils/Error.h"
#include "utils/Kernels.h"
#include "utils/Spreading.h"

using namespace stokesian;

namespace {

constexpr bool inDouble = std::is_same_v<real, double>;
constexpr double adjointTolerance = inDouble ? 1e-12 : 1e-5;  // relative
constexpr double roundingTolerance = inDouble ? 1e-10 : 5e-5;  // relative to the largest value
constexpr double kPi = 3.14159265358979323846;

struct Geometry {
  std::string name;
  Box box;
  Int3 n;
};

// Spacing 0.5 on every axis of the 10 x 12 x 9 box; strains 0.3 and -0.41 (γLy = 3.6, -4.92).
std::vector<Geometry> geometries() {
  const Box base = Box::periodic(10, 12, 9);
  return {{"orthorhombic", base, {20, 24, 18}},
          {"sheared +0.3", base.sheared(real(0.3)), {20, 24, 18}},
          {"sheared -0.41", base.sheared(real(-0.41)), {20, 24, 18}},
          {"sheared cube, uneven grid", Box::periodic(8).sheared(real(0.45)), {16, 12, 14}}};
}
// Plus a grid smaller than the tiled path's (8 + P − 1)³ box, whose box wraps onto itself.
std::vector<Geometry> geometriesWithSmallGrid() {
  auto g = geometries();
  g.push_back({"orthorhombic, grid smaller than a tile box", Box::periodic(10, 12, 9), {9, 10, 8}});
  return g;
}

// Kernels used throughout: an isotropic Gaussian (σ = 0.625 = 1.25 h, support 8) and the ES kernel
// with different supports and shapes per axis (β/P ≈ 1.7, as DP-Stokes uses).
TensorKernel<GaussianKernel> gaussian(const Grid&) { return isotropic(GaussianKernel(real(0.625), 8)); }
TensorKernel<ESKernel> es(const Grid& grid) {
  return esKernel(grid, Int3{6, 5, 7}, Real3{real(10.3), real(9.4), real(12.6)});
}

std::vector<Real3> randomPositions(const Box& box, int n, unsigned seed, double range = 1) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> s(-range, range);  // fractional: includes unwrapped images
  std::vector<Real3> r(n);
  for (auto& p : r) p = box.fromFractional({real(s(gen)), real(s(gen)), real(s(gen))});
  return r;
}
std::vector<real> randomReals(std::size_t n, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> g(0, 1);
  std::vector<real> v(n);
  for (auto& x : v) x = real(g(gen));
  return v;
}
// Uniform in [-0.5, 1.5): mixed signs, but a positive mean keeps inner products of such data away
// from cancellation, so that a relative tolerance on them measures rounding, not luck.
std::vector<real> shiftedReals(std::size_t n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> g(-0.5, 1.5);
  std::vector<real> v(n);
  for (auto& x : v) x = real(g(gen));
  return v;
}
std::vector<Real3> randomVectors(int n, unsigned seed) {
  const auto v = randomReals(3 * std::size_t(n), seed);
  std::vector<Real3> out(n);
  for (int i = 0; i < n; ++i) out[i] = {v[3 * i], v[3 * i + 1], v[3 * i + 2]};
  return out;
}

double maxAbs(const std::vector<real>& v) {
  double m = 0;
  for (real x : v) m = std::max(m, std::fabs(double(x)));
  return m;
}

// S (vector) of host data, returned to the host.
template <class K>
std::vector<real> spreadOnHost(const Grid& grid, const TensorKernel<K>& kernel, const std::vector<Real3>& r,
                               const std::vector<Real3>& v,
                               SpreadingAlgorithm algorithm = SpreadingAlgorithm::automatic) {
  DeviceBuffer<Real3> dr(r), dv(v);
  DeviceBuffer<real> g(3 * std::size_t(grid.points()));
  g.fillZero();
  SpreadingWorkspace workspace;  // lets automatic and tiled take the tiled path on CUDA
  spread(grid, kernel, dr.data(), dv.data(), int(r.size()), g.data(), {}, algorithm, &workspace);
  return g.toHost();
}
template <class K>
std::vector<Real3> interpolateOnHost(const Grid& grid, const TensorKernel<K>& kernel, const std::vector<real>& g,
                                     const std::vector<Real3>& r,
                                     SpreadingAlgorithm algorithm = SpreadingAlgorithm::automatic) {
  DeviceBuffer<Real3> dr(r), out(r.size());
  DeviceBuffer<real> dg(g);
  interpolate(grid, kernel, dg.data(), dr.data(), int(r.size()), out.data(), {}, algorithm);
  return out.toHost();
}

// ---- Double-precision reference kernels (independent of utils/Kernels.h) ----------------------
double gaussian1(double sigma, double d) { return std::exp(-d * d / (2 * sigma * sigma)) / std::sqrt(2 * kPi * sigma * sigma); }
// ∫_{-π/2}^{π/2} f by Simpson on 20000 intervals (the ES integrals after d = α sin θ).
template <class F>
double integrateHalfCircle(F f) {
  const int n = 20000;
  const double h = kPi / n;
  double s = f(-kPi / 2) + f(kPi / 2);
  for (int i = 1; i < n; ++i) s += (i % 2 ? 4 : 2) * f(-kPi / 2 + i * h);
  return s * h / 3;
}
struct ReferenceES {
  double alpha, beta, norm;
  ReferenceES(int P, double b, double h) : alpha(0.5 * P * h), beta(b) {
    norm = alpha * integrateHalfCircle([&](double t) { return std::exp(beta * (std::cos(t) - 1)) * std::cos(t); });
  }
  double operator()(double d) const {
    const double q = 1 - (d / alpha) * (d / alpha);
    return q > 0 ? std::exp(beta * (std::sqrt(q) - 1)) / norm : 0;
  }
  double integralOfSquare() const {
    return alpha * integrateHalfCircle([&](double t) { return std::pow((*this)(alpha * std::sin(t)), 2) * std::cos(t); });
  }
};
using Reference1D = std::function<double(double)>;
struct Reference3D {
  Reference1D x, y, z;
  int Px, Py, Pz;
};
Reference3D reference(const Grid&, const TensorKernel<GaussianKernel>& k) {
  const double s = k.x.sigma();
  auto f = [s](double d) { return gaussian1(s, d); };
  return {f, f, f, k.x.support(), k.y.support(), k.z.support()};
}
Reference3D reference(const Grid& grid, const TensorKernel<ESKernel>& k) {
  const Real3 h = grid.spacing();
  return {ReferenceES(k.x.support(), k.x.beta(), h.x), ReferenceES(k.y.support(), k.y.beta(), h.y),
          ReferenceES(k.z.support(), k.z.beta(), h.z), k.x.support(), k.y.support(), k.z.support()};
}

// Σ_p v_p Φ(x_g - x_p) at every node, in double: node g and its lattice images x_g + n1 a1 + n2 a2 +
// n3 a3 are tried and a (node image, particle) pair contributes iff every Cartesian component of
// d = x_g - x_p lies in the window (-P_a h_a/2, P_a h_a/2] (the support rule of Spreading.h).
std::vector<double> directSpread(const Grid& grid, const Reference3D& k, const std::vector<Real3>& r,
                                 const std::vector<double>& v) {
  const Int3 n = grid.size();
  const Real3 L = grid.box().lengths(), hr = grid.spacing();
  const double g = grid.box().strain(), h[3] = {hr.x, hr.y, hr.z};
  const double half[3] = {0.5 * k.Px * h[0], 0.5 * k.Py * h[1], 0.5 * k.Pz * h[2]};
  auto inside = [](double d, double w) { return d > -w && d <= w; };
  std::vector<double> out(grid.points(), 0.0);
  for (std::size_t p = 0; p < r.size(); ++p)
    for (int kk = 0; kk < n.z; ++kk)
      for (int j = 0; j < n.y; ++j)
        for (int i = 0; i < n.x; ++i) {
          const double x = i * h[0] + g * j * h[1], y = j * h[1], z = kk * h[2];
          double sum = 0;
          for (int n3 = -2; n3 <= 2; ++n3) {
            const double dz = z + n3 * double(L.z) - r[p].z;
            if (!inside(dz, half[2])) continue;
            for (int n2 = -2; n2 <= 2; ++n2) {
              const double dy = y + n2 * double(L.y) - r[p].y;
              if (!inside(dy, half[1])) continue;
              for (int n1 = -3; n1 <= 3; ++n1) {
                const double dx = x + n1 * double(L.x) + n2 * g * L.y - r[p].x;
                if (inside(dx, half[0])) sum += k.x(dx) * k.y(dy) * k.z(dz);
              }
            }
          }
          out[i + n.x * (j + n.y * kk)] += v[p] * sum;
        }
  return out;
}

const SpreadingAlgorithm allAlgorithms[] = {SpreadingAlgorithm::portable, SpreadingAlgorithm::tuned,
                                            SpreadingAlgorithm::tiled};
const char* algorithmName(SpreadingAlgorithm a) {
  return a == SpreadingAlgorithm::tuned ? "tuned" : a == SpreadingAlgorithm::tiled ? "tiled" : "portable";
}

// ---- (1) adjointness -------------------------------------------------------------------------------
template <class K>
void checkAdjoint(const Geometry& geo, const TensorKernel<K>& kernel, const char* kernelName) {
  const Grid grid(geo.box, geo.n);
  const int N = 150;
  const auto r = randomPositions(geo.box, N, 11);
  const auto uh = shiftedReals(3 * std::size_t(N), 12);
  std::vector<Real3> u(N);
  for (int i = 0; i < N; ++i) u[i] = {uh[3 * i], uh[3 * i + 1], uh[3 * i + 2]};
  const auto v = shiftedReals(3 * std::size_t(grid.points()), 13);
  const auto us = shiftedReals(N, 14);
  const auto vs = shiftedReals(grid.points(), 15);
  const double h3 = grid.cellVolume();
  for (SpreadingAlgorithm algorithm : allAlgorithms) {
    SCOPED_TRACE(geo.name + ", " + kernelName + ", " + algorithmName(algorithm));
    // Vector: ⟨S u, v⟩_grid = h³ Σ_c Σ_g (Su)_cg v_cg  vs  ⟨u, J v⟩ = Σ_i u_i · (Jv)_i.
    const auto Su = spreadOnHost(grid, kernel, r, u, algorithm);
    const auto Jv = interpolateOnHost(grid, kernel, v, r, algorithm);
    double lhs = 0, rhs = 0;
    for (std::size_t g = 0; g < Su.size(); ++g) lhs += h3 * double(Su[g]) * v[g];
    for (int i = 0; i < N; ++i) rhs += double(u[i].x) * Jv[i].x + double(u[i].y) * Jv[i].y + double(u[i].z) * Jv[i].z;
    EXPECT_NEAR(lhs, rhs, adjointTolerance * std::fabs(lhs)) << "vector values";
    EXPECT_GT(std::fabs(lhs), 1e-3);
    // Scalar.
    DeviceBuffer<Real3> dr(r);
    DeviceBuffer<real> dus(us), dvs(vs), grid1(grid.points()), Jvs(N);
    grid1.fillZero();
    SpreadingWorkspace workspace;
    spread(grid, kernel, dr.data(), dus.data(), N, grid1.data(), {}, algorithm, &workspace);
    interpolate(grid, kernel, dvs.data(), dr.data(), N, Jvs.data(), {}, algorithm);
    const auto Sus = grid1.toHost(), Jvsh = Jvs.toHost();
    double lhs1 = 0, rhs1 = 0;
    for (int g = 0; g < grid.points(); ++g) lhs1 += h3 * double(Sus[g]) * vs[g];
    for (int i = 0; i < N; ++i) rhs1 += double(us[i]) * Jvsh[i];
    EXPECT_NEAR(lhs1, rhs1, adjointTolerance * std::fabs(lhs1)) << "scalar values";
  }
}

}  // namespace

TEST(Spreading, InterpolationIsTheAdjointOfSpreading) {
  for (const auto& geo : geometriesWithSmallGrid()) {
    const Grid grid(geo.box, geo.n);
    checkAdjoint(geo, gaussian(grid), "Gaussian");
    checkAdjoint(geo, es(grid), "ES per axis");
  }
}

// ---- (2) a unit value spreads to unit mass -----------------------------------------------------------
// Per axis, h Σ_i φ(h(i - c)) - 1 is bounded by the mass the window leaves out, at most the tails
// beyond (P-1)h/2 (the nearest excluded node is at least P h/2 away), plus the quadrature (aliasing)
// error of the untruncated Gaussian, 2 e^{-2π²σ²/h²} (Poisson summation). For the ES kernel (P = 6,
// β = 1.714 P, DP-Stokes' m = 6 choice) h Σ φ - 1 peaks at 5.8e-5 per axis (measured in double over
// 200 offsets in a cell; it is a function of the offset in units of h only). The 3-D errors are at
// most the sums over the axes; the bounds carry a safety factor 1.5.
namespace {
double gaussianMassBound(double sigma, Real3 h, int P) {
  double b = 0;
  for (double ha : {double(h.x), double(h.y), double(h.z)})
    b += std::erfc((P - 1) * ha / (2 * std::sqrt(2.0) * sigma)) + 2 * std::exp(-2 * kPi * kPi * sigma * sigma / (ha * ha));
  return 1.5 * b;
}
// The same for h Σ φ² relative to ∫φ² (φ² is a Gaussian of width σ/√2): the relative deviation and,
// twice that, its variation with the offset. For σ = 1.25 h the aliasing term 2e^{-π²σ²/h²} = 4e-7
// dominates (measured: 4e-7 and 8e-7).
double gaussianOverlapBound(double sigma, Real3 h, int P) {
  double b = 0;
  for (double ha : {double(h.x), double(h.y), double(h.z)})
    b += std::erfc((P - 1) * ha / (2 * sigma)) + 2 * std::exp(-kPi * kPi * sigma * sigma / (ha * ha));
  return 1.5 * b;
}
double largestSpacing(Real3 h) { return std::max({double(h.x), double(h.y), double(h.z)}); }
}  // namespace

TEST(Spreading, UnitValueSpreadsToUnitMass) {
  for (const auto& geo : geometries()) {
    const Grid grid(geo.box, geo.n);
    const Real3 h = grid.spacing();
    const double sigma = 1.25 * largestSpacing(h);
    const auto gauss = isotropic(GaussianKernel(real(sigma), 12));
    const double gaussTolerance = gaussianMassBound(sigma, h, 12) + (inDouble ? 1e-12 : 2e-6);
    const auto es6 = esKernel(grid, 6, real(1.714 * 6));
    const double esTolerance = 1.5 * 3 * 5.8e-5 + (inDouble ? 1e-12 : 2e-6);
    const auto r = randomPositions(geo.box, 12, 21);
    for (const Real3& p : r) {
      SCOPED_TRACE(geo.name);
      const auto sg = spreadOnHost(grid, gauss, {p}, {Real3{1, 0, 0}});
      const auto se = spreadOnHost(grid, es6, {p}, {Real3{0, 1, 0}});
      double mg = 0, me = 0, other = 0;
      for (int i = 0; i < grid.points(); ++i) {
        mg += sg[i];
        me += se[grid.points() + i];
        other += std::fabs(double(sg[grid.points() + i])) + std::fabs(double(se[i]));
      }
      EXPECT_NEAR(mg * grid.cellVolume(), 1.0, gaussTolerance) << "Gaussian";
      EXPECT_NEAR(me * grid.cellVolume(), 1.0, esTolerance) << "ES";
      EXPECT_EQ(other, 0.0) << "components do not mix";
    }
  }
}

// ---- (3) against a direct evaluation -----------------------------------------------------------------
namespace {
template <class K>
void checkDirect(const Grid& grid, const TensorKernel<K>& kernel, const std::string& what, unsigned seed) {
  const auto r = randomPositions(grid.box(), 4, seed, 0.5);
  const auto w = randomReals(4, seed + 1);
  const Real3 c{1, -2, real(0.5)};  // component c of the grid must be c times the scalar field
  std::vector<Real3> v;
  std::vector<double> wd;
  for (real x : w) {
    v.push_back(x * c);
    wd.push_back(x);
  }
  const auto expected = directSpread(grid, reference(grid, kernel), r, wd);
  double largest = 0;
  for (double x : expected) largest = std::max(largest, std::fabs(x));
  for (SpreadingAlgorithm algorithm : allAlgorithms) {
    const auto got = spreadOnHost(grid, kernel, r, v, algorithm);
    double worst = 0;
    const double comp[3] = {c.x, c.y, c.z};
    for (int a = 0; a < 3; ++a)
      for (int g = 0; g < grid.points(); ++g)
        worst = std::max(worst, std::fabs(got[a * grid.points() + g] - comp[a] * expected[g]) / std::fabs(comp[a]));
    EXPECT_LE(worst, roundingTolerance * largest) << what;
  }
}
}  // namespace

TEST(Spreading, MatchesDirectEvaluationOfTheCartesianKernel) {
  unsigned seed = 31;
  for (const auto& geo : geometries()) {
    const Grid grid(geo.box, geo.n);
    checkDirect(grid, gaussian(grid), geo.name + ", Gaussian P = 8", seed++);
    checkDirect(grid, isotropic(GaussianKernel(real(0.4), 5)), geo.name + ", Gaussian P = 5 (odd)", seed++);
    checkDirect(grid, es(grid), geo.name + ", ES per axis", seed++);
  }
  // Supports as large as the grid (every node exactly once) and a one-node axis.
  const Box sheared = Box::periodic(4, 3, 5).sheared(real(0.4));
  checkDirect(Grid(sheared, {8, 6, 1}), esKernel(Grid(sheared, {8, 6, 1}), Int3{8, 6, 1}, Real3{12, 9, 2}),
              "ES, support = grid size", seed++);
  checkDirect(Grid(sheared, {7, 5, 6}), isotropic(GaussianKernel(real(0.6), 5)), "Gaussian, P = ny", seed++);
}

// ---- (4) self term and translation invariance ------------------------------------------------------
// (J S)_ii = h³ Σ_g Φ(x_g - x_i)² → ∫Φ² = Π_a ∫φ_a² (Gaussian: (2σ√π)^{-3}). Bounds per axis on the
// relative deviation of h Σ φ² from ∫φ² and on its variation with the particle's offset in the cell:
// Gaussian, gaussianOverlapBound above; ES (P = 6, β = 1.714 P) 3.4e-5 and 6.7e-5 (measured in double
// over 200 offsets); three axes and a safety factor 1.5 give the tolerances.
namespace {
template <class K>
void checkSelfTerm(const Grid& grid, const TensorKernel<K>& kernel, double exact, double deviation,
                   double variation, const std::string& what) {
  SCOPED_TRACE(what);
  const Int3 n = grid.size();
  const Real3 h = grid.spacing();
  const real gamma = grid.box().strain();
  const auto r = randomPositions(grid.box(), 16, 41, 0.5);
  // The self value for every position, from a unit force along each axis in turn.
  std::vector<Real3> forces = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  double lo = 1e300, hi = -1e300;
  for (const Real3& p : r) {
    for (int a = 0; a < 3; ++a) {
      const auto Su = spreadOnHost(grid, kernel, {p}, {forces[a]});
      const auto JSu = interpolateOnHost(grid, kernel, Su, {p});
      const double self[3] = {JSu[0].x, JSu[0].y, JSu[0].z};
      EXPECT_NEAR(self[a] / exact, 1.0, deviation) << "axis " << a;
      EXPECT_EQ(self[(a + 1) % 3], 0.0);
      EXPECT_EQ(self[(a + 2) % 3], 0.0);
      lo = std::min(lo, self[a]);
      hi = std::max(hi, self[a]);
    }
  }
  EXPECT_LE((hi - lo) / exact, variation) << "variation under fractional translations";
  // Whole-cell shifts m1 a1/nx + m2 a2/ny + m3 a3/nz move the grid field by (m1, m2, m3) nodes.
  const int m[3] = {3, -2, 5};
  const Real3 shift{m[0] * h.x + m[1] * gamma * h.y, m[1] * h.y, m[2] * h.z};
  const Real3 p = r[0];
  const auto before = spreadOnHost(grid, kernel, {p}, {Real3{1, 2, 3}});
  const auto after = spreadOnHost(grid, kernel, {p + shift}, {Real3{1, 2, 3}});
  double worst = 0;
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < n.z; ++k)
      for (int j = 0; j < n.y; ++j)
        for (int i = 0; i < n.x; ++i) {
          const std::size_t to = c * std::size_t(grid.points()) + grid.linearIndex(i + m[0], j + m[1], k + m[2]);
          const std::size_t from = c * std::size_t(grid.points()) + grid.linearIndex(i, j, k);
          worst = std::max(worst, std::fabs(double(after[to]) - before[from]));
        }
  EXPECT_LE(worst, roundingTolerance * maxAbs(before)) << "whole-cell shift";
}
}  // namespace

TEST(Spreading, SelfTermMatchesTheKernelOverlapAndIsTranslationInvariant) {
  for (const auto& geo : geometries()) {
    const Grid grid(geo.box, geo.n);
    const Real3 h = grid.spacing();
    const double sigma = 1.25 * largestSpacing(h);
    const auto gauss = isotropic(GaussianKernel(real(sigma), 12));
    const double gaussExact = std::pow(2 * sigma * std::sqrt(kPi), -3);
    EXPECT_NEAR(gauss.integralOfSquare() / gaussExact, 1.0, 1e-6);
    const double floatSlack = inDouble ? 1e-11 : 1e-5, bound = gaussianOverlapBound(sigma, h, 12);
    checkSelfTerm(grid, gauss, gaussExact, bound + floatSlack, 2 * bound + floatSlack, geo.name + ", Gaussian");
    const auto es6 = esKernel(grid, 6, real(1.714 * 6));
    const double esExact = ReferenceES(6, real(1.714 * 6), h.x).integralOfSquare() *
                           ReferenceES(6, real(1.714 * 6), h.y).integralOfSquare() *
                           ReferenceES(6, real(1.714 * 6), h.z).integralOfSquare();
    EXPECT_NEAR(es6.integralOfSquare() / esExact, 1.0, 1e-10) << "ESKernel::integralOfSquare";
    checkSelfTerm(grid, es6, esExact, 1.5 * 3 * 3.4e-5 + floatSlack, 1.5 * 3 * 6.7e-5 + floatSlack,
                  geo.name + ", ES");
  }
}

// ---- (5) tuned and tiled against portable ---------------------------------------------------------------
// On CUDA the tuned path is the warp-per-particle kernel and the tiled one sums tiles in shared
// memory (where it applies: the unsheared geometries); on the CPU all run the portable loop, so
// there the test only checks that the dispatch runs. Particles are crowded into a small region so
// that the atomics of many warps (and many particles of one tile) collide on the same nodes.
TEST(Spreading, TunedMatchesPortable) {
  for (const auto& geo : geometriesWithSmallGrid()) {
    const Grid grid(geo.box, geo.n);
    const int N = 2000;
    const auto r = randomPositions(geo.box, N, 51, 0.15);
    const auto v = randomVectors(N, 52);
    const auto field = randomReals(3 * std::size_t(grid.points()), 53);
    auto compare = [&](const auto& kernel, const char* name) {
      SCOPED_TRACE(geo.name + ", " + name);
      const auto a = spreadOnHost(grid, kernel, r, v, SpreadingAlgorithm::portable);
      for (SpreadingAlgorithm algorithm : {SpreadingAlgorithm::tuned, SpreadingAlgorithm::tiled}) {
        const auto b = spreadOnHost(grid, kernel, r, v, algorithm);
        double worst = 0;
        for (std::size_t g = 0; g < a.size(); ++g) worst = std::max(worst, std::fabs(double(a[g]) - b[g]));
        EXPECT_LE(worst, (inDouble ? 1e-12 : 1e-5) * maxAbs(a)) << "spread, " << algorithmName(algorithm);
      }
      const auto ia = interpolateOnHost(grid, kernel, field, r, SpreadingAlgorithm::portable);
      const auto ib = interpolateOnHost(grid, kernel, field, r, SpreadingAlgorithm::tuned);
      double largest = 0, diff = 0;
      for (int i = 0; i < N; ++i) {
        largest = std::max({largest, std::fabs(double(ia[i].x)), std::fabs(double(ia[i].y)), std::fabs(double(ia[i].z))});
        diff = std::max({diff, std::fabs(double(ia[i].x) - ib[i].x), std::fabs(double(ia[i].y) - ib[i].y),
                         std::fabs(double(ia[i].z) - ib[i].z)});
      }
      EXPECT_LE(diff, (inDouble ? 1e-12 : 1e-5) * largest) << "interpolate";
    };
    compare(gaussian(grid), "Gaussian");
    compare(es(grid), "ES per axis");
    compare(isotropic(GaussianKernel(real(0.3), 3)), "Gaussian P = 3");
  }
}

// ---- (6) bad input -------------------------------------------------------------------------------------
namespace {
void expectInvalid(const std::function<void()>& f, const std::vector<std::string>& pieces) {
  try {
    f();
    ADD_FAILURE() << "no InvalidArgument; expected a message with " << pieces.front();
  } catch (const InvalidArgument& e) {
    for (const auto& p : pieces) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(Spreading, RejectsBadInput) {
  const Box box = Box::periodic(8);
  expectInvalid([] { (void)GaussianKernel(real(-1), 4); }, {"sigma", "-1"});
  expectInvalid([] { (void)GaussianKernel(real(0), 4); }, {"sigma", "0"});
  expectInvalid([] { (void)GaussianKernel(real(1), 0); }, {"support", "P = 0"});
  expectInvalid([] { (void)GaussianKernel(real(1), maxKernelSupport + 1); }, {"P = " + std::to_string(maxKernelSupport + 1)});
  expectInvalid([] { GaussianKernel::spectralEwald(real(-0.5), real(0.3), 4); }, {"xi", "-0.5"});
  expectInvalid([] { (void)ESKernel(6, real(0), real(0.5)); }, {"beta", "0"});
  expectInvalid([] { (void)ESKernel(6, real(10), real(-0.5)); }, {"spacing", "-0.5"});
  expectInvalid([] { (void)ESKernel(-2, real(10), real(0.5)); }, {"support", "-2"});
  expectInvalid([&] { (void)Grid(box, {0, 8, 8}); }, {"nx = 0"});
  expectInvalid([&] { (void)Grid(box, {8, 8, -3}); }, {"nz = -3"});
  expectInvalid([] { (void)Grid(Box::periodicXY(8, 8), {8, 8, 8}); }, {"periodic"});
  // Support larger than the grid, on each axis.
  const Grid grid(box, {8, 12, 6});
  DeviceBuffer<Real3> r(std::vector<Real3>{{0, 0, 0}}), v(std::vector<Real3>{{1, 1, 1}});
  DeviceBuffer<real> g(3 * std::size_t(grid.points()));
  g.fillZero();
  expectInvalid([&] { spread(grid, isotropic(GaussianKernel(1, 9)), r.data(), v.data(), 1, g.data()); },
                {"Px = 9", "nx = 8"});
  expectInvalid([&] { interpolate(grid, esKernel(grid, Int3{4, 4, 7}, Real3{8, 8, 8}), g.data(), r.data(), 1, v.data()); },
                {"Pz = 7", "nz = 6"});
  expectInvalid([&] { spread(grid, isotropic(GaussianKernel(1, 4)), r.data(), v.data(), -1, g.data()); },
                {"n = -1"});
  // n = 0 is a no-op.
  spread(grid, isotropic(GaussianKernel(1, 4)), r.data(), v.data(), 0, g.data());
  EXPECT_EQ(maxAbs(g.toHost()), 0.0);
}
