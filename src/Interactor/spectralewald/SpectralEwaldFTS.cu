#include "Interactor/spectralewald/SpectralEwaldFTS.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "Interactor/EwaldRealSpaceFTS.h"
#include "Interactor/GrandMobilityFTS.h"
#include "core/NeighbourList.h"
#include "core/ParticleData.h"
#include "core/System.h"
#include "utils/Algorithms.h"
#include "utils/Atomic.h"
#include "utils/Backend.h"
#include "utils/Error.h"
#include "utils/Launch.h"
#include "utils/Log.h"
#include "utils/Spreading.h"
#include "utils/Stream.h"
#include "utils/SymmetricTraceless.h"

#if STOKESIAN_BACKEND_CUDA
#include "utils/CudaCheck.h"
#endif

namespace stokesian {

namespace {

// A stored FTS block of the real-space matrix (see the header): dense on the image path (the
// 11 x 11 entries, a sum over images), in scalar forms on the neighbour-list path (one image: the
// 15 scalars of PairScalarsFTS, times 1/8πη, and d, the block pairBlocksFromScalars(s, d)).
constexpr int denseBlockEntries = 121;
constexpr int formBlockEntries = 18;
constexpr int storedBlockEntries(bool imageSum) { return imageSum ? denseBlockEntries : formBlockEntries; }
constexpr int pressureBlockEntries = 17;  // up(3), ep(5), pf(3), ps(5), pp (see the header)

// The real-space matrix's arrays: allocated to their need at first, and when a later
// configuration needs more, to that need plus 1/16, so that the next ones (a few blocks more or
// fewer, as in SEASD's per-step reassembly) reuse them. The first choice of the parameters then
// budgets the exact need: at 10⁶ spheres, φ = 0.45, the slack alone would be 3 GB.
template <class T>
void reserveEntries(DeviceBuffer<T>& buffer, std::size_t need) {
  if (buffer.size() < need) buffer.resize(buffer.size() == 0 ? need : need + need / 16 + 16);
}

// Bytes of the real-space matrix (see the header) with `entries` blocks in its symmetric pattern,
// `stored` of them stored: per pattern block its column, row and stored-block index (and, with the
// pressure option, its 17 pressure entries); per stored block `storedEntries` (121 dense, 18 in
// scalar forms).
double realSpaceMatrixBytes(double entries, double stored, bool pressure, int storedEntries) {
  return entries * (3 * sizeof(int) + (pressure ? pressureBlockEntries * sizeof(real) : 0)) +
         stored * storedEntries * sizeof(real);
}

// ---- The Gaussian of Eq. (41) on the fractional grid, and its Cartesian derivatives ------------

// What spread and gather share: the box (fractional coordinates), M, P, α and the reciprocal
// vectors b̃_d = b_d/2π of the lattice a1 = (Lx,0,0), a2 = (γLy,Ly,0), a3 = (0,0,Lz):
// b̃1 = (1/Lx, -γ/Lx, 0), b̃2 = (0, 1/Ly, 0), b̃3 = (0, 0, 1/Lz).
struct GaussianGrid {
  Box box;
  int M, P;
  real alpha, norm;  // α, (α/π)^{3/2}
  real ix, iy, iz, gx;  // 1/Lx, 1/Ly, 1/Lz, -γ/Lx
  real tau;             // tr 𝒢 = |b̃1|² + |b̃2|² + |b̃3|²

  // The P-node window of one particle: per axis the nodes' wrapped index offsets (x: i, y: M j,
  // z: M² k; the node of (ii, jj, kk) is their sum) and the 1D factors e^{-α Δt²}, Δt.
  struct Window {
    int offset[3][SpectralEwaldFTS::maxSupport];
    real e[3][SpectralEwaldFTS::maxSupport];
    real dt[3][SpectralEwaldFTS::maxSupport];
  };
  SK_HD void window(Real3 x, Window& w) const {
    Real3 t = box.toFractional(x);
    const real u[3] = {(t.x - floor(t.x)) * M, (t.y - floor(t.y)) * M, (t.z - floor(t.z)) * M};
    const int stride[3] = {1, M, M * M};
    for (int d = 0; d < 3; ++d) {
      const int first = int(floor(u[d] - real(0.5) * real(P))) + 1;
      for (int p = 0; p < P; ++p) {
        const real dt = (real(first + p) - u[d]) / real(M);
        w.dt[d][p] = dt;
        w.e[d][p] = exp(-alpha * dt * dt);
        const int m = (first + p) % M;
        w.offset[d][p] = stride[d] * (m < 0 ? m + M : m);
      }
    }
  }
  SK_HD static int node(const Window& w, int ii, int jj, int kk) {
    return w.offset[0][ii] + w.offset[1][jj] + w.offset[2][kk];
  }
  // w = A^{-T} Δt (a Cartesian vector) and 𝒢 w = Σ_d b̃_d (b̃_d · w).
  SK_HD Real3 metricVector(real dx, real dy, real dz) const { return {dx * ix, dx * gx + dy * iy, dz * iz}; }
  SK_HD Real3 metricTimes(Real3 w) const {
    const real c1 = ix * w.x + gx * w.y, c2 = iy * w.y, c3 = iz * w.z;
    return {c1 * ix, c1 * gx + c2 * iy, c3 * iz};
  }
};

// h, ∇h, ∇²h and ∇∇²h at one node (header formulas).
struct GaussianDerivatives {
  real h, lap;
  Real3 grad, gradLap;
};
SK_INLINE GaussianDerivatives derivatives(const GaussianGrid& g, real h, Real3 w, bool third) {
  GaussianDerivatives d;
  const real a = g.alpha, w2 = dot(w, w), lapFactor = 4 * a * a * w2 - 2 * a * g.tau;
  d.h = h;
  d.grad = (-2 * a * h) * w;
  d.lap = lapFactor * h;
  if (third) {
    const Real3 Gw = g.metricTimes(w);
    d.gradLap = (8 * a * a * h) * Gw + (-2 * a * lapFactor * h) * w;
  } else {
    d.gradLap = {0, 0, 0};
  }
  return d;
}

// Step 1: H(t) = Σ_j [(1 + a_j²∇²/6) F_j + ½ ∇ × T_j - (1 + a_j²∇²/10) S_j·∇] h(t - t_j).
// load() takes particle p's window and moments, node() adds its contribution at one support node
// (ii, jj, kk) < P; operator() is the portable path (one thread per particle, its whole support),
// warpShare (CUDA, runOneWarpEach) the tuned one (one warp per particle, the support split over its
// lanes).
struct SpreadFTS {
  GaussianGrid g;
  const Real3* x;
  const real* radius;
  const Real3* F;
  const Real3* T;
  const real* S;  // 5 per particle
  real* grid;     // 3 M³ (4 M³ with sp)
  const real* sp = nullptr;  // pressure moments (pressure option): Σ_j s_j h(t - t_j) into grid 4

  struct Source {
    GaussianGrid::Window w;
    real a2, sj;
    Real3 f, t;
    real sm[3][3];
  };
  SK_HD void load(int p, Source& s) const {
    g.window(x[p], s.w);
    s.a2 = radius[p] * radius[p];
    s.f = F[p], s.t = T[p];
    s.sj = sp ? sp[p] : real(0);
    real s5[5];
    for (int k = 0; k < 5; ++k) s5[k] = S[5 * p + k];
    symmetricTracelessToMatrix(s5, s.sm);
  }
  SK_HD void node(const Source& s, int ii, int jj, int kk) const {
    const GaussianGrid::Window& w = s.w;
    const std::ptrdiff_t points = std::ptrdiff_t(g.M) * g.M * g.M;  // 3 M³ passes 2^31 from M ≈ 900
    const real h = g.norm * w.e[0][ii] * w.e[1][jj] * w.e[2][kk];
    const Real3 mv = g.metricVector(w.dt[0][ii], w.dt[1][jj], w.dt[2][kk]);
    const GaussianDerivatives d = derivatives(g, h, mv, true);
    const Real3 q = d.grad + (s.a2 / 10) * d.gradLap;  // (1 + a²∇²/10)∇h
    const Real3 sq = {s.sm[0][0] * q.x + s.sm[0][1] * q.y + s.sm[0][2] * q.z,
                      s.sm[1][0] * q.x + s.sm[1][1] * q.y + s.sm[1][2] * q.z,
                      s.sm[2][0] * q.x + s.sm[2][1] * q.y + s.sm[2][2] * q.z};
    const Real3 v = (d.h + (s.a2 / 6) * d.lap) * s.f + real(0.5) * cross(d.grad, s.t) - sq;
    const int n = GaussianGrid::node(w, ii, jj, kk);
    atomicAddTo(grid + n, v.x);
    atomicAddTo(grid + points + n, v.y);
    atomicAddTo(grid + 2 * points + n, v.z);
    if (sp) atomicAddTo(grid + 3 * points + n, d.h * s.sj);
  }
  SK_HD void operator()(int p) const {
    Source s;
    load(p, s);
    for (int kk = 0; kk < g.P; ++kk)
      for (int jj = 0; jj < g.P; ++jj)
        for (int ii = 0; ii < g.P; ++ii) node(s, ii, jj, kk);
  }
};

// Step 4 (see the header): hybrid (laplacian != nullptr: G″ = ∇²G on its 3 grids) or the
// real-space approach (∇²h, ∇∇²h). Weight 1/M³ (trapezoidal rule). load(), node() (adds one
// support node to the Sums) and store() as SpreadFTS's parts, for the two paths.
struct GatherFTS {
  GaussianGrid g;
  const Real3* x;
  const real* radius;
  const real* grid;       // G, 3 M³
  const real* laplacian;  // G″, 3 M³, or null
  bool add;
  Real3* U;
  Real3* W;
  real* E;
  const real* pressureGrid = nullptr;  // the pressure row's field (pressure option), or null
  real* P = nullptr;                   // its gather Σ_g p h / M³ (no receiver Faxén term, Eq. (28))

