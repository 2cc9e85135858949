#include "Interactor/PSEMobility.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "core/NeighbourList.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Algorithms.h"
#include "utils/Error.h"
#include "utils/FFT.h"
#include "utils/Kernels.h"
#include "utils/Launch.h"
#include "utils/Log.h"
#include "utils/Philox.h"
#include "utils/Spreading.h"

namespace stokesian {

namespace {

// ---- Real-space functions in double (host, table construction) ------------------------------

// App. A, Eqs. (A2)-(A3), as printed (guide §3; r > 0). Loses digits at small r (1/r³ cancellation).
void closedFormFG(double r, double a, double xi, double& F, double& G) {
  const double sp = std::sqrt(pi), r2 = r * r, r3 = r2 * r, x2 = xi * xi, x3 = x2 * xi, x4 = x2 * x2;
  const double f1 = (18 * r2 * x2 + 3) / (64 * sp * a * r2 * x3);
  const double f2 = (2 * x2 * (2 * a - r) * (4 * a * a + 4 * a * r + 9 * r2) - 2 * a - 3 * r) / (128 * sp * a * r3 * x3);
  const double f3 = (-2 * x2 * (2 * a + r) * (4 * a * a - 4 * a * r + 9 * r2) + 2 * a - 3 * r) / (128 * sp * a * r3 * x3);
  const double f4 = (3 - 36 * r2 * r2 * x4) / (128 * a * r3 * x4);
  const double f5 = (4 * x4 * (r - 2 * a) * (r - 2 * a) * (4 * a * a + 4 * a * r + 9 * r2) - 3) / (256 * a * r3 * x4);
  const double f6 = (4 * x4 * (2 * a + r) * (2 * a + r) * (4 * a * a - 4 * a * r + 9 * r2) - 3) / (256 * a * r3 * x4);
  const double g1 = (6 * r2 * x2 - 3) / (32 * sp * a * r2 * x3);
  const double g2 = (-2 * x2 * (r - 2 * a) * (r - 2 * a) * (2 * a + 3 * r) + 2 * a + 3 * r) / (64 * sp * a * r3 * x3);
  const double g3 = (2 * x2 * (2 * a + r) * (2 * a + r) * (2 * a - 3 * r) - 2 * a + 3 * r) / (64 * sp * a * r3 * x3);
  const double g4 = -3 * (4 * r2 * r2 * x4 + 1) / (64 * a * r3 * x4);
  const double g5 = (3 - 4 * x4 * std::pow(2 * a - r, 3) * (2 * a + 3 * r)) / (128 * a * r3 * x4);
  const double g6 = (3 - 4 * x4 * (2 * a - 3 * r) * std::pow(2 * a + r, 3)) / (128 * a * r3 * x4);
  double f0 = 0, g0 = 0;
  if (r <= 2 * a) {  // Case 2 of App. A: only the polynomial terms change
    f0 = -(r - 2 * a) * (r - 2 * a) * (4 * a * a + 4 * a * r + 9 * r2) / (32 * a * r3);
    g0 = std::pow(2 * a - r, 3) * (2 * a + 3 * r) / (16 * a * r3);
  }
  const double e1 = std::exp(-r2 * x2), e2 = std::exp(-(r - 2 * a) * (r - 2 * a) * x2),
               e3 = std::exp(-(r + 2 * a) * (r + 2 * a) * x2);
  const double c4 = std::erfc(r * xi), c5 = std::erfc((r - 2 * a) * xi), c6 = std::erfc((r + 2 * a) * xi);
  F = f0 + f1 * e1 + f2 * e2 + f3 * e3 + f4 * c4 + f5 * c5 + f6 * c6;
  G = g0 + g1 * e1 + g2 * e2 + g3 * e3 + g4 * c4 + g5 * c5 + g6 * c6;
}

// 6πηa × free-space RPY (Eq. (4)) as F (I - r̂r̂ coefficient) and G (r̂r̂ coefficient).
void rpyFG(double r, double a, double& F, double& G) {
  if (r > 2 * a) {
    F = 3 * a / (4 * r) + a * a * a / (2 * r * r * r);
    G = 3 * a / (2 * r) - a * a * a / (r * r * r);
  } else {
    F = 1 - 9 * r / (32 * a);
    G = 1 - 6 * r / (32 * a);
  }
}

// j1(x)/x = (sin x - x cos x)/x³, by its series below x = 1 (no cancellation).
double besselRatio(double x) {
  if (x >= 1) return (std::sin(x) - x * std::cos(x)) / (x * x * x);
  // Σ_n (-1)^n (2n+2) x^{2n} / (2n+3)!
  double sum = 0, power = 1, factorial = 6;  // x^0, 3!
  for (int n = 0; n < 12; ++n) {
    sum += (n % 2 ? -1 : 1) * (2 * n + 2) * power / factorial;
    power *= x * x;
    factorial *= (2 * n + 4) * (2 * n + 5);
  }
  return sum;
}

// The wave part of App. A's split at distance r: Eqs. (12)-(13) with H in place of 1 - H, times
// 6πηa: F_w = (3a/π) ∫ H sinc²(ka) [sinc(kr) - j1(kr)/(kr)] dk, G_w = (6a/π) ∫ H sinc²(ka) j1(kr)/(kr) dk
// (the integrands are smooth and Gaussian-damped: composite Simpson on [0, 14ξ]).
void waveFG(double r, double a, double xi, double& F, double& G) {
  const int n = 8000;
  const double kmax = 14 * xi, h = kmax / n;
  double sf = 0, sg = 0;
  for (int i = 0; i <= n; ++i) {
    const double k = i * h, q = k * k / (4 * xi * xi), H = (1 + q) * std::exp(-q);
    const double ka = k * a, s = ka == 0 ? 1 : std::sin(ka) / ka, kr = k * r;
    const double bg = besselRatio(kr), sincr = kr == 0 ? 1 : std::sin(kr) / kr;
    const double w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
    sf += w * H * s * s * (sincr - bg);
    sg += w * H * s * s * bg;
  }
  F = 3 * a / pi * sf * h / 3;
  G = 6 * a / pi * sg * h / 3;
}

// ---- Device functors ---------------------------------------------------------------------------

// u_i (+)= (1/6πηa) [ (A4) F_i + Σ_{j: r_ij < r_c} (F(r)(I - r̂r̂) + G(r) r̂r̂) F_j ]   (Eqs. (10), (A1)-(A4))
struct RealSpaceKernel {
  Box box;
  NeighbourListView list;
  const Real3* x;
  const Real3* f;
  const real* table;  // F, G interleaved on r = k dr
  real inverseDr;
  int entries;
  real rc2;
  real self;        // (A4)
  real prefactor;   // 1/(6πηa)
  bool add;
  Real3* u;

