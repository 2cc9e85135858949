#pragma once
// Spreading S and interpolation J of the doubly periodic force coupling method (DP-FCM) on the
// grid of DoublyPeriodicStokesSolver: uniform and periodic in x, y, Chebyshev extrema nodes in z
// (Hashemi et al., J. Chem. Phys. 158, 154101 (2023), Sec. III D steps 1 and 8, Eqs. (7), (9),
// (10); shared/papers/notes/dp-stokes-reading-guide.md §2.5, §9.1). Include only from .cu files.
//
// Why not utils/Spreading.h. That engine's Grid is a triply periodic Box in fractional coordinates
// with a fixed P-point window on every axis (and a tuned CUDA path that stores P_z plane weights in
// shared memory). Here z is not periodic, the nodes are not uniform (a window of half-width α
// covers a variable number of nodes, more near the walls) and a wall adds a mirrored kernel. The x,
// y part is the same algorithm (the window of detail::firstNode, Grid::wrap, the same ES kernel
// functors) and is reused; only the z axis is new. Extending Spreading.h itself would mean
// templating its window and both CUDA paths on the z axis; this keeps the uniform engine untouched.
//
// Grid. Node (i, j, k) at x = i hx, y = j hy (hx = Lx/nx, periodic) and z_k = z0 + (H/2)(1 +
// cos(π k/(nz − 1))) (node 0 at the top z0 + H), stored at i + nx (j + ny k), three components one
// after the other: the layout of DoublyPeriodicStokesSolver (its z = 0 is z0 here).
//
// Kernel. Φ(x_g − r) = φ_x(d_x) φ_y(d_y) φ^W_z(z_k, r_z), the ES tensor product (53)–(54), with the
// z factor evaluated at the actual node heights and the wall image of Eq. (9):
//     φ^W_z(z_k, r_z) = φ_z(z_k − r_z) − [bottom wall] φ_z(z_k − r_im) − [top wall] φ_z(z_k − r_im,top),
// r_im = 2 z0 − r_z, r_im,top = 2(z0 + H) − r_z (App. A: both walls of a slit mirror). φ_z has
// compact support |d| < α, so an image contributes only where the kernel overlaps its wall, and
// its nodes lie inside the direct window: one window per particle serves both. φ^W_z vanishes
// on the wall nodes (φ even), so the spread force density satisfies f = 0 there.
//
// Operations (n particles, Cartesian positions, x and y need not be wrapped):
//   S  spread:       grid[c][g] += Σ_i F_i,c Φ(x_g − r_i)                     (adds)
//   J  interpolate:  U_i,c = hx hy Σ_g w_k Φ(x_g − r_i) grid[c][g]             (overwrites)
// with w_k the Clenshaw–Curtis weights of the nodes on [z0, z0 + H] (Σ_k w_k = H; the paper's
// "trapezoid weights in xy times Clenshaw–Curtis weights in z", step 8 of Sec. III D). With the
// grid inner product ⟨f, u⟩ = hx hy Σ_g w_k f_g · u_g (the quadrature of ∫ f·u dV that is exact
// for the grid's trigonometric × polynomial interpolants up to degree nz − 1 in z),
// ⟨S F, u⟩ = ⟨F, J u⟩ exactly (to rounding): J = Sᵀ W with W = diag(hx hy w_k), so M = J L S is
// symmetric wherever the grid solver L is self-adjoint in ⟨·,·⟩.
//
// Torques (dipole envelope Δ_D, Eqs. (7), (11)), by kernel derivatives (the paper's second way,
// Sec. III D: no extra FFTs; footnotes 47–48):
//   S_τ spread:      grid[g] += ½ ∇Δ^W_D(x_g − r_i) × τ_i          (= ½ ∇ × (τ Δ^W_D), adds)
//   J_Ω interpolate: Ω_i = ½ hx hy Σ_g w_k grid[g] × ∇Δ^W_D(x_g − r_i)   (overwrites)
// with ∇Δ^W_D the exact gradient of the imaged dipole envelope (9): ∂_z φ^W_z(z_k, r_z) =
// φ'_z(z_k − r_z) − φ'_z(z_k − r_im) (− the top image). Footnote 48's "positive sign for the mirror
// image of the z partial derivative" is this same term written with the image's own reflected
// coordinate, φ'_z(r_im − z_k) = −φ'_z(z_k − r_im): the exact derivative is what makes Δ^W_D and
// all of ∇Δ^W_D vanish as r_z → wall (so every mobility component → 0 there, the footnote's
// stated purpose); a literal +φ'_z(z_k − r_im) would instead double ∂_z φ_z at the wall. J_Ω is the
// quadrature of Ω = ½∫(∇×u)Δ_D integrated by parts (∫(∇×u)Δ = ∫u × ∇Δ), and ⟨S_τ τ, u⟩ = τ·J_Ω u
// exactly ((G × τ)·u = τ·(u × G)): J_Ω = S_τᵀ W, so the mobility [U; Ω] = [J; J_Ω] L [S, S_τ] is
// symmetric wherever L is self-adjoint, as for the monopole.
//
// Two paths, visiting the same support with the same weights (detail::chebyshevWindow, imagedZ,
// the same skip rule), so that they agree up to the order of floating-point additions (atomics make
// spreading's order non-deterministic on both backends anyway):
//  * portable (the CPU, and SpreadingAlgorithm::portable on CUDA; the reference): one thread per
//    particle over its whole support (parallelFor; spreading by atomicAddTo). The number of z nodes
//    in a window is not bounded a priori (it grows near the walls), so the z weights are computed
//    plane by plane, not stored.
//  * warp per particle (CUDA: automatic, tuned and tiled; there is no tiled variant here), the
//    scheme of the tuned path of utils/Spreading.h: lane a holds the x factor(s) and wrapped column
//    of window column a, lane b those of row b, lane l those of plane kFirst + 32c + l of the c-th
//    chunk of 32 planes (a window may have more than 32 planes for large nz); the warp splits each
//    chunk's Px Py K points x fastest, so that neighbouring lanes touch neighbouring nodes
//    (coalesced atomics and loads), fetching the factors by shuffles, and interpolation reduces
//    the lanes' partial sums by shuffles. Why: a thread per particle sends the 32 atomics (or
//    loads) of a warp's step to 32 different cache lines and idles lanes while the warp's longest
//    window (near a wall) finishes. At 10⁶ particles the four portable operators took an estimated
//    90 ms of a 196 ms mobility product (w = 6, grid 4802² × 19, H100: the product less the grid
//    work scaled from w = 4), and at w = 4 S took 3.8 ms and J 1.0 ms (H200, Nsight Compute); on
//    the uniform grid the same change took J from 2.39 to 0.95 ms (Spreading.h). The warp path was
//    not timed alone; with it and the solver changes made alongside, the w = 6 product took 117 ms
//    on an H200 (benchmark_dpstokes).
#include <cmath>
#include <cstddef>
#include <vector>