  struct Receiver {
    GaussianGrid::Window w;
    real a2;
  };
  static constexpr int sumCount = 16;  // u (3), ω (3), the 3x3 strain moment, the pressure
  struct Sums {
    real v[sumCount];  // [u, om, em (row-major), pr]
  };
  SK_HD void load(int p, Receiver& r) const {
    g.window(x[p], r.w);
    r.a2 = radius[p] * radius[p];
  }
  SK_HD void node(const Receiver& r, int ii, int jj, int kk, Sums& sums) const {
    const GaussianGrid::Window& w = r.w;
    const std::ptrdiff_t points = std::ptrdiff_t(g.M) * g.M * g.M;
    const bool hybrid = laplacian != nullptr;
    real* v = sums.v;
    const real h = g.norm * w.e[0][ii] * w.e[1][jj] * w.e[2][kk];
    const Real3 mv = g.metricVector(w.dt[0][ii], w.dt[1][jj], w.dt[2][kk]);
    const GaussianDerivatives d = derivatives(g, h, mv, !hybrid);
    const int n = GaussianGrid::node(w, ii, jj, kk);
    const Real3 G = {grid[n], grid[points + n], grid[2 * points + n]};
    const Real3 om = cross(G, d.grad);
    v[3] += om.x, v[4] += om.y, v[5] += om.z;
    if (P) v[15] += d.h * pressureGrid[n];
    Real3 u, q, ge;  // u's increment; the strain moment's gradient and field factors
    if (hybrid) {
      const Real3 L = {laplacian[n], laplacian[points + n], laplacian[2 * points + n]};
      u = d.h * (G + (r.a2 / 6) * L);
      q = d.grad, ge = G + (r.a2 / 10) * L;
    } else {
      u = (d.h + (r.a2 / 6) * d.lap) * G;
      q = d.grad + (r.a2 / 10) * d.gradLap, ge = G;
    }
    v[0] += u.x, v[1] += u.y, v[2] += u.z;
    const real gr[3] = {q.x, q.y, q.z}, gv[3] = {ge.x, ge.y, ge.z};
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c) v[6 + 3 * b + c] += gr[b] * gv[c];
  }
  SK_HD void store(int p, const Sums& sums) const {
    const real* v = sums.v;
    const real weight = real(1) / (real(g.M) * real(g.M) * real(g.M));
    const Real3 u = {weight * v[0], weight * v[1], weight * v[2]};
    const Real3 om = {(weight / 2) * v[3], (weight / 2) * v[4], (weight / 2) * v[5]};
    real em[3][3], e5[5];
    for (int b = 0; b < 3; ++b)
      for (int c = 0; c < 3; ++c) em[b][c] = v[6 + 3 * b + c];
    symmetricTracelessFromMatrix(em, e5);
    if (add) {
      U[p] += u;
      W[p] += om;
      for (int k = 0; k < 5; ++k) E[5 * p + k] -= weight * e5[k];
      if (P) P[p] += weight * v[15];
    } else {
      U[p] = u;
      W[p] = om;
      for (int k = 0; k < 5; ++k) E[5 * p + k] = -weight * e5[k];
      if (P) P[p] = weight * v[15];
    }
  }
  SK_HD void operator()(int p) const {
    Receiver r;
    load(p, r);
    Sums sums = {};
    for (int kk = 0; kk < g.P; ++kk)
      for (int jj = 0; jj < g.P; ++jj)
        for (int ii = 0; ii < g.P; ++ii) node(r, ii, jj, kk, sums);
    store(p, sums);
  }
};

// The tuned transfers (CUDA; Parameters::warpTransfers): one warp per particle, as many per block
// as utils/Spreading.h's tuned path (its tunedParticle, tunedBlocks), lane l
// visiting the support points t = l, l + 32, ... of the P³ block, x fastest (t = ii + P (jj + P kk)),
// so that neighbouring lanes touch neighbouring nodes of a row (coalesced atomics and loads); every
// lane computes the particle's window itself (3P exponentials against ~P³/32 node evaluations).
// Gathering sums the lanes' partial Sums by shuffles. Same terms as the portable path, summed in
// another order. At the small N of SEASD (10²-10³ spheres) one thread per particle over P³ = 1331
// nodes leaves the GPU all but idle; a warp per particle gives it 32 times the threads.
#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
// Lane `lane` of particle p's warp: its share of the support.
__device__ __forceinline__ void warpShare(const SpreadFTS& spread, int p, int lane) {
  const int P = spread.g.P, total = P * P * P;
  SpreadFTS::Source s;
  spread.load(p, s);
  for (int t = lane; t < total; t += 32) spread.node(s, t % P, (t / P) % P, t / (P * P));
}
__device__ __forceinline__ void warpShare(const GatherFTS& gather, int p, int lane) {
  const int P = gather.g.P, total = P * P * P;
  GatherFTS::Receiver r;
  gather.load(p, r);
  GatherFTS::Sums sums = {};
  for (int t = lane; t < total; t += 32) gather.node(r, t % P, (t / P) % P, t / (P * P), sums);
  for (int c = 0; c < GatherFTS::sumCount; ++c)
    for (int offset = 16; offset > 0; offset >>= 1) sums.v[c] += __shfl_xor_sync(detail::fullWarp, sums.v[c], offset);
  if (lane == 0) gather.store(p, sums);
}

// Item p of `work` (a transfer, or the scalar-form SpMV below) by one warp: warpShare(work, p, lane),
// found by argument-dependent lookup at instantiation.
template <class Work>
__global__ void __launch_bounds__(32 * detail::tunedWarpsPerBlock) oneWarpEachKernel(Work work, int n) {
  const int p = detail::tunedParticle(n);
  if (p < 0) return;  // the whole warp: its lanes share p
  warpShare(work, p, threadIdx.x & 31);
}
#endif

// work(p) for the n items p: one warp each (warpShare) on CUDA when `warps`, else one thread each
// (the portable operator()).
template <class Work>
void runOneWarpEach(const Work& work, int n, bool warps, const Stream& stream) {
  if (n == 0) return;
#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
  if (warps) {
    oneWarpEachKernel<Work><<<detail::tunedBlocks(n), 32 * detail::tunedWarpsPerBlock, 0,
                              static_cast<cudaStream_t>(stream.native())>>>(work, n);
    SK_CUDA_CHECK_LAUNCH(oneWarpEachKernel);
    return;
  }
#endif
  (void)warps;
  parallelFor(n, work, stream);
}

// Step 3: Ĝ = e^{θq²/4ξ²} g₁(Bq) Ĥ /(ηV M³) on the R2C half spectrum of 3 grids, and (hybrid)
// Ĝ″ = -k² Ĝ into the next 3; q = 0 and the Nyquist planes zeroed.
struct WaveMultiply {
  Complex<real>* s;
  int M, nxh;
  std::ptrdiff_t modes;  // (3 + c) modes passes 2^31 from M ≈ 950
  real ix, iy, iz, gx;      // b̃ as in GaussianGrid
  real deconvolution;       // θ/4ξ² = 2π²/α
  real inverse4xi2, scale;  // 1/4ξ², 1/(ηV M³)
  bool hybrid;
  // Pressure option: the spread pressure moments are spectrum 4 (slot 3); the pressure row's field
  // goes to slot pressureSlot (6 hybrid, 3 real-space approach), see the header.
  bool pressure = false;
  int pressureSlot = 0;

  SK_HD void operator()(int m) const {
    const int i = m % nxh, rest = m / nxh, j = rest % M, k = rest / M;
    Complex<real>* v[3] = {s + m, s + modes + m, s + 2 * modes + m};
    const bool even = M % 2 == 0;
    const bool drop = (even && (i == M / 2 || j == M / 2 || k == M / 2)) || (i == 0 && j == 0 && k == 0);
    if (drop) {
      for (int c = 0; c < 3; ++c) {
        *v[c] = {0, 0};
        if (hybrid) s[(3 + c) * modes + m] = {0, 0};
      }
      if (pressure) s[pressureSlot * modes + m] = {0, 0};
      return;
    }
    const int q1 = i, q2 = j <= M / 2 ? j : j - M, q3 = k <= M / 2 ? k : k - M;
    const real twoPi = real(2 * pi);
    const real Kx = twoPi * real(q1) * ix, Ky = twoPi * (real(q1) * gx + real(q2) * iy), Kz = twoPi * real(q3) * iz;
    const real K2 = Kx * Kx + Ky * Ky + Kz * Kz, q2i = real(q1 * q1 + q2 * q2 + q3 * q3);
    const real x = K2 * inverse4xi2;
    const real B = scale * (1 + x) * exp(deconvolution * q2i - x) / K2;
    const Complex<real> X = *v[0], Y = *v[1], Z = *v[2];
    const real pr = (Kx * X.re + Ky * Y.re + Kz * Z.re) / K2, pim = (Kx * X.im + Ky * Y.im + Kz * Z.im) / K2;
    Complex<real> out[3] = {{B * (X.re - Kx * pr), B * (X.im - Kx * pim)},
                            {B * (Y.re - Ky * pr), B * (Y.im - Ky * pim)},
                            {B * (Z.re - Kz * pr), B * (Z.im - Kz * pim)}};
    if (pressure) {
      // Gaussian-screened potential ψ̂_W = 4π e^{-k²/4ξ²}/k² (Eq. (34)), deconvolved as above:
      //   velocity of s:  -i k/(4η k²) ψ-factor × ŝ  (Q = -∇ψ/(16πη), Eq. (26)), added to Ĝ so that
      //                   G″ and the gathers apply the receiver's Faxén operators to it too;
      //   pressure row:   (3i/4η) k·Ĥ/k² (Eqs. (28), (31): -(3/4η)(1/4π)(P·F - ∇P:S); the spread Ĥ
      //                   already carries the source operators (1 - a²k²/6) F - (1 - a²k²/10) i S·k).
      const real D = scale * exp(deconvolution * q2i - x) / K2;
      const Complex<real> sHat = s[3 * modes + m];
      const real cq = D / 4, cp = real(0.75) * D;
      out[0] = out[0] + Complex<real>{cq * Kx * sHat.im, -cq * Kx * sHat.re};
      out[1] = out[1] + Complex<real>{cq * Ky * sHat.im, -cq * Ky * sHat.re};
      out[2] = out[2] + Complex<real>{cq * Kz * sHat.im, -cq * Kz * sHat.re};
      s[pressureSlot * modes + m] = {-cp * K2 * pim, cp * K2 * pr};
    }
    for (int c = 0; c < 3; ++c) {
      *v[c] = out[c];
      if (hybrid) s[(3 + c) * modes + m] = (-K2) * out[c];
    }
  }
};

// ---- Real-space block-CSR matrix -----------------------------------------------------------------

// A block in scalar forms (formBlockEntries): the 15 scalars in PairScalarsFTS's order, then d.
// PairScalarsFTS is 15 T in a row (its fields are read as an array, checked here).
static_assert(sizeof(grandmobility::PairScalarsFTS<double>) == 15 * sizeof(double) &&
                  sizeof(grandmobility::PairScalarsFTS<real>) == 15 * sizeof(real),
              "PairScalarsFTS holds its 15 scalars contiguously");
SK_INLINE void storeFormBlock(const grandmobility::PairScalarsFTS<double>& s, double scale, const double d[3], real* out) {
  const double* v = &s.xa;
  for (int k = 0; k < 15; ++k) out[k] = real(scale * v[k]);
  for (int c = 0; c < 3; ++c) out[15 + c] = real(d[c]);
}
SK_INLINE void loadFormBlock(const real* in, grandmobility::PairScalarsFTS<real>& s, real d[3]) {
  real* v = &s.xa;
  for (int k = 0; k < 15; ++k) v[k] = in[k];
  for (int c = 0; c < 3; ++c) d[c] = in[15 + c];
}

struct RealSpaceGeometry {
  Box box;
  NeighbourListView list;
  const Real3* x;
  const real* radius;
  double rc2;
  // Whether j is a stored partner of i (r_ij < r_c, minimum image), with r = x_i - x_j in double.
  SK_HD bool pair(int i, int j, double r[3]) const {
    const Real3 d = box.minimumImage(x[i] - x[j]);
    r[0] = d.x, r[1] = d.y, r[2] = d.z;
    return r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < rc2;
  }
  // The pattern's test, decided for the ordered pair (min, max) so that it is exactly symmetric.
  SK_HD bool partner(int i, int j) const {
    double r[3];
    return i < j ? pair(i, j, r) : pair(j, i, r);
  }
  // The (i, j) FTS block of 𝔐^R in scalar forms (one image): the 15 scalars of
  // ewaldRealSpacePairScalarsFTS over 8πη and d = -r̂, the block ewaldRealSpacePairBlocksFTS builds
  // from them; the diagonal (ewaldRealSpaceSelfBlocksFTS, isotropic) as ya, yc, zm with d = 0.
  static constexpr int storedEntries = storedBlockEntries(false);
  SK_HD void storeFTS(int i, int j, double xi, double eta, real* out) const {
    const double ai = radius[i];
    grandmobility::PairScalarsFTS<double> s = {};
    double d[3] = {0, 0, 0};
    if (j == i) {
      const grandmobility::PairBlocksFTS<double> b = grandmobility::ewaldRealSpaceSelfBlocksFTS<double>(ai, xi, eta);
      s.ya = b.uf[0][0], s.yc = b.wt[0][0], s.zm = b.es[0][0];
      storeFormBlock(s, 1, d, out);
      return;
    }
    double r[3];
    pair(i, j, r);
    const double distance = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    for (int c = 0; c < 3; ++c) d[c] = -r[c] / distance;
    s = grandmobility::ewaldRealSpacePairScalarsFTS<double>(distance, ai, radius[j], xi);
    storeFormBlock(s, 1 / (8 * pi * eta), d, out);
  }
  // The (i, j) pressure block of 𝔐^R, in double.
  SK_HD grandmobility::PairBlocksPressure<double> pressure(int i, int j, double xi, double eta) const {
    const double ai = radius[i];
    if (j == i) return grandmobility::ewaldRealSpaceSelfBlocksPressure<double>(ai, xi, eta);
    double r[3];
    pair(i, j, r);
    return grandmobility::ewaldRealSpacePairBlocksPressure<double>(r[0], r[1], r[2], ai, radius[j], xi, eta);
  }
};

struct CountRows {
  RealSpaceGeometry g;
  int* count;    // n + 1, the last set to 0 for the scan
  int* overlap;  // per row: a partner j with r_ij <= a_i + a_j, or -1