  SK_HD void operator()(int i) const {
    const Real3 xi = x[i];
    Real3 acc = self * f[i];
    const int count = list.numberOf(i);
    for (int k = 0; k < count; ++k) {
      const int j = list.neighbour(i, k);
      const Real3 r = box.minimumImage(xi - x[j]);
      const real d2 = norm2(r);
      if (d2 >= rc2) continue;
      const real d = sqrt(d2), t = d * inverseDr;
      int l = int(t);
      if (l > entries - 2) l = entries - 2;
      const real w = t - real(l);
      const real F = (1 - w) * table[2 * l] + w * table[2 * l + 2];
      const real G = (1 - w) * table[2 * l + 1] + w * table[2 * l + 3];
      const Real3 fj = f[j];
      acc += F * fj;
      if (d2 > 0) acc += ((G - F) * dot(r, fj) / d2) * r;
    }
    const Real3 v = prefactor * acc;
    u[i] = add ? u[i] + v : v;
  }
};

// One multiplier per mode of the R2C half spectrum of 3 grids (Eq. (9), guide §5.2), with
// B(K) = sinc²(Ka) (1 + K²/4ξ²) e^{-(1-η_SE)K²/4ξ²} / (η K²) and the projector P = I - K̂K̂:
//     Û(K) = P [ forceScale B(K) F̂(K)  +  noiseScale √B(K) ŵ(K) ]
// forceScale = 1/N_g (M·F: neither FFT normalised, J carries h³); 0 leaves the spectrum unread.
// noiseScale = c/(N_g h^{3/2}) (c the caller's amplitude; the header derives 1/(N_g h^{3/2})) for
// the wave-space Brownian sample, ŵ the DFT of a real white-noise field drawn here, per mode: ŵ(K)
// = √(N_g/2) (g₁ + i g₂) per component, g ~ N(0, 1) from Philox RandomPurpose::PSEWaveNoise keyed
// on the mode. Those are exactly the statistics of D w, w ~ N(0, I) on the grid, given the
// Hermitian symmetry ŵ(-K) = conj ŵ(K): modes of the kx = 0 plane come in pairs (0, j, k) ↔
// (0, -j, -k), both stored, so each pair is drawn once (keyed on the smaller index, the other gets
// the conjugate); the self-conjugate modes (K = 0 and the Nyquist planes) are zeroed anyway. The
// C2R input is then an exact Hermitian spectrum on both backends. P is linear and idempotent, so
// one projection serves both terms. K = 0 and the Nyquist planes of even sizes are zeroed (their K
// and -K differ; |K| ≥ k_cut there).
struct WaveMultiply {
  Complex<real>* s;
  int nx, ny, nz, nxh, modes;
  real b1x, b1y, b2y, b3z;  // 2π × reciprocal vectors: K = k1 b1 + k2 b2 + k3 b3
  real a, inverse4xi2, oneMinusEta, inverseViscosity;
  real forceScale, noiseScale;
  std::uint64_t seed, step;