#include "utils/Atomic.h"
#include "utils/Backend.h"
#include "utils/Kernels.h"
#include "utils/Launch.h"
#include "utils/Spreading.h"
#include "utils/Vector.h"

#if STOKESIAN_BACKEND_CUDA
#include "utils/CudaCheck.h"
#endif

namespace stokesian {

struct ChebyshevGrid {
  int nx = 0, ny = 0, nz = 0;
  real Lx = 0, Ly = 0;
  real z0 = 0, H = 0;            // z ∈ [z0, z0 + H]
  bool imageBottom = false;      // mirror at z0 (bottom wall, slit)
  bool imageTop = false;         // mirror at z0 + H (slit)
  const real* nodeZ = nullptr;   // nz node heights z_k (absolute), device
  const real* weights = nullptr; // nz Clenshaw–Curtis weights w_k, device

  SK_HD int points() const { return nx * ny * nz; }
  SK_HD real hx() const { return Lx / nx; }
  SK_HD real hy() const { return Ly / ny; }
  // Continuous node index j(z) = (nz − 1)/π · arccos(2(z − z0)/H − 1) of a height, clamped to the
  // grid (node j at z_j; decreasing in z).
  SK_HD real nodeIndex(real z) const {
    real s = 2 * (z - z0) / H - 1;
    s = s > 1 ? real(1) : (s < -1 ? real(-1) : s);
    return real(nz - 1) * acos(s) / real(pi);
  }
};

// z_k = z0 + (H/2)(1 + cos(πk/(nz − 1))) and the Clenshaw–Curtis weights of those nodes on
// [z0, z0 + H], in double (Trefethen, Spectral Methods in MATLAB, clencurt): with N = nz − 1,
// θ_k = πk/N, w_k = (H/2) (c_k/N) (1 − Σ_{m=1}^{⌊N/2⌋} b_m cos(2mθ_k)/(4m² − 1)), c_0 = c_N = 1,
// c_k = 2 otherwise, b_m = 1 for m = N/2 (N even), 2 otherwise.
inline std::vector<double> clenshawCurtisWeights(int nz, double H) {
  const int N = nz - 1;
  std::vector<double> w(nz);
  for (int k = 0; k <= N; ++k) {
    const double theta = pi * k / N;
    double s = 1;
    for (int m = 1; 2 * m <= N; ++m) {
      const double b = (2 * m == N) ? 1 : 2;
      s -= b * std::cos(2 * m * theta) / (4.0 * m * m - 1);
    }
    w[k] = 0.5 * H * ((k == 0 || k == N) ? 1.0 : 2.0) / N * s;
  }
  return w;
}

// Derivative φ'(d) of a 1-D ES kernel φ (utils/Kernels.h), for the dipole (torque) terms of
// Eqs. (7) and (11) by kernel derivatives (Sec. III D, footnotes 47–48):
//     φ'(d) = −φ(d) β d / (α² √(1 − (d/α)²)),   |d| < d*,   0 otherwise.
// φ' is unbounded at ±α (φ jumps by e^{−β}/N there); following footnote 47 it is truncated to 0
// beyond d* = α t*, the point where |φ'| has its minimum magnitude before it blows up: t* is the
// root in (t_max, 1) of d/dt ln|φ'| = −β t/s + 1/t + t/s² (s = √(1 − t²)), t_max that of its
// maximum. (For β_D = 2.216·6 the discarded tail |d| > d* carries |φ'| < e^{−β} of the peak.)
// Spreading and interpolation use this same truncated φ', so J_Ω = S_τᵀ W stays exact.
struct ESKernelDerivative {
  ESKernel phi;
  real beta, alpha, cut;
  static ESKernelDerivative of(const ESKernel& k) {
    const double b = k.beta();
    const auto slope = [b](double t) {
      const double s = std::sqrt(1 - t * t);
      return -b * t / s + 1 / t + t / (s * s);
    };
    // Scan from the centre: slope > 0 (rising), < 0 past the peak, > 0 again in the blow-up.
    const int n = 200000;
    double lo = 0, hi = 1;
    bool fell = false;
    bool found = false;
    for (int i = 1; i < n && !found; ++i) {
      const double t = double(i) / n, d = slope(t);
      if (!fell && d < 0) fell = true;
      if (fell && d > 0) {
        lo = double(i - 1) / n;
        hi = t;
        found = true;
      }
    }
    if (!found) lo = hi = 1 - 1.0 / n;  // no blow-up resolved: cut at the last sample
    for (int it = 0; it < 60 && hi > lo; ++it) {
      const double mid = 0.5 * (lo + hi);
      (slope(mid) < 0 ? lo : hi) = mid;
    }
    return {k, k.beta(), k.halfWidth(), real(0.5 * (lo + hi) * double(k.halfWidth()))};
  }
  SK_HD real operator()(real d) const {
    if (d >= cut || d <= -cut) return 0;
    const real t = d / alpha;
    return -phi(d) * beta * t / (alpha * sqrt(1 - t * t));
  }
};

// The dipole envelope Δ_D (Table I: same support and α as the monopole, its own β_D) and its
// per-axis derivatives (footnote 48: "a different kernel along different dimensions": ∂_x Δ_D =
// φ'_x φ_y φ_z, …).
struct DipoleKernel {
  TensorKernel<ESKernel> phi;
  ESKernelDerivative dx, dy, dz;
  static DipoleKernel of(const TensorKernel<ESKernel>& k) {
    return {k, ESKernelDerivative::of(k.x), ESKernelDerivative::of(k.y), ESKernelDerivative::of(k.z)};
  }
};

namespace detail {

// The x, y window of a particle at r (the P nodes nearest it, periodic) and its z window (the
// nodes with |z_k − r_z| < α, widened by one node each side against rounding in nodeIndex; the
// weights are computed from the actual distance, 0 outside the support). The one definition of
// the support that the monopole (S, J) and dipole (S_τ, J_Ω) operators and both paths share:
// column a and row b of the window by the accessors below.
struct ChebyshevWindow {
  int Px, Py, kFirst, kLast;
  int i0, j0, nx, ny;  // first column and row (not wrapped), grid size
  real ux, uy, hx, hy;  // particle in grid units, wrapped into [0, nx) × [0, ny); spacings
  SK_HD real dx(int a) const { return hx * (real(i0 + a) - ux); }  // node − particle distances
  SK_HD real dy(int b) const { return hy * (real(j0 + b) - uy); }
  SK_HD int column(int a) const { return Grid::wrap(i0 + a, nx); }
  SK_HD int rowOffset(int b) const { return Grid::wrap(j0 + b, ny) * nx; }
};
SK_INLINE ChebyshevWindow chebyshevWindow(const ChebyshevGrid& g, int Px, int Py, real alpha, Real3 r) {
  ChebyshevWindow w;
  w.hx = g.hx();
  w.hy = g.hy();
  w.nx = g.nx;
  w.ny = g.ny;
  real ux = r.x / w.hx, uy = r.y / w.hy;
  ux -= real(g.nx) * floor(ux / real(g.nx));
  uy -= real(g.ny) * floor(uy / real(g.ny));
  w.ux = ux;
  w.uy = uy;
  w.i0 = firstNode(ux, Px);
  w.j0 = firstNode(uy, Py);
  w.Px = Px;
  w.Py = Py;
  const int kFirst = int(floor(g.nodeIndex(r.z + alpha))) - 1;
  const int kLast = int(ceil(g.nodeIndex(r.z - alpha))) + 1;
  w.kFirst = kFirst < 0 ? 0 : kFirst;
  w.kLast = kLast > g.nz - 1 ? g.nz - 1 : kLast;
  return w;
}
// φ^W_z(z_k, r_z) = f(z − r_z) − [bottom] f(z − r_im) − [top] f(z − r_im,top) for f = φ or f = φ'
// (the exact z derivative of φ^W: the image terms of (9) keep their sign under ∂_z, header).
template <class F>
SK_INLINE real imagedZ(const ChebyshevGrid& g, const F& f, real z, real rz) {
  real v = f(z - rz);
  if (g.imageBottom) v -= f(z - (2 * g.z0 - rz));
  if (g.imageTop) v -= f(z - (2 * (g.z0 + g.H) - rz));
  return v;
}

// Visits the support of a particle at r: visit(node, weight, k) with weight = φ_x φ_y φ^W_z.
template <class Visit>
SK_INLINE void forEachChebyshevSupportNode(const ChebyshevGrid& g, const TensorKernel<ESKernel>& kernel, Real3 r,
                                           Visit&& visit) {
  const ChebyshevWindow win = chebyshevWindow(g, kernel.x.support(), kernel.y.support(), kernel.z.halfWidth(), r);
  real wx[maxKernelSupport], wy[maxKernelSupport];
  int col[maxKernelSupport], row[maxKernelSupport];
  for (int a = 0; a < win.Px; ++a) {
    wx[a] = kernel.x(win.dx(a));
    col[a] = win.column(a);
  }
  for (int b = 0; b < win.Py; ++b) {
    wy[b] = kernel.y(win.dy(b));
    row[b] = win.rowOffset(b);
  }
  for (int k = win.kFirst; k <= win.kLast; ++k) {
    const real wz = imagedZ(g, kernel.z, g.nodeZ[k], r.z);
    if (wz == 0) continue;
    const int plane = k * g.nx * g.ny;
    for (int b = 0; b < win.Py; ++b) {
      const real wyz = wz * wy[b];
      for (int a = 0; a < win.Px; ++a) visit(plane + row[b] + col[a], wyz * wx[a], k);
    }
  }
}

// Visits the support of a particle at r with the gradient G = ∇_x Δ^W_D(x_g − r) =
// (φ'_x φ_y φ^W_z, φ_x φ'_y φ^W_z, φ_x φ_y ∂_z φ^W_z): visit(node, G, k).
template <class Visit>
SK_INLINE void forEachChebyshevDipoleNode(const ChebyshevGrid& g, const DipoleKernel& kernel, Real3 r, Visit&& visit) {
  const ChebyshevWindow win =
      chebyshevWindow(g, kernel.phi.x.support(), kernel.phi.y.support(), kernel.phi.z.halfWidth(), r);
  real wx[maxKernelSupport], wy[maxKernelSupport], dx[maxKernelSupport], dy[maxKernelSupport];
  int col[maxKernelSupport], row[maxKernelSupport];
  for (int a = 0; a < win.Px; ++a) {
    wx[a] = kernel.phi.x(win.dx(a));
    dx[a] = kernel.dx(win.dx(a));
    col[a] = win.column(a);
  }
  for (int b = 0; b < win.Py; ++b) {
    wy[b] = kernel.phi.y(win.dy(b));
    dy[b] = kernel.dy(win.dy(b));
    row[b] = win.rowOffset(b);
  }
  for (int k = win.kFirst; k <= win.kLast; ++k) {
    const real z = g.nodeZ[k];
    const real wz = imagedZ(g, kernel.phi.z, z, r.z), dz = imagedZ(g, kernel.dz, z, r.z);
    if (wz == 0 && dz == 0) continue;
    const int plane = k * g.nx * g.ny;
    for (int b = 0; b < win.Py; ++b)
      for (int a = 0; a < win.Px; ++a)
        visit(plane + row[b] + col[a], Real3{dx[a] * wy[b] * wz, wx[a] * dy[b] * wz, wx[a] * wy[b] * dz}, k);
  }
}

struct ChebyshevSpread {
  ChebyshevGrid grid;
  TensorKernel<ESKernel> kernel;
  const Real3* positions;
  const Real3* values;
  real* out;  // 3 grids
  SK_HD void operator()(int p) const {
    const int stride = grid.points();
    const Real3 v = values[p];
    real* o = out;
    forEachChebyshevSupportNode(grid, kernel, positions[p], [&](int node, real w, int) {
      atomicAddTo(o + node, w * v.x);
      atomicAddTo(o + stride + node, w * v.y);
      atomicAddTo(o + 2 * stride + node, w * v.z);
    });
  }
};

struct ChebyshevInterpolate {
  ChebyshevGrid grid;
  TensorKernel<ESKernel> kernel;
  const real* in;  // 3 grids
  const Real3* positions;
  Real3* out;
  SK_HD void operator()(int p) const {
    const int stride = grid.points();
    const real* f = in;
    const real* cc = grid.weights;
    real sx = 0, sy = 0, sz = 0;
    forEachChebyshevSupportNode(grid, kernel, positions[p], [&](int node, real w, int k) {
      const real q = w * cc[k];
      sx += q * f[node];
      sy += q * f[stride + node];
      sz += q * f[2 * stride + node];
    });
    const real area = grid.hx() * grid.hy();
    out[p] = {area * sx, area * sy, area * sz};
  }
};

// S_τ: f_g += ½ ∇Δ^W_D × τ = ½ ∇ × (τ Δ^W_D), Eq. (7).
struct ChebyshevSpreadTorque {
  ChebyshevGrid grid;
  DipoleKernel kernel;
  const Real3* positions;
  const Real3* torques;
  real* out;  // 3 grids
  SK_HD void operator()(int p) const {
    const int stride = grid.points();
    const Real3 t = real(0.5) * torques[p];
    real* o = out;
    forEachChebyshevDipoleNode(grid, kernel, positions[p], [&](int node, Real3 G, int) {
      atomicAddTo(o + node, G.y * t.z - G.z * t.y);
      atomicAddTo(o + stride + node, G.z * t.x - G.x * t.z);
      atomicAddTo(o + 2 * stride + node, G.x * t.y - G.y * t.x);
    });
  }
};

// J_Ω: Ω = ½ hx hy Σ_g w_k u_g × ∇Δ^W_D, the quadrature of ½ ∫ u × ∇Δ_D dx = ½ ∫ (∇×u) Δ_D dx,
// Eq. (11) integrated by parts (Δ^W_D vanishes on the walls and never reaches an open boundary).
struct ChebyshevInterpolateRotation {
  ChebyshevGrid grid;
  DipoleKernel kernel;
  const real* in;  // 3 grids
  const Real3* positions;
  Real3* out;
  SK_HD void operator()(int p) const {
    const int stride = grid.points();
    const real* f = in;
    const real* cc = grid.weights;
    real sx = 0, sy = 0, sz = 0;
    forEachChebyshevDipoleNode(grid, kernel, positions[p], [&](int node, Real3 G, int k) {
      const real ux = f[node], uy = f[stride + node], uz = f[2 * stride + node], q = cc[k];
      sx += q * (uy * G.z - uz * G.y);
      sy += q * (uz * G.x - ux * G.z);
      sz += q * (ux * G.y - uy * G.x);
    });
    const real c = real(0.5) * grid.hx() * grid.hy();
    out[p] = {c * sx, c * sy, c * sz};
  }
};

#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
// ---- Warp per particle (CUDA; header). The launch helpers, fullWarp and the index stepping are
// those of the tuned path of utils/Spreading.h.

// What one lane holds for one node of a window axis: the kernel factor(s) there (φ, and φ' for
// the dipole, and the Clenshaw–Curtis weight w_k for J along z) and the node's storage offset
// along the axis (column, row · nx, plane · nx ny).
template <int N>
struct AxisFactors {
  real value[N];
  int offset;
};
template <int N>
__device__ __forceinline__ AxisFactors<N> shuffleFactors(const AxisFactors<N>& f, int source) {
  AxisFactors<N> s;
#pragma unroll
  for (int i = 0; i < N; ++i) s.value[i] = __shfl_sync(fullWarp, f.value[i], source);
  s.offset = __shfl_sync(fullWarp, f.offset, source);
  return s;
}

// Visits the window of one particle with the 32 lanes of a warp: visit(node, x, y, z) with the
// factors of the node's column, row and plane, for the points t = lane, lane + 32, … of each chunk
// of (up to) 32 planes, x fastest (t = a + Px (b + Py kk)). Lane a < Px holds column a
// (columnAt(a)), lane b < Py row b (rowAt(b)); in the chunk of planes k0 .. k0 + 31, lane l holds
// plane k0 + l (planeAt(k, z) fills z and returns whether the plane is visited: the portable skip
// rule). A chunk is trimmed to its first .. last visited plane (a window away from the walls begins
// and ends with two planes outside the support: the node at or beyond ±α and the widening; at a
// wall, the wall node has φ^W_z = 0), and the planes skipped inside it are masked. All 32 lanes must call it for the same window: the shuffles and the ballot use the full
// mask, so every lane runs the same chunks and steps (both depend only on the window and the
// ballot) and shuffles on each, past the end from a clamped plane; only visit() is skipped, so it
// must not shuffle itself.
template <int NXY, int NZ, class ColumnAt, class RowAt, class PlaneAt, class Visit>
__device__ __forceinline__ void forEachChebyshevPointWarp(const ChebyshevWindow& win, int lane, ColumnAt&& columnAt,
                                                          RowAt&& rowAt, PlaneAt&& planeAt, Visit&& visit) {
  static_assert(maxKernelSupport <= 32, "one lane per column and per row needs supports of at most 32");
  const int Px = win.Px, Py = win.Py;
  AxisFactors<NXY> column{}, row{};
  if (lane < Px) column = columnAt(lane);
  if (lane < Py) row = rowAt(lane);
  // (ii, jj, kk) = (column, row, plane within the chunk) of t (Spreading.h's WarpSupportCursor).
  const WarpSupportCursor start(Px, Py, lane);
  for (int k0 = win.kFirst; k0 <= win.kLast; k0 += 32) {
    AxisFactors<NZ> plane{};
    const int k = k0 + lane;
    const unsigned visited = __ballot_sync(fullWarp, k <= win.kLast && planeAt(k, plane));
    if (visited == 0) continue;  // the whole warp: the ballot is common
    const int first = __ffs(visited) - 1, count = 32 - __clz(visited) - first;
    const int total = Px * Py * count;
    WarpSupportCursor t = start;
    for (int base = 0; base < total; base += 32, t.advance()) {
      // Lanes past the end (t >= total) may have kk >= count: clamp so they read a real lane's value.
      const int l = first + min(t.kk, count - 1);
      const AxisFactors<NZ> z = shuffleFactors(plane, l);
      const AxisFactors<NXY> y = shuffleFactors(row, t.jj), x = shuffleFactors(column, t.ii);
      if (base + lane < total && ((visited >> l) & 1u)) visit(z.offset + y.offset + x.offset, x, y, z);
    }
  }
}

// The monopole support of forEachChebyshevSupportNode with one warp: visit(node, w, c), w = φ_x φ_y
// φ^W_z as there and c the plane's Clenshaw–Curtis weight w_k (Quadrature; else 1, not loaded).
template <bool Quadrature, class Visit>
__device__ __forceinline__ void forEachChebyshevSupportNodeWarp(const ChebyshevGrid& g,
                                                                const TensorKernel<ESKernel>& kernel, Real3 r,
                                                                int lane, Visit&& visit) {
  const ChebyshevWindow win = chebyshevWindow(g, kernel.x.support(), kernel.y.support(), kernel.z.halfWidth(), r);
  constexpr int NZ = Quadrature ? 2 : 1;  // φ^W_z (, w_k)
  const int planeSize = g.nx * g.ny;
  forEachChebyshevPointWarp<1, NZ>(
      win, lane, [&](int a) { return AxisFactors<1>{{kernel.x(win.dx(a))}, win.column(a)}; },
      [&](int b) { return AxisFactors<1>{{kernel.y(win.dy(b))}, win.rowOffset(b)}; },
      [&](int k, AxisFactors<NZ>& z) {
        z.value[0] = imagedZ(g, kernel.z, g.nodeZ[k], r.z);
        if constexpr (Quadrature) z.value[1] = g.weights[k];
        z.offset = k * planeSize;
        return z.value[0] != 0;
      },
      [&](int node, const AxisFactors<1>& x, const AxisFactors<1>& y, const AxisFactors<NZ>& z) {
        real c = 1;
        if constexpr (Quadrature) c = z.value[1];
        visit(node, z.value[0] * y.value[0] * x.value[0], c);
      });
}

// The dipole support of forEachChebyshevDipoleNode with one warp: visit(node, G, c), G = ∇Δ^W_D
// as there and c as above.
template <bool Quadrature, class Visit>
__device__ __forceinline__ void forEachChebyshevDipoleNodeWarp(const ChebyshevGrid& g, const DipoleKernel& kernel,
                                                               Real3 r, int lane, Visit&& visit) {
  const ChebyshevWindow win =
      chebyshevWindow(g, kernel.phi.x.support(), kernel.phi.y.support(), kernel.phi.z.halfWidth(), r);
  constexpr int NZ = Quadrature ? 3 : 2;  // φ^W_z, ∂_z φ^W_z (, w_k)
  const int planeSize = g.nx * g.ny;
  forEachChebyshevPointWarp<2, NZ>(
      win, lane,
      [&](int a) {
        const real d = win.dx(a);
        return AxisFactors<2>{{kernel.phi.x(d), kernel.dx(d)}, win.column(a)};
      },
      [&](int b) {
        const real d = win.dy(b);
        return AxisFactors<2>{{kernel.phi.y(d), kernel.dy(d)}, win.rowOffset(b)};
      },
      [&](int k, AxisFactors<NZ>& z) {
        const real zk = g.nodeZ[k];
        z.value[0] = imagedZ(g, kernel.phi.z, zk, r.z);
        z.value[1] = imagedZ(g, kernel.dz, zk, r.z);
        if constexpr (Quadrature) z.value[2] = g.weights[k];
        z.offset = k * planeSize;
        return z.value[0] != 0 || z.value[1] != 0;
      },
      [&](int node, const AxisFactors<2>& x, const AxisFactors<2>& y, const AxisFactors<NZ>& z) {
        const real wx = x.value[0], dx = x.value[1], wy = y.value[0], dy = y.value[1], wz = z.value[0],
                   dz = z.value[1];
        real c = 1;
        if constexpr (Quadrature) c = z.value[2];
        visit(node, Real3{dx * wy * wz, wx * dy * wz, wx * wy * dz}, c);
      });
}

static __global__ void __launch_bounds__(32 * tunedWarpsPerBlock)
    chebyshevSpreadWarpKernel(ChebyshevGrid grid, TensorKernel<ESKernel> kernel, const Real3* positions,
                              const Real3* values, real* out, int n) {
  const int p = tunedParticle(n);
  if (p < 0) return;  // the whole warp: its lanes share p
  const int lane = threadIdx.x & 31;
  const std::ptrdiff_t stride = grid.points();
  const Real3 v = values[p];
  forEachChebyshevSupportNodeWarp<false>(grid, kernel, positions[p], lane, [&](int node, real w, real) {
    atomicAdd(out + node, w * v.x);
    atomicAdd(out + stride + node, w * v.y);
    atomicAdd(out + 2 * stride + node, w * v.z);
  });
}

// The lanes' partial sums of one warp, summed into every lane.
__device__ __forceinline__ Real3 warpSum(Real3 s) {
  for (int offset = 16; offset > 0; offset >>= 1) {
    s.x += __shfl_xor_sync(fullWarp, s.x, offset);
    s.y += __shfl_xor_sync(fullWarp, s.y, offset);
    s.z += __shfl_xor_sync(fullWarp, s.z, offset);
  }
  return s;
}

static __global__ void __launch_bounds__(32 * tunedWarpsPerBlock)
    chebyshevInterpolateWarpKernel(ChebyshevGrid grid, TensorKernel<ESKernel> kernel, const real* in,
                                   const Real3* positions, Real3* out, int n) {
  const int p = tunedParticle(n);
  if (p < 0) return;  // the whole warp: its lanes share p
  const int lane = threadIdx.x & 31;
  const std::ptrdiff_t stride = grid.points();
  Real3 s{0, 0, 0};
  forEachChebyshevSupportNodeWarp<true>(grid, kernel, positions[p], lane, [&](int node, real w, real c) {
    const real q = w * c;
    s.x += q * in[node];
    s.y += q * in[stride + node];
    s.z += q * in[2 * stride + node];
  });
  s = warpSum(s);
  const real area = grid.hx() * grid.hy();
  if (lane == 0) out[p] = {area * s.x, area * s.y, area * s.z};
}

static __global__ void __launch_bounds__(32 * tunedWarpsPerBlock)
    chebyshevSpreadTorqueWarpKernel(ChebyshevGrid grid, DipoleKernel kernel, const Real3* positions,
                                    const Real3* torques, real* out, int n) {
  const int p = tunedParticle(n);
  if (p < 0) return;  // the whole warp: its lanes share p
  const int lane = threadIdx.x & 31;
  const std::ptrdiff_t stride = grid.points();
  const Real3 t = real(0.5) * torques[p];
  forEachChebyshevDipoleNodeWarp<false>(grid, kernel, positions[p], lane, [&](int node, Real3 G, real) {
    atomicAdd(out + node, G.y * t.z - G.z * t.y);
    atomicAdd(out + stride + node, G.z * t.x - G.x * t.z);
    atomicAdd(out + 2 * stride + node, G.x * t.y - G.y * t.x);
  });
}

static __global__ void __launch_bounds__(32 * tunedWarpsPerBlock)
    chebyshevInterpolateRotationWarpKernel(ChebyshevGrid grid, DipoleKernel kernel, const real* in,
                                           const Real3* positions, Real3* out, int n) {
  const int p = tunedParticle(n);
  if (p < 0) return;  // the whole warp: its lanes share p
  const int lane = threadIdx.x & 31;
  const std::ptrdiff_t stride = grid.points();
  Real3 s{0, 0, 0};
  forEachChebyshevDipoleNodeWarp<true>(grid, kernel, positions[p], lane, [&](int node, Real3 G, real q) {
    const real ux = in[node], uy = in[stride + node], uz = in[2 * stride + node];
    s.x += q * (uy * G.z - uz * G.y);
    s.y += q * (uz * G.x - ux * G.z);
    s.z += q * (ux * G.y - uy * G.x);
  });
  s = warpSum(s);
  const real c = real(0.5) * grid.hx() * grid.hy();
  if (lane == 0) out[p] = {c * s.x, c * s.y, c * s.z};
}

// Launches one of the warp kernels above over n > 0 particles (their last parameter is n).
template <class... Parameters, class... Arguments>
void launchWarpPerParticle(void (*kernel)(Parameters...), int n, const Stream& stream, Arguments... arguments) {
  kernel<<<tunedBlocks(n), 32 * tunedWarpsPerBlock, 0, static_cast<cudaStream_t>(stream.native())>>>(arguments..., n);
  SK_CUDA_CHECK_LAUNCH(chebyshev warp kernel);
}
#endif

}  // namespace detail

// The warp path on CUDA unless `algorithm` is portable; the portable path on the CPU (header).
// S: grid[c][g] += Σ_i values_i,c Φ^W(x_g − r_i) (three grids; zero them first).
inline void spreadChebyshev(const ChebyshevGrid& grid, const TensorKernel<ESKernel>& kernel, const Real3* positions,
                            const Real3* values, int n, real* gridValues, const Stream& stream = {},
                            SpreadingAlgorithm algorithm = SpreadingAlgorithm::automatic) {
  if (n <= 0) return;
#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
  if (detail::useTuned(algorithm)) {
    detail::launchWarpPerParticle(detail::chebyshevSpreadWarpKernel, n, stream, grid, kernel, positions, values,
                                  gridValues);
    return;
  }
#endif
  (void)algorithm;
  parallelFor(n, detail::ChebyshevSpread{grid, kernel, positions, values, gridValues}, stream);
}
// J: out_i,c = hx hy Σ_g w_k Φ^W(x_g − r_i) grid[c][g].
inline void interpolateChebyshev(const ChebyshevGrid& grid, const TensorKernel<ESKernel>& kernel,
                                 const real* gridValues, const Real3* positions, int n, Real3* out,
                                 const Stream& stream = {}, SpreadingAlgorithm algorithm = SpreadingAlgorithm::automatic) {
  if (n <= 0) return;
#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
  if (detail::useTuned(algorithm)) {
    detail::launchWarpPerParticle(detail::chebyshevInterpolateWarpKernel, n, stream, grid, kernel, gridValues, positions,
                                  out);
    return;
  }
#endif
  (void)algorithm;
  parallelFor(n, detail::ChebyshevInterpolate{grid, kernel, gridValues, positions, out}, stream);
}

// S_τ: grid[c][g] += ½ (∇Δ^W_D(x_g − r_i) × τ_i)_c (three grids, added to the force spread).
inline void spreadTorquesChebyshev(const ChebyshevGrid& grid, const DipoleKernel& kernel, const Real3* positions,
                                   const Real3* torques, int n, real* gridValues, const Stream& stream = {},
                                   SpreadingAlgorithm algorithm = SpreadingAlgorithm::automatic) {
  if (n <= 0) return;
#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
  if (detail::useTuned(algorithm)) {
    detail::launchWarpPerParticle(detail::chebyshevSpreadTorqueWarpKernel, n, stream, grid, kernel, positions, torques,
                                  gridValues);
    return;
  }
#endif
  (void)algorithm;
  parallelFor(n, detail::ChebyshevSpreadTorque{grid, kernel, positions, torques, gridValues}, stream);
}
// J_Ω: out_i = ½ hx hy Σ_g w_k grid[g] × ∇Δ^W_D(x_g − r_i)  (= S_τᵀ W: ⟨S_τ τ, u⟩ = τ·J_Ω u).
inline void interpolateRotationChebyshev(const ChebyshevGrid& grid, const DipoleKernel& kernel,
                                         const real* gridValues, const Real3* positions, int n, Real3* out,
                                         const Stream& stream = {},
                                         SpreadingAlgorithm algorithm = SpreadingAlgorithm::automatic) {
  if (n <= 0) return;
#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
  if (detail::useTuned(algorithm)) {
    detail::launchWarpPerParticle(detail::chebyshevInterpolateRotationWarpKernel, n, stream, grid, kernel, gridValues, positions, out);
    return;
  }
#endif
  (void)algorithm;
  parallelFor(n, detail::ChebyshevInterpolateRotation{grid, kernel, gridValues, positions, out}, stream);
}

}  // namespace stokesian