  SK_HD void operator()(int i) const {
    if (i == 0) count[g.list.size] = 0;
    int c = 1, bad = -1;
    const int n = g.list.numberOf(i);
    for (int k = 0; k < n; ++k) {
      const int j = g.list.neighbour(i, k);
      if (!g.partner(i, j)) continue;
      ++c;
      double r[3];
      g.pair(i, j, r);
      const double contact = double(g.radius[i]) + double(g.radius[j]);
      if (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] <= contact * contact) bad = j;
    }
    count[i] = c;
    overlap[i] = bad;
  }
};

template <class T>
SK_INLINE void storeBlock(const grandmobility::PairBlocksFTS<double>& b, T* out) {
  for (int p = 0; p < 3; ++p) {
    for (int q = 0; q < 3; ++q) {
      out[11 * p + q] = T(b.uf[p][q]);
      out[11 * p + 3 + q] = T(b.ut[p][q]);
      out[11 * (3 + p) + q] = T(b.wf[p][q]);
      out[11 * (3 + p) + 3 + q] = T(b.wt[p][q]);
    }
    for (int k = 0; k < 5; ++k) {
      out[11 * p + 6 + k] = T(b.us[p][k]);
      out[11 * (3 + p) + 6 + k] = T(b.ws[p][k]);
      out[11 * (6 + k) + p] = T(b.ef[k][p]);
      out[11 * (6 + k) + 3 + p] = T(b.et[k][p]);
    }
  }
  for (int k = 0; k < 5; ++k)
    for (int l = 0; l < 5; ++l) out[11 * (6 + k) + 6 + l] = T(b.es[k][l]);
}

template <class T>
SK_INLINE void storePressureBlock(const grandmobility::PairBlocksPressure<double>& b, T* out) {
  for (int c = 0; c < 3; ++c) out[c] = T(b.up[c]), out[8 + c] = T(b.pf[c]);
  for (int k = 0; k < 5; ++k) out[3 + k] = T(b.ep[k]), out[11 + k] = T(b.ps[k]);
  out[16] = T(b.pp);
}

SK_INLINE void addPressureBlocks(grandmobility::PairBlocksPressure<double>& s,
                                 const grandmobility::PairBlocksPressure<double>& b) {
  for (int c = 0; c < 3; ++c) s.up[c] += b.up[c], s.pf[c] += b.pf[c];
  for (int k = 0; k < 5; ++k) s.ep[k] += b.ep[k], s.ps[k] += b.ps[k];
  s.pp += b.pp;
}

// The end of a block row's column fill: sort, record each block's row, and count the stored
// (upper: column >= row) blocks.
SK_INLINE void finishBlockRow(int i, int begin, int end, int* column, int* blockRow, int* storedCount) {
  algorithms::sortShortRow(column + begin, end - begin);
  int diagonal = begin;
  while (column[diagonal] != i) ++diagonal;
  for (int p = begin; p < end; ++p) blockRow[p] = i;
  storedCount[i] = end - diagonal;
}

// One thread per block row: the sorted columns (the diagonal among them), each block's row (so
// that FillBlocks can run one thread per block) and the row's stored-block count.
struct FillColumns {
  RealSpaceGeometry g;
  const int* rowStart;
  int* column;
  int* blockRow;
  int* storedCount;

  SK_HD void operator()(int i) const {
    const int begin = rowStart[i];
    int end = begin;
    column[end++] = i;
    const int n = g.list.numberOf(i);
    for (int k = 0; k < n; ++k) {
      const int j = g.list.neighbour(i, k);
      if (g.partner(i, j)) column[end++] = j;
    }
    finishBlockRow(i, begin, end, column, blockRow, storedCount);
  }
};

// One thread per block row: for each block k of the (symmetric) pattern, the stored block it reads
// (see the header): its own for column >= row, else that of the transposed pair, found by bisection
// among the stored columns of the partner's row.
struct FillBlockIndex {
  const int* rowStart;
  const int* column;
  const int* storedStart;
  int* blockIndex;

  SK_HD int firstStored(int i) const { return rowStart[i + 1] - (storedStart[i + 1] - storedStart[i]); }
  SK_HD void operator()(int i) const {
    const int diagonal = firstStored(i);
    for (int k = rowStart[i]; k < rowStart[i + 1]; ++k) {
      const int j = column[k];
      if (j >= i) {
        blockIndex[k] = storedStart[i] + (k - diagonal);
        continue;
      }
      const int first = firstStored(j);
      int lo = first, hi = rowStart[j + 1] - 1;  // column[lo..hi] ascending, i among them
      while (lo < hi) {
        const int mid = (lo + hi) / 2;
        if (column[mid] < i) lo = mid + 1;
        else hi = mid;
      }
      blockIndex[k] = storedStart[j] + (lo - first);
    }
  }
};

// One thread per block k = (i, j) of the pattern: for j >= i the stored FTS block (Geometry::storeFTS:
// in scalar forms on the neighbour-list path, dense and summed over images on the image path) and,
// with pressureValue, every block's pressure block (Geometry::pressure; not symmetric: all stored).
// A row holds a few hundred blocks at the automatic parameters, so a thread per row would leave
// the GPU idle.
template <class Geometry>
struct FillBlocks {
  Geometry g;
  double xi, eta;
  const int* blockRow;
  const int* column;
  const int* blockIndex;
  real* value;
  real* pressureValue = nullptr;

  SK_HD void operator()(int k) const {
    const int i = blockRow[k], j = column[k];
    const bool stored = j >= i;
    if (stored) g.storeFTS(i, j, xi, eta, value + std::ptrdiff_t(blockIndex[k]) * Geometry::storedEntries);
    if (pressureValue)
      storePressureBlock(g.pressure(i, j, xi, eta), pressureValue + std::ptrdiff_t(k) * pressureBlockEntries);
  }
};

// ---- The direct image loop (r_c + skin > half the box; see the header) ----------------------------

// The lattice of core/Box.h in double at the current strain: a1 = (Lx, 0, 0), a2 = (γLy, Ly, 0),
// a3 = (0, 0, Lz); images n_d in [-K_d, K_d].
struct ImageLattice {
  double Lx, Ly, Lz, shift;  // shift = γ Ly
  int K[3];
  // Fractional coordinates of x_i - x_j (in double), reduced to [-1/2, 1/2] as Box::minimumImage.
  SK_HD void reduce(Real3 xi, Real3 xj, double t[3]) const {
    const double dx = double(xi.x) - double(xj.x), dy = double(xi.y) - double(xj.y), dz = double(xi.z) - double(xj.z);
    t[1] = dy / Ly;
    t[0] = (dx - shift * t[1]) / Lx;
    t[2] = dz / Lz;
    for (int d = 0; d < 3; ++d) t[d] -= rint(t[d]);
  }
  // visit(r) for r = A (t + n) over every image n_d in [-K_d, K_d], but n = 0 when `own` (a
  // sphere's own images).
  template <class Visit>
  SK_HD void forEachImage(const double t[3], bool own, Visit&& visit) const {
    for (int n3 = -K[2]; n3 <= K[2]; ++n3)
      for (int n2 = -K[1]; n2 <= K[1]; ++n2)
        for (int n1 = -K[0]; n1 <= K[0]; ++n1) {
          if (own && n1 == 0 && n2 == 0 && n3 == 0) continue;
          const double t1 = t[0] + n1, t2 = t[1] + n2, t3 = t[2] + n3;
          const double r[3] = {t1 * Lx + t2 * shift, t2 * Ly, t3 * Lz};
          visit(r);
        }
  }
};