  // ŵ at mode (0 or i, j, k) = m, per the comment above (already times √(N_g/2)/√(N_g/2): unit
  // variance per real and imaginary part; noiseScale carries the rest).
  SK_HD void whiteNoise(int m, int i, int j, int k, Complex<real>& X, Complex<real>& Y, Complex<real>& Z) const {
    int key = m;
    real sign = 1;
    if (i == 0) {
      const int partner = ((nz - k) % nz * ny + (ny - j) % ny) * nxh;
      if (partner < m) key = partner, sign = -1;
    }
    Philox rng(seed, step, std::uint32_t(key), RandomPurpose::PSEWaveNoise);
    const Real4 g = rng.normal4(), h = rng.normal4();
    X = {g.x, sign * g.y};
    Y = {g.z, sign * g.w};
    Z = {h.x, sign * h.y};
  }

  SK_HD void operator()(int m) const {
    const int i = m % nxh, rest = m / nxh, j = rest % ny, k = rest / ny;
    Complex<real>* vx = s + m;
    Complex<real>* vy = s + modes + m;
    Complex<real>* vz = s + 2 * modes + m;
    const bool nyquist = (nx % 2 == 0 && i == nx / 2) || (ny % 2 == 0 && j == ny / 2) || (nz % 2 == 0 && k == nz / 2);
    if (nyquist || (i == 0 && j == 0 && k == 0)) {
      *vx = {0, 0};
      *vy = {0, 0};
      *vz = {0, 0};
      return;
    }
    const int k1 = i, k2 = j <= ny / 2 ? j : j - ny, k3 = k <= nz / 2 ? k : k - nz;
    const real Kx = real(k1) * b1x, Ky = real(k1) * b1y + real(k2) * b2y, Kz = real(k3) * b3z;
    const real K2 = Kx * Kx + Ky * Ky + Kz * Kz;
    const real ka = sqrt(K2) * a, sinc = sin(ka) / ka, q = K2 * inverse4xi2;
    const real B = sinc * sinc * (1 + q) * exp(-oneMinusEta * q) * inverseViscosity / K2;
    Complex<real> X{0, 0}, Y{0, 0}, Z{0, 0};
    if (forceScale != 0) {
      const real c = forceScale * B;
      X = {c * vx->re, c * vx->im}, Y = {c * vy->re, c * vy->im}, Z = {c * vz->re, c * vz->im};
    }
    if (noiseScale != 0) {
      Complex<real> wx, wy, wz;
      whiteNoise(m, i, j, k, wx, wy, wz);
      const real c = noiseScale * sqrt(B);
      X = {X.re + c * wx.re, X.im + c * wx.im};
      Y = {Y.re + c * wy.re, Y.im + c * wy.im};
      Z = {Z.re + c * wz.re, Z.im + c * wz.im};
    }
    const real pr = (Kx * X.re + Ky * Y.re + Kz * Z.re) / K2, pi_ = (Kx * X.im + Ky * Y.im + Kz * Z.im) / K2;
    *vx = {X.re - Kx * pr, X.im - Kx * pi_};
    *vy = {Y.re - Ky * pr, Y.im - Ky * pi_};
    *vz = {Z.re - Kz * pr, Z.im - Kz * pi_};
  }
};

// W of the real-space sample: N(0, I_3) per particle, keyed on the particle id (storage-order
// independent), as in OpenRPYMobility.
struct ParticleNoise {
  std::uint64_t seed, step;
  const int* id;
  Real3* w;
  SK_HD void operator()(int i) const {
    Philox rng(seed, step, std::uint32_t(id[i]), RandomPurpose::MobilityNoise);
    const Real4 g = rng.normal4();
    w[i] = {g.x, g.y, g.z};
  }
};


}  // namespace

// ---- Static helpers ------------------------------------------------------------------------------

double PSEMobility::selfTerm(double a, double xi) {
  return (1 - std::exp(-4 * a * a * xi * xi) + 4 * std::sqrt(pi) * a * xi * std::erfc(2 * a * xi)) /
         (4 * std::sqrt(pi) * xi * a);
}

void PSEMobility::realSpaceFunctions(double r, double a, double xi, double& F, double& G) {
  if (r <= 0) {
    F = G = selfTerm(a, xi);
    return;
  }
  // Closed forms where they keep ~13 digits (guide §3: ≤ 1e-13 relative at r ≥ 0.1a; test_pse checks 1e-9 against the reference's
  // copy for ξa in [0.3, 2]); below, RPY minus the smooth wave part.
  if (r >= 0.1 * a) {
    closedFormFG(r, a, xi, F, G);
    return;
  }
  double Fr, Gr, Fw, Gw;
  rpyFG(r, a, Fr, Gr);
  waveFG(r, a, xi, Fw, Gw);
  F = Fr - Fw;
  G = Gr - Gw;
}

double PSEMobility::realSpaceCutoff(double xi, double a, double target, double density) {
  // Pairs beyond r_c are dropped. For uncorrelated force directions their velocity errors add in
  // quadrature: per unit force the rms error is √(n ∫_{r_c}^∞ 4πr² ⟨|M^(r)(r)·f̂|²⟩ dr) with
  // ⟨|(F(I - r̂r̂) + G r̂r̂)·f̂|²⟩ = (2F² + G²)/3, measured against the self mobility (A4). This
  // replaces Sec. II C's ε_R ~ e^{-ξ²r_c²}, whose polynomial prefactor (ξr)^k (ξa)² lets the
  // error grow ~20x from ξa = 0.5 to 1 at a fixed ε (measured against the Ewald reference).
  const double h = std::min(0.02 / xi, 0.05 * a), end = (std::sqrt(-std::log(1e-20)) + 2) / xi;
  const int points = int(std::ceil(end / h)) + 1;
  std::vector<double> integrand(points);
  for (int k = 0; k < points; ++k) {
    const double r = k * h;
    double F, G;
    realSpaceFunctions(r, a, xi, F, G);
    integrand[k] = 4 * pi * r * r * (2 * F * F + G * G) / 3;
  }
  const double self = selfTerm(a, xi), limit = target * target * self * self / std::max(density, 1e-300);
  double tail = 0;  // ∫_{r_k}^{end}, trapezoidal, accumulated from the far end
  for (int k = points - 2; k >= 0; --k) {
    const double outer = tail;
    tail += 0.5 * h * (integrand[k] + integrand[k + 1]);
    // Linear in r between the nodes, so that r_c depends continuously on ξ (choose() bisects).
    if (tail > limit) return (k + 1) * h - h * (limit - outer) / (tail - outer);
  }
  return 0;
}

int PSEMobility::fftFriendlySize(int n) {
  if (n < 1) n = 1;
  for (int m = n;; ++m) {
    int k = m;
    for (int p : {2, 3, 5, 7})
      while (k % p == 0) k /= p;
    if (k == 1) return m;
  }
}

// ---- Construction and set-up -------------------------------------------------------------------

PSEMobility::PSEMobility(const Parameters& parameters) : parameters_(parameters) {
  require(parameters.tolerance >= 1e-8 && parameters.tolerance <= 0.1,
          "PSEMobility: tolerance must be in [1e-8, 0.1], got ", parameters.tolerance);
  require(std::isfinite(parameters.xi) && parameters.xi >= 0,
          "PSEMobility: splitting parameter xi must be >= 0 (0: automatic), got ", parameters.xi);
  require(std::isfinite(double(parameters.skin)), "PSEMobility: skin must be finite, got ", parameters.skin);
  require(parameters.realProductsPerWaveProduct > 0 && std::isfinite(parameters.realProductsPerWaveProduct),
          "PSEMobility: realProductsPerWaveProduct must be positive and finite, got ", parameters.realProductsPerWaveProduct);
  require(parameters.maxLanczosIterations >= 1, "PSEMobility: maxLanczosIterations must be >= 1, got ",
          parameters.maxLanczosIterations);
  report_.tolerance = parameters.tolerance;
}
PSEMobility::~PSEMobility() = default;
PSEMobility::PSEMobility(PSEMobility&&) noexcept = default;

std::string PSEMobility::parametersAt(double xi, double skin, const Box& box, double a, Chosen& c) const {
  // Each of the three error estimates of Sec. II C is applied at ε/safetyFactor: measured against
  // the Ewald reference (test_pse.cu), the real-space truncation at ξ r_c = √(-ln ε) and the
  // wave-space truncation at k_cut = 2ξ√(-ln ε) each cost ~1.5-2.6 ε relative to |M·F|, and the
  // Gaussian window truncated at erfc(m/√2) = ε ~4 ε relative to the wave-space part.
  const double eps = parameters_.tolerance, target = eps / safetyFactor, s = std::sqrt(-std::log(target));
  c = Chosen{};
  c.radius = a;
  c.xi = xi;
  c.skin = skin;
  // Real-space cutoff from the tail of the real-space functions (realSpaceCutoff).
  const double N = double(particles_ ? particles_->size() : 0);
  const Real3 L = box.lengths();
  const double volume = double(L.x) * L.y * L.z;
  c.rCut = realSpaceCutoff(xi, a, target, N / volume);
  // Wave space (Sec. II C): k_cut = 2ξ√(-ln ε'); Gaussian truncation m from erfc(m/√2) = ε'.
  c.kCut = 2 * xi * s;
  double lo = 0.1, hi = 12;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (std::erfc(mid / std::sqrt(2.0)) > target ? lo : hi) = mid;
  }
  c.m = hi;
  // Support: the aliasing error e^{-π²P²/2m²} (Sec. II C) has a larger measured prefactor (~12: six
  // nearest images, spread and interpolation) than the window truncation, so it is held below ε'/4.
  const int P = int(std::ceil(c.m * std::sqrt(2 * std::log(4 / target)) / pi - 1e-9));
  if (P > maxKernelSupport)
    return detail::concat("PSEMobility: tolerance ", eps, " needs a kernel support ", P, " > ", maxKernelSupport);
  // Lattice vector lengths; a2 at the largest Lees–Edwards strain |γ| = Lx/(2Ly).
  const double extent[3] = {L.x, box.isSheared() ? std::sqrt(double(L.y) * L.y + 0.25 * double(L.x) * L.x) : double(L.y),
                            L.z};
  const double length[3] = {L.x, L.y, L.z};
  int n[3], support[3];
  // η_SE = (P h_max ξ/m)² must stay below 1 (e^{-(1-η_SE)K²/4ξ²} is the deconvolved remainder);
  // where the integer P pushes it above 0.9 the grid is refined (h smaller) until it is not.
  for (double refine = 1;; refine *= 1.05) {
    for (int d = 0; d < 3; ++d) {
      const double want = std::ceil(refine * c.kCut * extent[d] / pi);
      if (want > 1 << 16) return detail::concat("PSEMobility: grid of ", want, " points per axis for xi = ", xi);
      n[d] = fftFriendlySize(std::max(4, int(want)));
    }
    for (int pass = 0; pass < 10; ++pass) {
      double hmax = 0;
      for (int d = 0; d < 3; ++d) hmax = std::max(hmax, length[d] / n[d]);
      c.sigma = P * hmax / (2 * c.m);
      bool grown = false;
      for (int d = 0; d < 3; ++d) {
        support[d] = int(std::ceil(2 * c.m * c.sigma / (length[d] / n[d]) - 1e-9));
        if (support[d] > n[d]) {  // tiny grids: the support must fit (utils/Spreading.h)
          n[d] = fftFriendlySize(support[d]);
          grown = true;
        }
      }
      if (!grown) break;
    }
    c.etaSE = 4 * c.xi * c.xi * c.sigma * c.sigma;
    if (c.etaSE <= 0.9) break;
    if (refine >= 4)
      return detail::concat("PSEMobility: could not find a grid with eta_SE <= 0.9 (got ", c.etaSE, ") for xi = ", xi);
  }
  for (int d = 0; d < 3; ++d)
    if (support[d] > maxKernelSupport)
      return detail::concat("PSEMobility: kernel support ", support[d], " exceeds ", maxKernelSupport);
  c.grid = {n[0], n[1], n[2]};
  c.support = {support[0], support[1], support[2]};
  // Cost model (Sec. II C, Eq. (22) with the measured rules above instead of its power laws).
  const double G = double(n[0]) * n[1] * n[2], P3 = double(support[0]) * support[1] * support[2];
  c.costReal = realCost * N * (4 * pi / 3) * c.rCut * c.rCut * c.rCut * (N / volume);
  c.costWave = gridCost * G * std::log2(G) + spreadCost * N * P3;
  return {};
}