ImageLattice imageLattice(const Box& box, double rc) {
  const Real3 L = box.lengths();
  ImageLattice g;
  g.Lx = L.x, g.Ly = L.y, g.Lz = L.z, g.shift = double(box.strain()) * L.y;
  // |b̃_d| of b̃1 = (1/Lx, -γ/Lx, 0), b̃2 = (0, 1/Ly, 0), b̃3 = (0, 0, 1/Lz): |t_d + n_d| ≤ r_c |b̃_d|
  const double gamma = box.strain();
  const double b[3] = {std::sqrt(1 + gamma * gamma) / g.Lx, 1 / g.Ly, 1 / g.Lz};
  for (int d = 0; d < 3; ++d) g.K[d] = int(std::floor(0.5 + rc * b[d] + 1e-9));
  return g;
}

SK_INLINE void addBlocks(grandmobility::PairBlocksFTS<double>& s, const grandmobility::PairBlocksFTS<double>& b) {
  for (int p = 0; p < 3; ++p) {
    for (int q = 0; q < 3; ++q) {
      s.uf[p][q] += b.uf[p][q], s.ut[p][q] += b.ut[p][q];
      s.wf[p][q] += b.wf[p][q], s.wt[p][q] += b.wt[p][q];
    }
    for (int k = 0; k < 5; ++k) {
      s.us[p][k] += b.us[p][k], s.ws[p][k] += b.ws[p][k];
      s.ef[k][p] += b.ef[k][p], s.et[k][p] += b.et[k][p];
    }
  }
  for (int k = 0; k < 5; ++k)
    for (int l = 0; l < 5; ++l) s.es[k][l] += b.es[k][l];
}

struct ImageGeometry {
  ImageLattice lattice;
  const Real3* x;
  const real* radius;
  int n;
  double rc2;

  // Whether some image of j (j ≠ i) lies within r_c of i, decided for the ordered pair (min, max)
  // so that the pattern is exactly symmetric.
  SK_HD bool partner(int i, int j) const {
    if (j < i) return partner(j, i);
    double t[3];
    lattice.reduce(x[i], x[j], t);
    bool any = false;
    lattice.forEachImage(t, false, [&](const double r[3]) { any = any || r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < rc2; });
    return any;
  }
  // The (i, j) blocks of 𝔐^R: the sum over the images within r_c of the pair blocks, plus on the
  // diagonal the self blocks and the sphere's own images n ≠ 0; accumulated in double. The FTS
  // block is stored dense (a sum over images has no single d).
  static constexpr int storedEntries = storedBlockEntries(true);
  template <class Visit>
  SK_HD void forEachImageWithin(int i, int j, Visit&& visit) const {
    double t[3];
    lattice.reduce(x[i], x[j], t);
    lattice.forEachImage(t, j == i, [&](const double r[3]) {
      if (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] < rc2) visit(r);
    });
  }
  SK_HD void storeFTS(int i, int j, double xi, double eta, real* out) const {
    const double ai = radius[i], aj = radius[j];
    grandmobility::PairBlocksFTS<double> b =
        j == i ? grandmobility::ewaldRealSpaceSelfBlocksFTS<double>(ai, xi, eta) : grandmobility::PairBlocksFTS<double>{};
    forEachImageWithin(i, j, [&](const double r[3]) {
      addBlocks(b, grandmobility::ewaldRealSpacePairBlocksFTS<double>(r[0], r[1], r[2], ai, aj, xi, eta));
    });
    storeBlock(b, out);
  }
  SK_HD grandmobility::PairBlocksPressure<double> pressure(int i, int j, double xi, double eta) const {
    const double ai = radius[i], aj = radius[j];
    grandmobility::PairBlocksPressure<double> b = j == i ? grandmobility::ewaldRealSpaceSelfBlocksPressure<double>(ai, xi, eta)
                                                         : grandmobility::PairBlocksPressure<double>{};
    forEachImageWithin(i, j, [&](const double r[3]) {
      addPressureBlocks(b, grandmobility::ewaldRealSpacePairBlocksPressure<double>(r[0], r[1], r[2], ai, aj, xi, eta));
    });
    return b;
  }
};

// Row counts of the image path: the diagonal plus every partner j ≠ i; an overlapping partner (any
// examined image, own images n ≠ 0 included) in overlap[i].
struct CountImageRows {
  ImageGeometry g;
  int* count;    // n + 1, the last set to 0 for the scan
  int* overlap;  // per row: a partner j with r <= a_i + a_j for some image, or -1

  SK_HD void operator()(int i) const {
    if (i == 0) count[g.n] = 0;
    const ImageLattice& L = g.lattice;
    int c = 1, bad = -1;
    for (int j = 0; j < g.n; ++j) {
      if (j != i && g.partner(i, j)) ++c;
      double t[3];
      L.reduce(g.x[i], g.x[j], t);
      const double contact = double(g.radius[i]) + double(g.radius[j]), contact2 = contact * contact;
      L.forEachImage(t, j == i, [&](const double r[3]) {
        if (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] <= contact2) bad = j;
      });
    }
    count[i] = c;
    overlap[i] = bad;
  }
};

// One thread per block row of the image path: columns j ascending (the diagonal among them), as
// FillColumns.
struct FillImageColumns {
  ImageGeometry g;
  const int* rowStart;
  int* column;
  int* blockRow;
  int* storedCount;

  SK_HD void operator()(int i) const {
    const int begin = rowStart[i];
    int end = begin;
    for (int j = 0; j < g.n; ++j)
      if (j == i || g.partner(i, j)) column[end++] = j;
    finishBlockRow(i, begin, end, column, blockRow, storedCount);
  }
};

// [U; W; E]_i (+)= Σ_k B_k [F; T; S]_column(k), B_k the stored block blockIndex[k] for column(k) ≥ i
// and its transpose otherwise (𝔐^R is symmetric, only the upper blocks are stored; see the header),
// in two passes: pass 1 sums the blocks of each slice of a block row (SpMVSlices for dense blocks,
// the image path; SpMVForms for blocks in scalar forms, the neighbour-list path), pass 2
// (SpMVCombine) sums the slices of each row.

// What both pass-1 forms share: the pattern, the stored blocks, the moments and the slices.
struct SpMVRows {
  const int* rowStart;
  const int* column;
  const int* blockIndex;
  const real* value;
  const Real3* F;
  const Real3* T;
  const real* S;
  int slices;
  real* partial;  // 11 per (row, slice)

  // The row i of item rowSlice and its slice's blocks [first, last).
  SK_HD void slice(int rowSlice, int& i, int& first, int& last) const {
    const int s = rowSlice % slices;
    i = rowSlice / slices;
    const int begin = rowStart[i], end = rowStart[i + 1], share = (end - begin + slices - 1) / slices;
    first = begin + s * share, last = first + share < end ? first + share : end;
  }
  // [F; T; S]_j
  SK_HD void moments(int j, real x[11]) const {
    x[0] = F[j].x, x[1] = F[j].y, x[2] = F[j].z, x[3] = T[j].x, x[4] = T[j].y, x[5] = T[j].z;
    for (int k = 0; k < 5; ++k) x[6 + k] = S[5 * j + k];
  }
};

// SpMVSlices: one item per (row i, slice s, group of `Components` output components), the group
// fastest: those rows of the blocks in the s-th of `slices` equal parts of block row i against
// [F; T; S]_j. On the GPU a group is one component: the 11 items of a slice read their block's 121
// contiguous entries together (a row of it, or a column for a transposed block), and the slices give
// the GPU enough independent work for a few hundred particles (one thread per row would run
// hundreds of blocks in sequence). On the CPU an item is a whole row (11 components, one slice),
// which vectorises.
template <int Components>
struct SpMVSlices : SpMVRows {
  static_assert(11 % Components == 0, "the 11 components split into equal groups");
  static constexpr int groups = 11 / Components;

  SK_HD void operator()(int item) const {
    const int group = item % groups, rowSlice = item / groups;
    int i, first, last;
    slice(rowSlice, i, first, last);
    real y[Components] = {};
    for (int k = first; k < last; ++k) {
      const int j = column[k];
      real x[11];
      moments(j, x);
      const real* b = value + std::ptrdiff_t(blockIndex[k]) * denseBlockEntries;
      if (j >= i) {
        for (int a = 0; a < Components; ++a) {
          const real* row = b + 11 * (Components * group + a);
          real sum = 0;
          for (int c = 0; c < 11; ++c) sum += row[c] * x[c];
          y[a] += sum;
        }
      } else {
        for (int a = 0; a < Components; ++a) {
          const real* col = b + Components * group + a;
          real sum = 0;
          for (int c = 0; c < 11; ++c) sum += col[11 * c] * x[c];
          y[a] += sum;
        }
      }
    }
    for (int a = 0; a < Components; ++a) partial[std::ptrdiff_t(rowSlice) * 11 + Components * group + a] = y[a];
  }
};

// Pass 1 for blocks in scalar forms: one item per (row i, slice s) of the `slices` equal parts of
// block row i; each block is applied by addScalarFormsTimesMoments, with transposedScalars for the
// lower blocks (column < i). On the CPU one thread per item (a whole row, one slice); on the GPU one
// warp per item (warpShare: lane l takes the slice's blocks l, l + 32, ..., so that the warp reads
// 32 neighbouring columns and, in the upper part, 32 neighbouring stored blocks; the lanes' sums
// are combined by shuffles) and as many slices as fill the GPU at small N.
struct SpMVForms : SpMVRows {
  // y += the blocks first + offset, first + offset + stride, ... of item rowSlice's slice
  SK_HD void sum(int rowSlice, int offset, int stride, real y[11]) const {
    int i, first, last;
    slice(rowSlice, i, first, last);
    for (int k = first + offset; k < last; k += stride) {
      const int j = column[k];
      real x[11];
      moments(j, x);
      grandmobility::PairScalarsFTS<real> scalars;
      real d[3];
      loadFormBlock(value + std::ptrdiff_t(blockIndex[k]) * formBlockEntries, scalars, d);
      grandmobility::addScalarFormsTimesMoments(j >= i ? scalars : grandmobility::transposedScalars(scalars), d, x,
                                                x + 3, x + 6, y, y + 3, y + 6);
    }
  }
  SK_HD void store(int rowSlice, const real y[11]) const {
    for (int a = 0; a < 11; ++a) partial[std::ptrdiff_t(rowSlice) * 11 + a] = y[a];
  }
  SK_HD void operator()(int rowSlice) const {
    real y[11] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    sum(rowSlice, 0, 1, y);
    store(rowSlice, y);
  }
};
#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
__device__ __forceinline__ void warpShare(const SpMVForms& spmv, int rowSlice, int lane) {
  real y[11] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  spmv.sum(rowSlice, lane, 32, y);
  for (int a = 0; a < 11; ++a)
    for (int offset = 16; offset > 0; offset >>= 1) y[a] += __shfl_xor_sync(detail::fullWarp, y[a], offset);
  if (lane == 0) spmv.store(rowSlice, y);
}
#endif

struct SpMVCombine {
  const real* partial;
  int slices;
  bool add;
  Real3* U;
  Real3* W;
  real* E;

  SK_HD void operator()(int i) const {
    real y[11] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (int s = 0; s < slices; ++s)
      for (int a = 0; a < 11; ++a) y[a] += partial[(std::ptrdiff_t(i) * slices + s) * 11 + a];
    const Real3 u = {y[0], y[1], y[2]}, w = {y[3], y[4], y[5]};
    if (add) {
      U[i] += u;
      W[i] += w;
      for (int k = 0; k < 5; ++k) E[5 * i + k] += y[6 + k];
    } else {
      U[i] = u;
      W[i] = w;
      for (int k = 0; k < 5; ++k) E[5 * i + k] = y[6 + k];
    }
  }
};

// Pressure option: U_i += Σ up s_j, E_i += Σ ep s_j, P_i (+)= Σ pf·F_j + ps·S_j + pp s_j over the
// same block row (the 17-entry pressure blocks, same columns); sp null: s = 0.
struct SpMVPressure {
  const int* rowStart;
  const int* column;
  const real* value;
  const Real3* F;
  const real* S;
  const real* sp;
  bool add;
  Real3* U;
  real* E;
  real* P;

  SK_HD void operator()(int i) const {
    real u[3] = {0, 0, 0}, e[5] = {0, 0, 0, 0, 0}, pr = 0;
    for (int k = rowStart[i]; k < rowStart[i + 1]; ++k) {
      const int j = column[k];
      const real* b = value + std::ptrdiff_t(k) * pressureBlockEntries;
      const real s = sp ? sp[j] : real(0), f[3] = {F[j].x, F[j].y, F[j].z};
      for (int c = 0; c < 3; ++c) {
        u[c] += b[c] * s;
        pr += b[8 + c] * f[c];
      }
      for (int q = 0; q < 5; ++q) {
        e[q] += b[3 + q] * s;
        pr += b[11 + q] * S[5 * j + q];
      }
      pr += b[16] * s;
    }
    U[i] += Real3{u[0], u[1], u[2]};
    for (int q = 0; q < 5; ++q) E[5 * i + q] += e[q];
    P[i] = add ? P[i] + pr : pr;
  }
};

// The interaction pressure moment from the pressure row at zero pressure-moment input,
// Eq. (28): 4πa_i³p'(x_i) = -(16/3)πηa_i³ P_i (P_i = -(3/4η)p'(x_i)), in place.
struct PressureRowToMoment {
  const real* radius;
  double eta;
  real* p;
  SK_HD void operator()(int i) const {
    const double a = radius[i];
    p[i] = real(-16.0 / 3 * pi * eta * a * a * a * double(p[i]));
  }
};

// Smallest eigenvalue of 𝒢 = A^{-T}A^{-1} (the metric of k = 2π Σ q_d b̃_d: |k|² ≥ 4π² λ_min |q|²).
double smallestMetricEigenvalue(double Lx, double Ly, double Lz, double strain) {
  const double a = 1 / (Lx * Lx), b = -strain / (Lx * Lx), d = strain * strain / (Lx * Lx) + 1 / (Ly * Ly);
  const double mean = 0.5 * (a + d), dev = std::sqrt(0.25 * (a - d) * (a - d) + b * b);
  return std::min(mean - dev, 1 / (Lz * Lz));
}

}  // namespace

// Measured (test_spectral_ewald_fts, baseline case N = 50, φ = 0.05, λ = 2, M = 64, ξa₁ = 0.1,
// hybrid, m = √(πP), γ = 0 and 0.5): see the table printed by WaveSpaceErrorDecaysExponentiallyInP;
// supportErrorPrefactor bounds e∞,r e^{πP/2} over P = 5..15 for U, Ω and E.

int SpectralEwaldFTS::fftFriendlyEvenSize(int n) {
  if (n < 2) n = 2;
  for (int m = n + (n % 2);; m += 2) {
    int k = m;
    for (int p : {2, 3, 5, 7})
      while (k % p == 0) k /= p;
    if (k == 1) return m;
  }
}

SpectralEwaldFTS::SpectralEwaldFTS(const Parameters& p) : parameters_(p) {
  // Float rounding bounds e∞,r at a few 1e-6 (2.7e-6 measured at N = 1000 on the CPU for a 1e-12
  // request; ~1e-5 on the GPU): a float tolerance below 1e-6 cannot be met.
  const double smallest = std::is_same_v<real, float> ? 1e-6 : 1e-12;
  require(std::isfinite(p.tolerance) && p.tolerance >= smallest && p.tolerance <= 0.1,
          "SpectralEwaldFTS: tolerance must be in [", smallest, ", 0.1]",
          std::is_same_v<real, float> ? " in float (a double build reaches 1e-12)" : "", ", got ", p.tolerance);
  require(std::isfinite(p.xi) && p.xi >= 0, "SpectralEwaldFTS: splitting parameter xi must be >= 0 (0: automatic), got ",
          p.xi);
  require(std::isfinite(p.rCut) && p.rCut >= 0, "SpectralEwaldFTS: real-space cutoff rCut must be >= 0 (0: automatic), got ",
          p.rCut);
  require(p.grid >= 0, "SpectralEwaldFTS: grid M must be >= 0 (0: automatic), got ", p.grid);
  require(p.support == 0 || (p.support >= 3 && p.support <= maxSupport && p.support % 2 == 1),
          "SpectralEwaldFTS: support P must be odd and in [3, ", maxSupport, "] (0: automatic), got ", p.support);
  require(p.grid == 0 || p.support == 0 || p.support <= p.grid, "SpectralEwaldFTS: support P = ", p.support,
          " exceeds the grid M = ", p.grid);
  require(p.grid == 0 || p.grid >= 4, "SpectralEwaldFTS: grid M must be >= 4, got ", p.grid);
  require(p.grid <= maxGrid, "SpectralEwaldFTS: grid M = ", p.grid, " exceeds maxGrid = ", maxGrid,
          " (M^3 nodes must fit the int index range)");
  require(std::isfinite(p.shape) && p.shape >= 0, "SpectralEwaldFTS: shape m must be > 0 (0: sqrt(pi P)), got ",
          p.shape);
  require(std::isfinite(p.skin), "SpectralEwaldFTS: skin must be finite, got ", p.skin);
  require(std::isfinite(p.maxMatrixBytes) && p.maxMatrixBytes >= 0,
          "SpectralEwaldFTS: maxMatrixBytes must be >= 0 (0: automatic), got ", p.maxMatrixBytes);
}
SpectralEwaldFTS::~SpectralEwaldFTS() = default;
SpectralEwaldFTS::SpectralEwaldFTS(SpectralEwaldFTS&&) noexcept = default;