void PSEMobility::choose(ParticleData& particles, const Box& box, real radius) {
  const double a = radius, eps = parameters_.tolerance, target = eps / safetyFactor;
  const Real3 faces = box.faceSpacings(), L = box.lengths();
  const double density = double(particles.size()) / (double(L.x) * L.y * L.z);
  const double halfWidth = 0.5 * std::min(double(faces.x), std::min(double(faces.y), double(faces.z)));
  particles_ = &particles;  // parametersAt reads N from it
  Chosen c;
  if (parameters_.xi > 0) {
    const double xi = parameters_.xi, rc = realSpaceCutoff(xi, a, target, density);
    const double skin = parameters_.skin >= 0 ? double(parameters_.skin) : std::max(0.0, std::min(0.4 * a, halfWidth - rc));
    box.requireCutoffFits(real(rc + skin),
                          detail::concat("PSEMobility (real-space cutoff r_c = ", rc, " for tolerance ", eps,
                                         " and xi = ", xi, ", plus skin ", skin,
                                         "; raise xi or enlarge the box)"));
    const std::string why = parametersAt(xi, skin, box, a, c);
    require(why.empty(), why);
  } else {
    // Automatic ξ: the minimum of the cost model over ξa on a log grid in [0.1, 2] (and the
    // smallest ξ whose r_c fits, where the optimum usually sits in small boxes), among those with
    // r_c + skin within half the box and a valid grid.
    const double skin = parameters_.skin >= 0 ? double(parameters_.skin) : std::min(0.4 * a, 0.1 * halfWidth);
    require(halfWidth > skin, "PSEMobility: skin ", skin, " leaves no room for a cutoff in half the box ", halfWidth);
    // The smallest ξ with r_c + skin = 0.999 (half width) - 0.001 skin, by bisection in ln ξ (r_c
    // falls with ξ); below 0.05/a it would not be a candidate anyway.
    const double fitting = 0.999 * (halfWidth - skin);
    double xiLow = 0.05 / a, xiFit = 50 / a;
    if (realSpaceCutoff(xiLow, a, target, density) <= fitting) xiFit = xiLow;
    for (int it = 0; it < 40 && xiFit > xiLow; ++it) {
      const double mid = std::sqrt(xiLow * xiFit);
      (realSpaceCutoff(mid, a, target, density) <= fitting ? xiFit : xiLow) = mid;
    }
    std::vector<double> candidates;
    const int points = 41;
    for (int k = 0; k < points; ++k) candidates.push_back(0.1 / a * std::pow(20.0, double(k) / (points - 1)));
    candidates.push_back(xiFit);
    bool found = false;
    std::string lastWhy;
    for (double xi : candidates) {
      const bool inRange = xi >= 0.1 / a * (1 - 1e-12) && xi <= 2 / a * (1 + 1e-12);
      if (xi < xiFit || !(inRange || (xi == xiFit && xiFit > 2 / a))) continue;
      Chosen trial;
      const std::string why = parametersAt(xi, skin, box, a, trial);
      if (!why.empty()) {
        lastWhy = why;
        continue;
      }
      const double weight = parameters_.realProductsPerWaveProduct;
      if (!found || weight * trial.costReal + trial.costWave < weight * c.costReal + c.costWave) c = trial;
      found = true;
    }
    require(found, "PSEMobility: no splitting parameter xi fits the box: ",
            lastWhy.empty() ? detail::concat("xi = ", xiFit, " (r_c fitting half the box ", halfWidth, ")") : lastWhy);
    log(LogLevel::Info, "PSEMobility: automatic xi a = ", c.xi * a, " minimises the cost model: real ", c.costReal,
        " (", realCost, " x N x (4 pi/3) r_c^3 n), wave ", c.costWave, " (", gridCost, " x G log2 G + ", spreadCost,
        " x N P^3), workload ", parameters_.realProductsPerWaveProduct, " x real + wave over xi a in [", std::max(0.1, xiFit * a),
        ", ", std::max(2.0, xiFit * a), "]");
  }
  const int n[3] = {c.grid.x, c.grid.y, c.grid.z};
  const int support[3] = {c.support.x, c.support.y, c.support.z};

  // Real-space table F, G on r = k dr, k = 0 .. entries-1 (dr ≤ a/1000, covering r_c).
  double dr = a / 1000;
  int entries = int(std::ceil(c.rCut / dr)) + 2;
  if (entries > (1 << 18)) {
    entries = 1 << 18;
    dr = c.rCut / (entries - 2);
  }
  std::vector<real> table(2 * std::size_t(entries));
  for (int k = 0; k < entries; ++k) {
    double F, G;
    realSpaceFunctions(k * dr, a, c.xi, F, G);
    table[2 * k] = real(F);
    table[2 * k + 1] = real(G);
  }
  table_.copyFromHost(table);
  tableSpacing_ = dr;
  c.tableSize = entries;

  // Buffers, plans, neighbour list.
  const Stream& stream = particles.system().stream();
  const int points = n[0] * n[1] * n[2];
  grid_.resize(3 * std::size_t(points));
  spectrum_.resize(3 * std::size_t(n[0] / 2 + 1) * n[1] * n[2]);
  forwardPlan_ = std::make_unique<FFTPlan<real>>(FFTDescription{FFTKind::R2C, {n[0], n[1], n[2]}, 3}, stream);
  inversePlan_ = std::make_unique<FFTPlan<real>>(FFTDescription{FFTKind::C2R, {n[0], n[1], n[2]}, 3}, stream);
  NeighbourList::Parameters lp;
  lp.skin = real(c.skin);
  list_ = std::make_unique<NeighbourList>(particles, PairCutoff{0, real(c.rCut)}, lp);
  chosen_ = c;
  log(LogLevel::Info, "PSEMobility: tolerance ", eps, ", a = ", a, ", xi = ", c.xi, " (xi a = ", c.xi * a,
      "), r_c = ", c.rCut, ", skin = ", c.skin, ", k_cut = ", c.kCut, ", grid ", n[0], " x ", n[1], " x ", n[2],
      ", support ", support[0], " x ", support[1], " x ", support[2], ", m = ", c.m, ", sigma = ", c.sigma,
      ", eta_SE = ", c.etaSE, ", table ", entries, " entries, cost model real ", c.costReal, " wave ", c.costWave);
}

void PSEMobility::setConfiguration(ParticleData& particles, const SimulationState& state) {
  const Box& box = state.box;
  require(box.isPeriodic(0) && box.isPeriodic(1) && box.isPeriodic(2),
          "PSEMobility: PSE needs a box periodic along x, y and z, got ", box.describe());
  require(state.viscosity > 0, "PSEMobility: viscosity must be positive, got ", state.viscosity);
  const int n = particles.size();
  require(n > 0, "PSEMobility: no particles");
  const real amin = particles.minRadius(), amax = particles.maxRadius();
  require(amax - amin <= real(1e-6) * amax,
          "PSEMobility: PSE needs equal radii (monodisperse spheres); got radii from ", amin, " to ", amax,
          " (polydisperse PSE is not supported)");
  const Key key{box.lengths(), box.isSheared(), amax, state.viscosity};
  const bool same = configured_ && particles_ == &particles && key.lengths.x == key_.lengths.x &&
                    key.lengths.y == key_.lengths.y && key.lengths.z == key_.lengths.z &&
                    key.sheared == key_.sheared && key.radius == key_.radius;
  if (!same) choose(particles, box, amax);
  key_ = key;
  particles_ = &particles;
  box_ = box;
  viscosity_ = state.viscosity;
  configured_ = true;
  list_->update(box);
}