SpectralEwaldFTS::Chosen SpectralEwaldFTS::chooseParameters(const Box& box, int n, double aMax) const {
  const Parameters& p = parameters_;
  const double eps = p.tolerance, s = std::sqrt(-std::log(eps / 8)) + 1.5;
  Chosen c;
  // P and m (Eq. (79)).
  if (p.support > 0) {
    c.support = p.support;
  } else {
    int P = 5;
    while (supportErrorPrefactor * std::exp(-pi * P / 2) > eps) P += 2;
    // leave room for the grid term μ below (μ ≥ 0.1 allowed)
    if (2 * (1 - std::log(supportErrorPrefactor / eps) / (pi * P / 2)) < 0.1) P += 2;
    require(P <= maxSupport, "SpectralEwaldFTS: tolerance ", eps, " needs a support P = ", P, " > ", maxSupport);
    c.support = P;
  }
  c.shape = p.shape > 0 ? p.shape : std::sqrt(pi * c.support);
  const Real3 L = box.lengths(), faces = box.faceSpacings();
  const double Lx = L.x, Ly = L.y, Lz = L.z;
  const double strainMax = box.isSheared() ? 0.5 * Lx / Ly : 0.0;
  const double extent = std::max({Lx, std::sqrt(Ly * Ly + strainMax * strainMax * Ly * Ly), Lz});
  const double lambdaMin = std::min(smallestMetricEigenvalue(Lx, Ly, Lz, strainMax),
                                    smallestMetricEigenvalue(Lx, Ly, Lz, double(box.strain())));
  const double halfWidth = 0.5 * std::min({double(faces.x), double(faces.y), double(faces.z)});
  const double volume = Lx * Ly * Lz, density = n / volume;
  const double defaultSkin = std::min(0.2 * aMax, 0.05 * halfWidth);
  const double skin = p.skin >= 0 ? p.skin : defaultSkin;
  auto gridFor = [&](double xi) {
    if (p.grid > 0) return p.grid;
    const double kCut = 2 * xi * s;
    const double m1 = std::ceil(kCut * extent / pi);
    // the deconvolution e^{θq²/4ξ²} must not outgrow the kernel's e^{-k²/4ξ²} (θ ≤ 4π²λ_min)
    const double m2 = std::ceil(c.support * xi / (c.shape * std::sqrt(lambdaMin)));
    // the grid term of the Gaussian's aliasing: e∞,r ≈ C exp(-(πP/2)(1 - μ/2)), μ = (Pξ/(Mm))²/λ_min
    // (derived from the aliased modes q - M at q* where the kernel's decay and the deconvolution
    // balance; checked against the measured errors at M = 40, 64 in test_spectral_ewald_fts):
    // μ ≤ μ_max = 2 (1 - ln(C/ε)/(πP/2)), at least 0.1 (P was raised for that)
    const double muMax = std::max(0.1, std::min(1.0, 2 * (1 - std::log(supportErrorPrefactor / eps) / (pi * c.support / 2))));
    const double m3 = std::ceil(c.support * xi / (c.shape * std::sqrt(lambdaMin * muMax)));
    const double want = std::max({m1, m2, m3, double(c.support), 8.0});
    return fftFriendlyEvenSize(int(std::min(want, 1e6)));  // may exceed maxGrid: checked where used
  };
  // Image indices K_d of the direct loop at the largest strain (face spacings of core/Box.h).
  const double spacing[3] = {faces.x, faces.y, faces.z};
  auto imageRange = [&](double rc, int d) { return int(std::floor(0.5 + rc / spacing[d] + 1e-9)); };
  auto imageSum = [&](double rc) { return rc + skin > halfWidth * (1 + 1e-9); };
  auto images = [&](double rc) {
    double count = 1;
    for (int d = 0; d < 3; ++d) count *= 2 * imageRange(rc, d) + 1;
    return count;
  };
  auto cost = [&](double rc, int M, Chosen& out) {
    const double G = double(M) * M * M, P3 = double(c.support) * c.support * c.support;
    // pair blocks evaluated (images within r_c, all rows), plus the image loop's distance checks
    out.costReal = costReal * n * density * (4 * pi / 3) * rc * rc * rc;
    if (imageSum(rc)) out.costReal += costImageCheck * double(n) * n * images(rc);
    out.costWave = costWave * (G * std::log2(G) + n * P3);
  };
  // The real-space matrix's memory at r_c: the pattern's estimated blocks (the diagonal plus the
  // pairs within r_c at the mean density; all n on the image path at most), the upper half and the
  // diagonal of them stored; plus the neighbour list at r_c + skin (capacity the longest row, ~1.2x
  // the mean, plus the list's 25% headroom: 1.5x the mean, 4 bytes per entry).
  auto perRowWithin = [&](double r) { return std::min(double(n), 1 + density * (4 * pi / 3) * r * r * r); };
  auto patternBlocks = [&](double rc) { return double(n) * perRowWithin(rc); };
  auto matrixBytes = [&](double rc) {
    const double entries = patternBlocks(rc);
    const double list = imageSum(rc) ? 0.0 : 1.5 * double(n) * perRowWithin(rc + skin) * sizeof(int);
    return realSpaceMatrixBytes(entries, 0.5 * (entries + n), p.pressure, storedBlockEntries(imageSum(rc))) + list;
  };
  // The matrix and grids this object already holds (a new choice after N or the box changed) are
  // reused, so their bytes count as available (chosen_.matrixBytes: the last assembly's, else 0).
  const double held =
      chosen_.matrixBytes + double(grid_.size()) * sizeof(real) + double(spectrum_.size()) * sizeof(Complex<real>);
  const double available = double(memory::bytesAvailable()) + held;
  // The wave-space part's memory at grid M (setConfiguration): the real grids and spectra of every
  // slot, the C2R input copy and, as an estimate, one transform's spectrum of cuFFT work area per
  // plan; grids of planOneByOne points and more run their plans one transform per execution.
  const int slots = gridSlots(), plans = p.pressure ? 4 : 2;
  auto gridBytes = [&](int M) {
    const double points = double(M) * M * M, spectrum = 2.0 * (M / 2 + 1) * M * M;
    const bool oneByOne = points >= planOneByOne;
    return sizeof(real) * (slots * (points + spectrum) + (oneByOne ? 1 : inverseBatch() + 1) * spectrum +
                           plans * (oneByOne ? 1 : slots) * spectrum);
  };
  // The matrix gets what is left of 80% of the memory available (free, plus what this object holds
  // and a new choice reuses) after the grid of the same candidate; an explicit maxMatrixBytes
  // replaces that.
  auto budgetAt = [&](int M) { return p.maxMatrixBytes > 0 ? p.maxMatrixBytes : 0.8 * available - gridBytes(M); };
  // Largest r_c the image loop accepts (K_d ≤ maxImageRange along every axis).
  const double rcImageLimit = (maxImageRange + 0.5 - 1e-6) * std::min({spacing[0], spacing[1], spacing[2]});
  if (p.xi > 0 && p.rCut > 0) {
    c.xi = p.xi, c.rCut = p.rCut;
  } else if (p.xi > 0) {
    c.xi = p.xi, c.rCut = s / p.xi;
  } else if (p.rCut > 0) {
    c.rCut = p.rCut, c.xi = s / p.rCut;
  } else {
    // r_min: ξ a_max ≤ s/max(2, s) (larger ξ: the wave-space and real-space self terms grow as (ξa)³
    // and cancel). r_max: the neighbour-list range (half the box - skin) or, beyond it, where M
    // reaches its floor max(P, 8): below ξ_floor a smaller ξ only adds real-space work.
    const double floorM = std::max(double(c.support), 8.0);
    const double muMax = std::max(0.1, std::min(1.0, 2 * (1 - std::log(supportErrorPrefactor / eps) / (pi * c.support / 2))));
    const double xiFloor = std::min({pi * floorM / (2 * s * extent), floorM * c.shape * std::sqrt(lambdaMin) / c.support,
                                     floorM * c.shape * std::sqrt(lambdaMin * muMax) / c.support});
    const double rcList = 0.999 * (halfWidth - skin);
    const double rcMax = std::min(std::max(rcList, s / xiFloor), rcImageLimit);
    const double rcMin = std::min(std::max(2 * aMax, s * aMax), rcMax);
    // Candidates whose matrix fits the budget left by their grid (the matrix grows with r_c, the
    // grid shrinks: the feasible r_c form an interval).
    bool found = false;
    const int candidates = 48;
    for (int k = 0; k < candidates; ++k) {
      const double rc = rcMin * std::pow(rcMax / rcMin, double(k) / (candidates - 1));
      Chosen trial = c;
      trial.rCut = rc, trial.xi = s / rc;
      const int M = gridFor(trial.xi);
      if (M > maxGrid || patternBlocks(rc) > maxMatrixBlocks || matrixBytes(rc) > budgetAt(M)) continue;
      cost(rc, M, trial);
      if (!found || trial.costReal + trial.costWave < c.costReal + c.costWave) c = trial;
      found = true;
    }
    const int gridAtMin = gridFor(s / rcMin);
    require(found, "SpectralEwaldFTS: the real-space matrix needs about ", matrixBytes(rcMin),
            " bytes at the smallest cutoff r_c = ", rcMin, " (xi a_max = ", s / rcMin * aMax, ") for ", n,
            " spheres at tolerance ", eps, ", more than the budget of ", budgetAt(gridAtMin), " bytes (",
            "Parameters::maxMatrixBytes; default 80% of the available memory less the grid's ", gridBytes(gridAtMin),
            " bytes), and no larger r_c fits either: fewer spheres or a looser tolerance");
  }
  for (int d = 0; d < 3; ++d)
    require(imageRange(c.rCut, d) <= maxImageRange, "SpectralEwaldFTS: real-space cutoff r_c = ", c.rCut,
            " needs lattice images up to ", imageRange(c.rCut, d), " box lengths away along ", "xyz"[d], " in ",
            box.describe(), " (at most ", maxImageRange, "; raise xi or enlarge the box)");
  const int chosenGrid = gridFor(c.xi);
  require(chosenGrid <= maxGrid, "SpectralEwaldFTS: grid of ", chosenGrid, " points per axis for xi = ", c.xi,
          " exceeds maxGrid = ", maxGrid, " (M^3 nodes must fit the int index range): lower xi");
  require(patternBlocks(c.rCut) <= maxMatrixBlocks, "SpectralEwaldFTS: the real-space matrix would hold about ",
          patternBlocks(c.rCut), " blocks at r_c = ", c.rCut, " for ", n, " spheres, more than maxMatrixBlocks = ",
          maxMatrixBlocks, " (int indices): raise xi or lower r_c");
  require(matrixBytes(c.rCut) <= budgetAt(chosenGrid), "SpectralEwaldFTS: the real-space matrix needs about ",
          matrixBytes(c.rCut), " bytes at r_c = ", c.rCut, " for ", n, " spheres, more than the budget of ",
          budgetAt(chosenGrid), " bytes (Parameters::maxMatrixBytes; default 80% of the available memory less the grid's ",
          gridBytes(chosenGrid), " bytes): raise xi or lower r_c");
  c.imageSum = imageSum(c.rCut);
  for (int d = 0; d < 3; ++d) c.imageRange[d] = c.imageSum ? imageRange(c.rCut, d) : 0;
  c.skin = c.imageSum ? 0.0 : skin;  // the image path builds no neighbour list
  c.grid = gridFor(c.xi);
  require(c.support <= c.grid, "SpectralEwaldFTS: support P = ", c.support, " exceeds the grid M = ", c.grid);
  c.kCut = pi * c.grid / extent;
  c.theta = std::pow(2 * pi * c.support * c.xi / (c.grid * c.shape), 2);
  c.alpha = 2.0 * c.grid * c.grid * c.shape * c.shape / (double(c.support) * c.support);
  cost(c.rCut, c.grid, c);
  return c;
}

int SpectralEwaldFTS::inverseBatch() const { return parameters_.faxen == Faxen::hybrid ? 6 : 3; }
int SpectralEwaldFTS::gridSlots() const { return std::max(6, inverseBatch() + (parameters_.pressure ? 1 : 0)); }

void SpectralEwaldFTS::setConfiguration(ParticleData& particles, const Box& box, double viscosity) {
  require(box.isPeriodic(0) && box.isPeriodic(1) && box.isPeriodic(2),
          "SpectralEwaldFTS: needs a box periodic along x, y and z, got ", box.describe());
  require(std::isfinite(viscosity) && viscosity > 0, "SpectralEwaldFTS: viscosity must be positive, got ", viscosity);
  const int n = particles.size();
  require(n > 0, "SpectralEwaldFTS: no particles");
  const Stream& stream = particles.system().stream();
  const double amin = particles.minRadius(), amax = particles.maxRadius();
  require(amin > 0, "SpectralEwaldFTS: radii must be positive, got a smallest radius ", amin);
  const Real3 L = box.lengths();
  const bool same = configured_ && particles_ == &particles && keyN_ == n && keyRadius_ == amax &&
                    keySheared_ == box.isSheared() && keyLengths_.x == L.x && keyLengths_.y == L.y &&
                    keyLengths_.z == L.z;
  if (!same) {
    chosen_ = chooseParameters(box, n, amax);
    const int M = chosen_.grid, nxh = M / 2 + 1;
    // Pressure option: one more forward (the pressure moments) and one more inverse (the pressure
    // row), in plans of their own, so that the FTS products the SD solver iterates on keep the
    // 3 + 6 (hybrid) transforms; both plan pairs share the buffers (the FTS slots come first).
    const int inverseBatch = this->inverseBatch(), slots = gridSlots();
    grid_.resize(std::size_t(slots) * M * M * M);
    spectrum_.resize(std::size_t(slots) * nxh * M * M);
    // Large grids run their plans one transform per execution (planOneByOne; at N = 10⁶, M = 810,
    // the batched plans' extra memory alone would exceed what is left for the matrix).
    const auto plan = [&](FFTKind kind, int batch) {
      FFTDescription d{kind, {M, M, M}, batch};
      d.maxBatchPerExecution = double(M) * M * M >= planOneByOne ? 1 : 0;
      return std::make_unique<FFTPlan<real>>(d, stream);
    };
    forwardPlan_ = plan(FFTKind::R2C, 3);
    inversePlan_ = plan(FFTKind::C2R, inverseBatch);
    forwardPressurePlan_.reset(), inversePressurePlan_.reset();
    if (parameters_.pressure) {
      forwardPressurePlan_ = plan(FFTKind::R2C, 4);
      inversePressurePlan_ = plan(FFTKind::C2R, inverseBatch + 1);
    }
    if (chosen_.imageSum) {
      list_.reset();  // the direct image loop needs none
    } else {
      NeighbourList::Parameters lp;
      lp.skin = real(chosen_.skin);
      list_ = std::make_unique<NeighbourList>(particles, PairCutoff{0, real(chosen_.rCut)}, lp);
    }
    keyN_ = n, keyRadius_ = amax, keySheared_ = box.isSheared(), keyLengths_ = L;
    log(LogLevel::Info, "SpectralEwaldFTS: tolerance ", parameters_.tolerance, ", ",
        parameters_.faxen == Faxen::hybrid ? "hybrid" : "real-space", " Faxen approach, xi = ", chosen_.xi,
        " (xi a_max = ", chosen_.xi * amax, "), r_c = ", chosen_.rCut,
        chosen_.imageSum ? " (direct sum over all pairs and lattice images, |n_d| <= " : " (neighbour list",
        chosen_.imageSum ? std::to_string(std::max({chosen_.imageRange[0], chosen_.imageRange[1], chosen_.imageRange[2]}))
                         : std::string(""),
        "), skin = ", chosen_.skin, ", grid M = ",
        chosen_.grid, ", support P = ", chosen_.support, ", m = ", chosen_.shape, ", theta = ", chosen_.theta,
        ", k_Nyquist = ", chosen_.kCut, ", cost model real ", chosen_.costReal, " wave ", chosen_.costWave);
  }
  particles_ = &particles;
  box_ = box;
  viscosity_ = viscosity;
  configured_ = true;
  if (list_) list_->update(box);
  assembleRealSpace();
}