// ---- Products ------------------------------------------------------------------------------------

void PSEMobility::applyRealSpace(const DeviceBuffer<Real3>& forces, DeviceBuffer<Real3>& velocities) {
  require(configured_, "PSEMobility::applyRealSpace before setConfiguration");
  checkForces(forces, velocities);
  velocities.resize(particles_->size());
  realSpace(forces.data(), velocities.data(), false);
}

void PSEMobility::realSpace(const Real3* forces, Real3* velocities, bool add) {
  ParticleData& p = *particles_;
  const double a = chosen_.radius;
  const RealSpaceKernel kernel{box_,
                               list_->view(),
                               p.positions().data(),
                               forces,
                               table_.data(),
                               real(1 / tableSpacing_),
                               chosen_.tableSize,
                               real(chosen_.rCut * chosen_.rCut),
                               real(selfTerm(a, chosen_.xi)),
                               real(1 / (6 * pi * double(viscosity_) * a)),
                               add,
                               velocities};
  parallelFor(p.size(), kernel, p.system().stream());
}

TensorKernel<GaussianKernel> PSEMobility::spreadingKernel() const {
  const real sigma = real(chosen_.sigma);
  return {GaussianKernel(sigma, chosen_.support.x), GaussianKernel(sigma, chosen_.support.y),
          GaussianKernel(sigma, chosen_.support.z)};
}

void PSEMobility::applyWaveSpace(const DeviceBuffer<Real3>& forces, DeviceBuffer<Real3>& velocities) {
  require(configured_, "PSEMobility::applyWaveSpace before setConfiguration");
  checkForces(forces, velocities);
  waveSpace(forces.data(), 0, 0, 0, velocities);
}

void PSEMobility::waveSpace(const Real3* forces, real noiseAmplitude, std::uint64_t seed, std::uint64_t step,
                            DeviceBuffer<Real3>& velocities) {
  ParticleData& p = *particles_;
  velocities.resize(p.size());
  const Stream& stream = p.system().stream();
  const Grid grid(box_, chosen_.grid);
  const TensorKernel<GaussianKernel> kernel = spreadingKernel();
  if (forces) {
    grid_.fillZero(stream);
    if (!spreading_) spreading_ = std::make_unique<SpreadingWorkspace>();
    spread(grid, kernel, p.positions().data(), forces, p.size(), grid_.data(), stream, SpreadingAlgorithm::automatic,
           spreading_.get());
    forwardPlan_->forward(grid_.data(), spectrum_.data());
  }
  const Int3 n = chosen_.grid;
  const Real3 L = box_.lengths();
  const double twoPi = 2 * pi, xi = chosen_.xi;
  const int nxh = n.x / 2 + 1, modes = nxh * n.y * n.z;
  const double points = double(n.x) * n.y * n.z;
  const double cell = double(L.x) * L.y * L.z / points;  // h³
  // ŵ of WaveMultiply has unit variance per real and imaginary part, D w has N_g/2: √(N_g/2).
  const double noiseScale = double(noiseAmplitude) * std::sqrt(points / 2) / (points * std::sqrt(cell));
  const WaveMultiply multiply{spectrum_.data(),
                              n.x,
                              n.y,
                              n.z,
                              nxh,
                              modes,
                              real(twoPi / L.x),
                              real(-twoPi * box_.strain() / L.x),
                              real(twoPi / L.y),
                              real(twoPi / L.z),
                              real(chosen_.radius),
                              real(1 / (4 * xi * xi)),
                              real(1 - chosen_.etaSE),
                              real(1 / double(viscosity_)),
                              forces ? real(1 / points) : real(0),
                              real(noiseScale),
                              seed,
                              step};
  parallelFor(modes, multiply, stream);
  inversePlan_->inverse(spectrum_.data(), grid_.data());
  interpolate(grid, kernel, grid_.data(), p.positions().data(), p.size(), velocities.data(), stream);
}