namespace {
struct RowCount {  // the blocks of row i, in 64 bits
  const int* count;
  SK_HD long long operator()(int i) const { return count[i]; }
};
struct RowWithOverlap {  // i where row i has an overlapping partner, else `none`
  const int* overlap;
  int none;
  SK_HD int operator()(int i) const { return overlap[i] >= 0 ? i : none; }
};
}  // namespace

void SpectralEwaldFTS::assembleRealSpace() {
  ParticleData& p = *particles_;
  const int n = p.size();
  const Stream& stream = p.system().stream();
  const double rc2 = chosen_.rCut * chosen_.rCut;
  rowCount_.resize(std::size_t(n) + 1);
  rowStart_.resize(std::size_t(n) + 1);
  overlap_.resize(std::size_t(n));
  // The image path at the current strain (K_d no larger than chosen().imageRange, the largest strain).
  const ImageGeometry ig{imageLattice(box_, chosen_.rCut), p.positions().data(), p.radii().data(), n, rc2};
  const RealSpaceGeometry g{box_, chosen_.imageSum ? NeighbourListView{} : list_->view(), p.positions().data(),
                            p.radii().data(), rc2};
  if (chosen_.imageSum)
    parallelFor(n, CountImageRows{ig, rowCount_.data(), overlap_.data()}, stream);
  else
    parallelFor(n, CountRows{g, rowCount_.data(), overlap_.data()}, stream);
  // One scalar back per configuration (the first row with an overlapping partner, n if none); the
  // arrays come to the host only to name the culprits.
  const int i = algorithms::transformReduce(n, RowWithOverlap{overlap_.data(), n}, n, algorithms::Minimum{}, stream);
  if (i < n) {
    const int j = overlap_.toHost()[i];
    const std::vector<Real3> x = p.positions().toHost();
    const std::vector<real> a = p.radii().toHost();
    const std::vector<int> ids = p.ids().toHost();
    // the nearest image (own images n ≠ 0 for j = i)
    const ImageLattice L = imageLattice(box_, double(a[i]) + double(a[j]));
    double t[3], nearest = -1;
    L.reduce(x[i], x[j], t);
    L.forEachImage(t, i == j, [&](const double r[3]) {
      const double d = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
      if (nearest < 0 || d < nearest) nearest = d;
    });
    require(false, "SpectralEwaldFTS: particles ", ids[i], " and ", ids[j], i == j ? " (its own periodic image)" : "",
            " overlap: distance ", nearest, " <= a_i + a_j = ", double(a[i]) + double(a[j]),
            " (the far-field grand mobility needs r > a_i + a_j)");
  }
  // The pattern is indexed by int: its size is summed in 64 bits first (the estimate that chose r_c
  // assumes the mean density; a denser configuration could hold more).
  const long long blocks = algorithms::transformReduce(n, RowCount{rowCount_.data()}, 0LL, algorithms::Plus{}, stream);
  require(blocks <= maxMatrixBlocks, "SpectralEwaldFTS: the real-space matrix holds ", blocks, " blocks at r_c = ",
          chosen_.rCut, ", more than maxMatrixBlocks = ", maxMatrixBlocks, " (int indices): raise xi or lower r_c");
  algorithms::exclusiveScan(rowCount_.data(), rowStart_.data(), n + 1, stream);
  const int total = int(blocks);  // = rowStart[n]
  chosen_.blocks = total;
  reserveEntries(column_, std::size_t(total));
  reserveEntries(blockRow_, std::size_t(total));
  reserveEntries(blockIndex_, std::size_t(total));
  // The pattern (columns sorted, each block's row; rowCount_ now takes the stored-block counts,
  // its last entry still 0), then the stored blocks' offsets and each block's stored block.
  if (chosen_.imageSum)
    parallelFor(n, FillImageColumns{ig, rowStart_.data(), column_.data(), blockRow_.data(), rowCount_.data()}, stream);
  else
    parallelFor(n, FillColumns{g, rowStart_.data(), column_.data(), blockRow_.data(), rowCount_.data()}, stream);
  storedStart_.resize(std::size_t(n) + 1);
  algorithms::exclusiveScan(rowCount_.data(), storedStart_.data(), n + 1, stream);
  parallelFor(n, FillBlockIndex{rowStart_.data(), column_.data(), storedStart_.data(), blockIndex_.data()}, stream);
  int stored = 0;
  stream.synchronize();
  memory::copyToHost(&stored, storedStart_.data() + n, sizeof(int));
  chosen_.storedBlocks = stored;
  reserveEntries(blocks_, std::size_t(stored) * storedBlockEntries(chosen_.imageSum));
  // The SpMV's slices per block row: on the GPU enough work items to fill it, dense (row, slice,
  // component) items ~2^18 threads with slices of at least 8 blocks, scalar-form (row, slice) warps
  // ~2^14 with at least 64 blocks (two per lane); on the CPU whole rows keep the threads busy.
  const int blocksPerRow = std::max(1, total / std::max(1, n));
  const std::int64_t rows = std::max(1, n);
  const int fillGpu = chosen_.imageSum ? int((std::int64_t(1) << 18) / (11 * rows)) : int((std::int64_t(1) << 14) / rows);
  const int shortest = chosen_.imageSum ? 8 : 64;
  rowSlices_ = backendIsCuda ? std::max(1, std::min(fillGpu, blocksPerRow / shortest)) : 1;
  slicePartials_.resize(std::size_t(n) * rowSlices_ * 11);
  real* pressureValue = nullptr;
  if (parameters_.pressure) {
    reserveEntries(pressureBlocks_, std::size_t(total) * pressureBlockEntries);
    pressureValue = pressureBlocks_.data();
  }
  chosen_.matrixBytes = double(blocks_.size() + pressureBlocks_.size()) * sizeof(real) +
                        double(column_.size() + blockRow_.size() + blockIndex_.size()) * sizeof(int);
  if (chosen_.imageSum)
    parallelFor(total, FillBlocks<ImageGeometry>{ig, chosen_.xi, viscosity_, blockRow_.data(), column_.data(),
                                                 blockIndex_.data(), blocks_.data(), pressureValue},
                stream);
  else
    parallelFor(total, FillBlocks<RealSpaceGeometry>{g, chosen_.xi, viscosity_, blockRow_.data(), column_.data(),
                                                     blockIndex_.data(), blocks_.data(), pressureValue},
                stream);
}

void SpectralEwaldFTS::checkSizes(const char* who, const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T,
                                  const DeviceBuffer<real>& S) const {
  require(configured_, "SpectralEwaldFTS::", who, " before setConfiguration");
  const std::size_t n = std::size_t(particles_->size());
  require(F.size() == n, "SpectralEwaldFTS::", who, ": ", F.size(), " forces for ", n, " particles");
  require(T.size() == n, "SpectralEwaldFTS::", who, ": ", T.size(), " torques for ", n, " particles");
  require(S.size() == 5 * n, "SpectralEwaldFTS::", who, ": ", S.size(), " stresslet entries for ", n,
          " particles (5 per particle)");
}

void SpectralEwaldFTS::realSpace(const Real3* F, const Real3* T, const real* S, Real3* U, Real3* W, real* E, bool add,
                                 const real* sp, real* P) {
  const int n = particles_->size();
  const Stream& stream = particles_->system().stream();
  if (chosen_.imageSum) {
    constexpr int components = backendIsCuda ? 1 : 11;
    using Slices = SpMVSlices<components>;
    parallelFor(n * rowSlices_ * Slices::groups,
                Slices{{rowStart_.data(), column_.data(), blockIndex_.data(), blocks_.data(), F, T, S, rowSlices_,
                        slicePartials_.data()}},
                stream);
  } else {
    runOneWarpEach(SpMVForms{{rowStart_.data(), column_.data(), blockIndex_.data(), blocks_.data(), F, T, S, rowSlices_,
                              slicePartials_.data()}},
                   n * rowSlices_, true, stream);
  }
  parallelFor(n, SpMVCombine{slicePartials_.data(), rowSlices_, add, U, W, E}, stream);
  if (P) parallelFor(n, SpMVPressure{rowStart_.data(), column_.data(), pressureBlocks_.data(), F, S, sp, add, U, E, P}, stream);
}

namespace {
GaussianGrid gaussianGrid(const Box& box, const SpectralEwaldFTS::Chosen& c) {
  const Real3 L = box.lengths();
  GaussianGrid g;
  g.box = box;
  g.M = c.grid;
  g.P = c.support;
  g.alpha = real(c.alpha);
  g.norm = real(std::pow(c.alpha / pi, 1.5));
  g.ix = real(1 / double(L.x));
  g.iy = real(1 / double(L.y));
  g.iz = real(1 / double(L.z));
  g.gx = real(-double(box.strain()) / double(L.x));
  g.tau = real((1 + double(box.strain()) * box.strain()) / (double(L.x) * L.x) + 1 / (double(L.y) * L.y) +
               1 / (double(L.z) * L.z));
  return g;
}
}  // namespace