void PSEMobility::checkForces(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>& velocities) const {
  require(int(forces.size()) == particles_->size(), "PSEMobility: ", forces.size(), " forces for ",
          particles_->size(), " particles");
  require(&forces != &velocities, "PSEMobility: velocities must not be the forces array");
}

void PSEMobility::apply(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>*, DeviceBuffer<Real3>& velocities,
                        DeviceBuffer<Real3>*) {
  require(configured_, "PSEMobility::apply before setConfiguration");
  checkForces(forces, velocities);
  waveSpace(forces.data(), 0, 0, 0, velocities);
  realSpace(forces.data(), velocities.data(), true);
}

void PSEMobility::applyWithNoise(const DeviceBuffer<Real3>& forces, const DeviceBuffer<Real3>*, real noiseAmplitude,
                                 std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& velocities,
                                 DeviceBuffer<Real3>*) {
  require(configured_, "PSEMobility::applyWithNoise before setConfiguration");
  checkForces(forces, velocities);
  require(&velocities != &scratch_ && &velocities != &noise_, "PSEMobility: bad output buffer");
  // M^(w) F + c √M^(w) w in one grid pass, then M^(r) F and c √M^(r) W.
  waveSpace(forces.data(), noiseAmplitude, seed, step, velocities);
  realSpace(forces.data(), velocities.data(), true);
  if (noiseAmplitude == 0) return;
  sampleRealSpace(seed, step, scratch_);
  algorithms::addScaled(velocities.data(), scratch_.data(), noiseAmplitude, particles_->size(),
                        particles_->system().stream());
}

void PSEMobility::sampleWaveSpace(std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& velocities) {
  require(configured_, "PSEMobility::sampleWaveSpace before setConfiguration");
  waveSpace(nullptr, 1, seed, step, velocities);
}

void PSEMobility::sampleRealSpace(std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& velocities) {
  require(configured_, "PSEMobility::sampleRealSpace before setConfiguration");
  ParticleData& p = *particles_;
  const int n = p.size();
  const Stream& stream = p.system().stream();
  if (!lanczos_ || lanczos_->size() != 3 * n) {
    LanczosSqrt::Parameters lp;
    lp.tolerance = std::max(real(parameters_.tolerance), 20 * std::numeric_limits<real>::epsilon());
    lp.maxIterations = parameters_.maxLanczosIterations;
    lanczos_ = std::make_unique<LanczosSqrt>(3 * n, lp, stream);
  }
  noise_.resize(n);
  velocities.resize(n);
  parallelFor(n, ParticleNoise{seed, step, p.ids().data(), noise_.data()}, stream);
  // Real3 is three contiguous reals: the 3N-vectors of the Krylov solver alias the particle arrays.
  const auto matvec = [this](const real* in, real* out) {
    realSpace(reinterpret_cast<const Real3*>(in), reinterpret_cast<Real3*>(out), false);
  };
  const LanczosSqrt::Result r = lanczos_->compute(matvec, reinterpret_cast<const real*>(noise_.data()),
                                                  reinterpret_cast<real*>(velocities.data()));
  report_.lanczosIterations = r.iterations;
  report_.lanczosRelativeChange = r.relativeChange;
}

void PSEMobility::sampleSqrtMobility(std::uint64_t seed, std::uint64_t step, DeviceBuffer<Real3>& velocities,
                                     DeviceBuffer<Real3>*) {
  require(configured_, "PSEMobility::sampleSqrtMobility before setConfiguration");
  require(&velocities != &scratch_ && &velocities != &noise_, "PSEMobility: bad output buffer");
  sampleWaveSpace(seed, step, scratch_);
  sampleRealSpace(seed, step, velocities);
  ParticleData& p = *particles_;
  algorithms::addScaled(velocities.data(), scratch_.data(), real(1), p.size(), p.system().stream());
}

}  // namespace stokesian