void SpectralEwaldFTS::waveSpace(const Real3* F, const Real3* T, const real* S, Real3* U, Real3* W, real* E, bool add,
                                 const real* sp, real* P) {
  ParticleData& p = *particles_;
  const Stream& stream = p.system().stream();
  const GaussianGrid g = gaussianGrid(box_, chosen_);
  const int M = chosen_.grid, nxh = M / 2 + 1, modes = nxh * M * M;
  const std::size_t points = std::size_t(M) * M * M;
  const bool hybrid = parameters_.faxen == Faxen::hybrid;
  grid_.fillZero(stream);
  // The pressure transforms only when the pressure moments go in or the pressure row comes out.
  const bool pressure = parameters_.pressure && (sp || P);
  runOneWarpEach(SpreadFTS{g, p.positions().data(), p.radii().data(), F, T, S, grid_.data(), pressure ? sp : nullptr},
            p.size(), parameters_.warpTransfers, stream);
  (pressure ? forwardPressurePlan_ : forwardPlan_)->forward(grid_.data(), spectrum_.data());
  const Real3 L = box_.lengths();
  const double volume = double(L.x) * L.y * L.z;
  const WaveMultiply multiply{spectrum_.data(),
                              M,
                              nxh,
                              modes,
                              g.ix,
                              g.iy,
                              g.iz,
                              g.gx,
                              real(2 * pi * pi / chosen_.alpha),
                              real(1 / (4 * chosen_.xi * chosen_.xi)),
                              real(1 / (viscosity_ * volume * double(points))),
                              hybrid,
                              pressure,
                              hybrid ? 6 : 3};
  parallelFor(modes, multiply, stream);
  (pressure ? inversePressurePlan_ : inversePlan_)->inverse(spectrum_.data(), grid_.data());
  runOneWarpEach(GatherFTS{g, p.positions().data(), p.radii().data(), grid_.data(), hybrid ? grid_.data() + 3 * points : nullptr,
                      add, U, W, E, pressure ? grid_.data() + (hybrid ? 6 : 3) * points : nullptr, pressure ? P : nullptr},
            p.size(), parameters_.warpTransfers, stream);
}

void SpectralEwaldFTS::apply(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T, const DeviceBuffer<real>& S,
                             DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W, DeviceBuffer<real>& E) {
  checkSizes("apply", F, T, S);
  require(&F != &U && &F != &W && &T != &U && &T != &W && &S != &E, "SpectralEwaldFTS::apply: outputs must not alias inputs");
  const int n = particles_->size();
  U.resize(n), W.resize(n), E.resize(5 * std::size_t(n));
  waveSpace(F.data(), T.data(), S.data(), U.data(), W.data(), E.data(), false);
  realSpace(F.data(), T.data(), S.data(), U.data(), W.data(), E.data(), true);
}

int SpectralEwaldFTS::numberOfSpheres() const { return configured_ ? particles_->size() : 0; }

void SpectralEwaldFTS::applySegments(const real* in, real* out) {
  require(configured_, "SpectralEwaldFTS::applySegments before setConfiguration");
  require(in != out, "SpectralEwaldFTS::applySegments: input and output must be distinct");
  const int n = particles_->size();
  const GrandMobilitySegments g{n};
  const auto* F = reinterpret_cast<const Real3*>(in + g.force());
  const auto* T = reinterpret_cast<const Real3*>(in + g.torque());
  auto* U = reinterpret_cast<Real3*>(out + g.force());
  auto* W = reinterpret_cast<Real3*>(out + g.torque());
  waveSpace(F, T, in + g.stresslet(), U, W, out + g.stresslet(), false);
  realSpace(F, T, in + g.stresslet(), U, W, out + g.stresslet(), true);
}

void SpectralEwaldFTS::pressureMoments(const real* in, real* out) {
  require(configured_, "SpectralEwaldFTS::pressureMoments before setConfiguration");
  require(parameters_.pressure,
          "SpectralEwaldFTS::pressureMoments: the pressure moment is off (set SpectralEwaldFTS::Parameters::pressure)");
  require(in != out, "SpectralEwaldFTS::pressureMoments: input and output must be distinct");
  ParticleData& p = *particles_;
  const int n = p.size();
  const GrandMobilitySegments g{n};
  discardedRows_.resize(std::size_t(g.size()));
  const auto* F = reinterpret_cast<const Real3*>(in + g.force());
  const auto* T = reinterpret_cast<const Real3*>(in + g.torque());
  auto* U = reinterpret_cast<Real3*>(discardedRows_.data() + g.force());
  auto* W = reinterpret_cast<Real3*>(discardedRows_.data() + g.torque());
  real* E = discardedRows_.data() + g.stresslet();
  // No pressure-moment input: the ordering rule (GrandMobility.h) makes these outputs only.
  waveSpace(F, T, in + g.stresslet(), U, W, E, false, nullptr, out);
  realSpace(F, T, in + g.stresslet(), U, W, E, true, nullptr, out);
  parallelFor(n, PressureRowToMoment{p.radii().data(), viscosity_, out}, p.system().stream());
}

void SpectralEwaldFTS::sourceFlows(const real* in, real* out) {
  require(configured_, "SpectralEwaldFTS::sourceFlows before setConfiguration");
  require(parameters_.pressure,
          "SpectralEwaldFTS::sourceFlows: the pressure moment is off (set SpectralEwaldFTS::Parameters::pressure)");
  require(in != out, "SpectralEwaldFTS::sourceFlows: input and output must be distinct");
  const int n = particles_->size();
  const GrandMobilitySegments g{n};
  discardedRows_.resize(std::size_t(g.size()) + std::size_t(n));
  discardedRows_.fillZero(particles_->system().stream());
  const real* zero = discardedRows_.data();
  const auto* F = reinterpret_cast<const Real3*>(zero + g.force());
  const auto* T = reinterpret_cast<const Real3*>(zero + g.torque());
  auto* U = reinterpret_cast<Real3*>(out + g.force());
  auto* W = reinterpret_cast<Real3*>(out + g.torque());
  real* P = discardedRows_.data() + g.size();
  waveSpace(F, T, zero + g.stresslet(), U, W, out + g.stresslet(), false, in, P);
  realSpace(F, T, zero + g.stresslet(), U, W, out + g.stresslet(), true, in, P);
}

void SpectralEwaldFTS::applyRealSpace(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T,
                                      const DeviceBuffer<real>& S, DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W,
                                      DeviceBuffer<real>& E) {
  checkSizes("applyRealSpace", F, T, S);
  const int n = particles_->size();
  U.resize(n), W.resize(n), E.resize(5 * std::size_t(n));
  realSpace(F.data(), T.data(), S.data(), U.data(), W.data(), E.data(), false);
}

void SpectralEwaldFTS::applyWaveSpace(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T,
                                      const DeviceBuffer<real>& S, DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W,
                                      DeviceBuffer<real>& E) {
  checkSizes("applyWaveSpace", F, T, S);
  const int n = particles_->size();
  U.resize(n), W.resize(n), E.resize(5 * std::size_t(n));
  waveSpace(F.data(), T.data(), S.data(), U.data(), W.data(), E.data(), false);
}

void SpectralEwaldFTS::checkPressure(const char* who, const DeviceBuffer<real>& Sp) const {
  require(parameters_.pressure, "SpectralEwaldFTS::", who, ": the pressure moment is off (set Parameters::pressure)");
  require(Sp.size() == std::size_t(particles_->size()), "SpectralEwaldFTS::", who, ": ", Sp.size(),
          " pressure moments for ", particles_->size(), " particles");
}

void SpectralEwaldFTS::applyWithPressure(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T,
                                         const DeviceBuffer<real>& S, const DeviceBuffer<real>& Sp,
                                         DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W, DeviceBuffer<real>& E,
                                         DeviceBuffer<real>& P) {
  checkSizes("applyWithPressure", F, T, S);
  checkPressure("applyWithPressure", Sp);
  require(&F != &U && &F != &W && &T != &U && &T != &W && &S != &E && &Sp != &P && &Sp != &E && &S != &P,
          "SpectralEwaldFTS::applyWithPressure: outputs must not alias inputs");
  const int n = particles_->size();
  U.resize(n), W.resize(n), E.resize(5 * std::size_t(n)), P.resize(n);
  waveSpace(F.data(), T.data(), S.data(), U.data(), W.data(), E.data(), false, Sp.data(), P.data());
  realSpace(F.data(), T.data(), S.data(), U.data(), W.data(), E.data(), true, Sp.data(), P.data());
}

void SpectralEwaldFTS::applyRealSpaceWithPressure(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T,
                                                  const DeviceBuffer<real>& S, const DeviceBuffer<real>& Sp,
                                                  DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W,
                                                  DeviceBuffer<real>& E, DeviceBuffer<real>& P) {
  checkSizes("applyRealSpaceWithPressure", F, T, S);
  checkPressure("applyRealSpaceWithPressure", Sp);
  const int n = particles_->size();
  U.resize(n), W.resize(n), E.resize(5 * std::size_t(n)), P.resize(n);
  realSpace(F.data(), T.data(), S.data(), U.data(), W.data(), E.data(), false, Sp.data(), P.data());
}

void SpectralEwaldFTS::applyWaveSpaceWithPressure(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T,
                                                  const DeviceBuffer<real>& S, const DeviceBuffer<real>& Sp,
                                                  DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W,
                                                  DeviceBuffer<real>& E, DeviceBuffer<real>& P) {
  checkSizes("applyWaveSpaceWithPressure", F, T, S);
  checkPressure("applyWaveSpaceWithPressure", Sp);
  const int n = particles_->size();
  U.resize(n), W.resize(n), E.resize(5 * std::size_t(n)), P.resize(n);
  waveSpace(F.data(), T.data(), S.data(), U.data(), W.data(), E.data(), false, Sp.data(), P.data());
}

void SpectralEwaldFTS::spread(const DeviceBuffer<Real3>& F, const DeviceBuffer<Real3>& T, const DeviceBuffer<real>& S,
                              DeviceBuffer<real>& grid) {
  checkSizes("spread", F, T, S);
  ParticleData& p = *particles_;
  const std::size_t M = std::size_t(chosen_.grid);
  grid.resize(3 * M * M * M);
  grid.fillZero(p.system().stream());
  runOneWarpEach(SpreadFTS{gaussianGrid(box_, chosen_), p.positions().data(), p.radii().data(), F.data(), T.data(),
                      S.data(), grid.data()},
            p.size(), parameters_.warpTransfers, p.system().stream());
}

void SpectralEwaldFTS::gatherRealSpace(const DeviceBuffer<real>& grid, DeviceBuffer<Real3>& U, DeviceBuffer<Real3>& W,
                                       DeviceBuffer<real>& E) {
  require(configured_, "SpectralEwaldFTS::gatherRealSpace before setConfiguration");
  ParticleData& p = *particles_;
  const std::size_t M = std::size_t(chosen_.grid);
  require(grid.size() == 3 * M * M * M, "SpectralEwaldFTS::gatherRealSpace: grid of ", grid.size(), " values, expected 3 M^3 = ",
          3 * M * M * M);
  const int n = p.size();
  U.resize(n), W.resize(n), E.resize(5 * std::size_t(n));
  runOneWarpEach(GatherFTS{gaussianGrid(box_, chosen_), p.positions().data(), p.radii().data(), grid.data(), nullptr, false,
                      U.data(), W.data(), E.data()},
            n, parameters_.warpTransfers, p.system().stream());
}

}  // namespace stokesian
