#pragma once
// Spreading S (particles -> grid) and interpolation J (grid -> particles) with a compact separable
// kernel (utils/Kernels.h), the particle–grid transfers of the wave-space part of PSE (Fiore et al.,
// J. Chem. Phys. 146, 124116 (2017), Sec. II B 2: M_w = S† F⁻¹ B F S with S† = σ Sᵀ, σ the cell
// volume) and of FCM / DP-Stokes. Include only from .cu files (it launches work).
//
// Grid. A uniform periodic grid of nx × ny × nz nodes over the box's *fractional* coordinates
// s = Box::toFractional(r) (all three axes periodic): node (i, j, k) sits at s = (i/nx, j/ny, k/nz),
// i.e. at the Cartesian point r = i a1/nx + j a2/ny + k a3/nz of the (Lees–Edwards) lattice
// a1 = (Lx,0,0), a2 = (γLy,Ly,0), a3 = (0,0,Lz) (core/Box.h). Along a row (j, k fixed) nodes are
// spaced hx = Lx/nx in Cartesian x, offset by γ hy j; rows are hy = Ly/ny apart in y and planes hz =
// Lz/nz in z, so every node has the cell volume h³ = hx hy hz = V/(nx ny nz) for any strain. The
// grid is periodic with the lattice: node (i + nx, j, k) is node (i, j, k) and so on, so a sheared
// grid needs no special wrap. Values are stored x fastest: node (i, j, k) at i + nx (j + ny k), the
// order of utils/FFT.h. A vector field is three separate real grids one after the other, component
// c at offset c·points(): the contiguous batch-of-3 layout an FFTPlan (R2C, batch = 3) transforms
// directly. A Grid copies the Box: rebuild it (cheap) when the strain changes.
//
// Kernel on the grid, sheared or not. Φ(x_g - x_i) = φ_x(d_x) φ_y(d_y) φ_z(d_z) with d = x_g - x_i the
// *Cartesian* displacement (the image of node g nearest in the window sense below). With the grid
// coordinates u = s·n of the particle (node (i,j,k) at u = (i,j,k)):
//     d_z = hz (k - u_z),   d_y = hy (j - u_y),   d_x = hx (i - c_j),  c_j = u_x - (γ hy/hx)(j - u_y),
// c_j being the row-j grid coordinate of the point with the particle's Cartesian x. The support is
// P_z planes k in (u_z - P_z/2, u_z + P_z/2], P_y rows j in (u_y - P_y/2, u_y + P_y/2] and in each row
// the P_x nodes i in (c_j - P_x/2, c_j + P_x/2]: P_x P_y P_z grid points, a block in grid indices
// whose rows shift with j when γ ≠ 0 (a sheared block). Equivalently: a node is in the support iff
// every Cartesian component d_a lies in (-P_a h_a/2, P_a h_a/2]. Why this choice:
//  (1) The kernel is the same Cartesian function of d in sheared and orthorhombic boxes. The FFT of
//      the grid over its indices samples the continuous transform at K = 2π Σ_a k_a b_a, the
//      reciprocal vectors of the *sheared* lattice (a_a · b_b = δ_ab), so the Spectral Ewald split
//      needs the spread Gaussian's transform exp(-σ²|K|²/2) there: that holds exactly when the Gaussian
//      is the isotropic exp(-|d|²/2σ²)/(2πσ²)^{3/2} in Cartesian distance, which the product of
//      Cartesian factors is. (The PSE paper itself treats only cubic boxes; this is the sheared-box
//      extension the Lees–Edwards lattice of core/Box.h requires.) The ES kernel stays the tensor
//      product of DP-Stokes Eq. (53).
//  (2) The truncation — what the window leaves out — is identical to the unsheared case
//      (|d_a| ≤ P_a h_a/2 on every axis), so the kernels' error bounds hold unchanged; an unshifted
//      index block would cut the kernel at the sheared faces instead, at a Cartesian half-width
//      reduced by 1/√(1+γ²) in the worst direction.
//  (3) Rows stay uniform in Cartesian x, so the weights stay separable row by row:
//      P_x P_y + P_y + P_z kernel evaluations per particle, not P_x P_y P_z (the portable path; the
//      tuned one trades that for keeping nothing in shared memory, see Algorithms).
// For P even the window is the P nodes nearest the particle; for P odd it is centred on the
// nearest node. Supports must not exceed the grid (P_a ≤ n_a), so no node is visited twice.
//
// Operations (n particles at `positions`, Cartesian; they need not be wrapped):
//   S  spread:       grid[c][g] += Σ_i v_i,c Φ(x_g - x_i)          (adds: zero the grid first)
//   J  interpolate:  out_i,c     = h³ Σ_g Φ(x_g - x_i) grid[c][g]  (overwrites out)
// with the inner products
//   ⟨f, g⟩_grid = h³ Σ_c Σ_g f[c][g] g[c][g]      (the quadrature of ∫ f·g dV),
//   ⟨u, w⟩      = Σ_i u_i · w_i                  (particle space),
// J is the exact adjoint of S: ⟨S u, f⟩_grid = ⟨u, J f⟩ for all u and f (to rounding), i.e.
// J = h³ Sᵀ, the paper's S† = σ Sᵀ. Consequently J S is symmetric positive semi-definite, and for
// a single particle (J S)_ii = h³ Σ_g Φ² ≈ ∫ Φ² d³r = TensorKernel::integralOfSquare(). Scalar
// (n reals) and vector (n Real3, three grids) values are supported.
//
// Algorithms. SpreadingAlgorithm::portable: one thread per particle over its whole support
// (parallelFor), spreading with atomicAddTo, interpolating without atomics. ::tuned (CUDA only):
// one warp per particle, 8 particles per block, no shared memory and no barrier. Lane l computes
// plane l's φ_z and wrapped offset and row l's φ_y, centre c_j, first node and offsets in its own
// registers; the warp then splits the P_x P_y P_z support, x fastest so that neighbouring lanes
// touch neighbouring nodes (coalesced atomics), each lane fetching its point's row and plane
// values by warp shuffles and evaluating φ_x itself (P_x P_y P_z + P_y + P_z kernel evaluations, the
// price of keeping nothing in shared memory); interpolation reduces the lanes' partial sums by
// shuffles. It replaces the block-per-particle scheme of the UAMMD IBM / cuFINUFFT spreaders and of
// PSE (Sec. III), whose 10⁶ blocks (at 10⁶ particles), each filling shared memory behind a
// __syncthreads, made it bound by per-block overhead: J (no atomics) took 2.4 ms, as long as vector
// S (P = 6, 3 components, 252³ nodes; on an H200, and on an H100 with the particles in cell order).
// On that H100 the warp path takes J from 2.39 to 0.95 ms and scalar S from 1.83 to 0.87 ms; vector
// S stays at 2.5 ms, bound by the throughput of its 6.5·10⁸ global atomic adds (the same kernel
// without the atomics takes 0.8 ms). ::tiled (CUDA, S only) therefore sums the particles of each
// 8³-node tile (sorted by tile each call) in shared memory first and adds the tile's
// (8 + P − 1)³ box to the grid with coalesced atomics: the cuFINUFFT "SM" method (Shih et al.,
// IEEE IPDPSW 2021, Sec. III B), with the warp-per-particle loop inside the tile. It needs a
// SpreadingWorkspace from the caller, an unsheared grid and a box within 48 KB of shared memory
// (P ≤ 8 for three float components); otherwise it runs tuned. ::automatic picks tiled (where it
// applies) and tuned on CUDA and portable on the CPU, where tuned and tiled also run the portable
// path. Either way the result is the same up to the order of
// floating-point additions (atomics make spreading's order, hence its last bits, non-deterministic
// on both backends). Work is queued on `stream` (CUDA) or done on return (CPU); pointers are device
// pointers (DeviceBuffer::data()).
//
// Extension point (DP-Stokes). A non-uniform z axis (Chebyshev nodes between walls, with images)
// replaces only the per-axis window of z (detail::firstNode / the d_z formula) and the quadrature
// weight of interpolation (h³ → hx hy w_k); the row/plane structure and the kernels stay as they are.
#include <cstddef>

#include "core/Box.h"
#include "utils/Algorithms.h"
#include "utils/Atomic.h"
#include "utils/Backend.h"
#include "utils/Buffer.h"
#include "utils/Error.h"
#include "utils/Kernels.h"
#include "utils/Launch.h"
#include "utils/Stream.h"
#include "utils/Vector.h"

#if STOKESIAN_BACKEND_CUDA
#include "utils/CudaCheck.h"
#endif

namespace stokesian {

class Grid {
 public:
  // box: periodic along x, y and z (sheared or not); size: nodes per axis, all positive.
  Grid(const Box& box, Int3 size) : box_(box), n_(size) {
    require(size.x > 0, "Grid: size nx = ", size.x, " must be positive");
    require(size.y > 0, "Grid: size ny = ", size.y, " must be positive");
    require(size.z > 0, "Grid: size nz = ", size.z, " must be positive");
    require(double(size.x) * size.y * size.z < 2147483647.0, "Grid: ", size.x, " x ", size.y, " x ", size.z,
            " nodes exceed the int index range");
    require(box.isPeriodic(0) && box.isPeriodic(1) && box.isPeriodic(2),
            "Grid: the box must be periodic along x, y and z, got ", box.describe());
    const Real3 L = box.lengths();
    h_ = {L.x / size.x, L.y / size.y, L.z / size.z};
    shear_ = box.strain() * h_.y / h_.x;
  }

  SK_HD const Box& box() const { return box_; }
  SK_HD Int3 size() const { return n_; }
  SK_HD int points() const { return n_.x * n_.y * n_.z; }
  // Cartesian node spacings: hx along a row, hy between rows, hz between planes.
  SK_HD Real3 spacing() const { return h_; }
  // h³ = hx hy hz = V / points(): the quadrature weight of one node.
  SK_HD real cellVolume() const { return h_.x * h_.y * h_.z; }
  // γ hy / hx: how far (in x nodes) a row's Cartesian origin moves per row.
  SK_HD real shear() const { return shear_; }

  // Continuous grid coordinates u = s·n of a position, wrapped into [0, n) (node (i,j,k) at u = (i,j,k)).
  SK_HD Real3 gridCoordinates(Real3 r) const {
    Real3 s = box_.toFractional(r);
    s.x -= floor(s.x);
    s.y -= floor(s.y);
    s.z -= floor(s.z);
    return {s.x * n_.x, s.y * n_.y, s.z * n_.z};
  }
  // The node (i, j, k) with u in [i, i+1) × [j, j+1) × [k, k+1).
  SK_HD Int3 cellOf(Real3 r) const {
    const Real3 u = gridCoordinates(r);
    return {wrap(int(floor(u.x)), n_.x), wrap(int(floor(u.y)), n_.y), wrap(int(floor(u.z)), n_.z)};
  }
  // i mod n in [0, n) for any int i.
  SK_HD static int wrap(int i, int n) {
    const int m = i % n;
    return m < 0 ? m + n : m;
  }
  // Storage index of node (i, j, k), indices taken periodically.
  SK_HD int linearIndex(int i, int j, int k) const {
    return wrap(i, n_.x) + n_.x * (wrap(j, n_.y) + n_.y * wrap(k, n_.z));
  }
  // Cartesian position i a1/nx + j a2/ny + k a3/nz of node (i, j, k) (no wrapping).
  SK_HD Real3 nodePosition(int i, int j, int k) const {
    return box_.fromFractional({real(i) / n_.x, real(j) / n_.y, real(k) / n_.z});
  }

 private:
  Box box_;
  Int3 n_;
  Real3 h_;
  real shear_;
};

// The ES kernel with support P on every axis and half-width α_a = P h_a/2 following each axis'
// spacing (shape β the same on all axes, or per axis).
inline TensorKernel<ESKernel> esKernel(const Grid& grid, int support, real beta) {
  const Real3 h = grid.spacing();
  return {ESKernel(support, beta, h.x), ESKernel(support, beta, h.y), ESKernel(support, beta, h.z)};
}
inline TensorKernel<ESKernel> esKernel(const Grid& grid, Int3 support, Real3 beta) {
  const Real3 h = grid.spacing();
  return {ESKernel(support.x, beta.x, h.x), ESKernel(support.y, beta.y, h.y), ESKernel(support.z, beta.z, h.z)};
}

enum class SpreadingAlgorithm {
  automatic,  // CUDA: tiled where it applies, else tuned; CPU: portable
  portable,   // one thread per particle (both backends)
  tuned,      // CUDA: one warp per particle, weights exchanged by shuffles; CPU: the portable path
  tiled       // CUDA: S through shared-memory tiles where it applies (see Algorithms), else tuned;
              // J as tuned; CPU: the portable path
};

// Scratch of the tiled S (CUDA): the particles' tile keys, their order sorted by tile and each
// tile's first entry. Owned by the caller (a solver keeps one across calls, so that nothing is
// allocated per call after the first); spread without one never takes the tiled path.
struct SpreadingWorkspace {
  DeviceBuffer<int> tileOfParticle, order, tileStart;
};

namespace detail {

// First node of the P-point window (centre - P/2, centre + P/2] (grid-coordinate units).
SK_INLINE int firstNode(real centre, int P) { return int(floor(centre - real(0.5) * real(P))) + 1; }

// Host-side checks shared by spread and interpolate.
template <class K>
void checkSpreading(const char* who, const Grid& grid, const TensorKernel<K>& kernel, int n,
                    const void* particles, const void* gridValues, const void* positions) {
  const Int3 size = grid.size();
  require(kernel.x.support() <= size.x, who, ": kernel support Px = ", kernel.x.support(),
          " exceeds the grid size nx = ", size.x);
  require(kernel.y.support() <= size.y, who, ": kernel support Py = ", kernel.y.support(),
          " exceeds the grid size ny = ", size.y);
  require(kernel.z.support() <= size.z, who, ": kernel support Pz = ", kernel.z.support(),
          " exceeds the grid size nz = ", size.z);
  require(n >= 0, who, ": particle count n = ", n, " must not be negative");
  require(n == 0 || (particles && positions), who, ": null particle array for n = ", n);
  require(gridValues != nullptr, who, ": null grid array");
}

// Visits the support of a particle at r: visit(node, weight) for each grid node of the sheared
// P×P×P block (rows of P nodes whose x-window follows the shear, see the header comment), with
// weight = φ_x(d_x) φ_y(d_y) φ_z(d_z). The one definition of the support that S and J share.
template <class K, class Visit>
SK_INLINE void forEachSupportNode(const Grid& grid, const TensorKernel<K>& kernel, Real3 r, Visit&& visit) {
  const Int3 n = grid.size();
  const Real3 h = grid.spacing(), u = grid.gridCoordinates(r);
  const int Px = kernel.x.support(), Py = kernel.y.support(), Pz = kernel.z.support();
  real wz[maxKernelSupport];
  int plane[maxKernelSupport];
  const int k0 = firstNode(u.z, Pz), j0 = firstNode(u.y, Py);
  for (int kk = 0; kk < Pz; ++kk) {
    wz[kk] = kernel.z(h.z * (real(k0 + kk) - u.z));
    plane[kk] = Grid::wrap(k0 + kk, n.z) * n.x * n.y;
  }
  real wx[maxKernelSupport];
  for (int jj = 0; jj < Py; ++jj) {
    const real dj = real(j0 + jj) - u.y, wy = kernel.y(h.y * dj), cx = u.x - grid.shear() * dj;
    const int i0 = firstNode(cx, Px), i0w = Grid::wrap(i0, n.x), row = Grid::wrap(j0 + jj, n.y) * n.x;
    for (int ii = 0; ii < Px; ++ii) wx[ii] = wy * kernel.x(h.x * (real(i0 + ii) - cx));
    for (int kk = 0; kk < Pz; ++kk)
      for (int ii = 0; ii < Px; ++ii) {
        int iw = i0w + ii;
        if (iw >= n.x) iw -= n.x;
        visit(plane[kk] + row + iw, wz[kk] * wx[ii]);
      }
  }
}

// Portable S: one thread per particle. C = 1 (scalar) or 3 (vector) components.
template <class K, int C>
struct PortableSpread {
  Grid grid;
  TensorKernel<K> kernel;
  const Real3* positions;
  const real* values;  // n × C
  real* out;           // C grids of grid.points()

  SK_HD void operator()(int p) const {
    const std::ptrdiff_t stride = grid.points();
    real v[C];
    for (int c = 0; c < C; ++c) v[c] = values[C * p + c];
    real* grids = out;
    forEachSupportNode(grid, kernel, positions[p], [&](int node, real w) {
      for (int c = 0; c < C; ++c) atomicAddTo(grids + c * stride + node, w * v[c]);
    });
  }
};

// Portable J: one thread per particle, no atomics.
template <class K, int C>
struct PortableInterpolate {
  Grid grid;
  TensorKernel<K> kernel;
  const Real3* positions;
  const real* in;  // C grids of grid.points()
  real* out;       // n × C

  SK_HD void operator()(int p) const {
    const std::ptrdiff_t stride = grid.points();
    real sum[C];
    for (int c = 0; c < C; ++c) sum[c] = 0;
    const real* grids = in;
    forEachSupportNode(grid, kernel, positions[p], [&](int node, real w) {
      for (int c = 0; c < C; ++c) sum[c] += w * grids[c * stride + node];
    });
    const real volume = grid.cellVolume();
    for (int c = 0; c < C; ++c) out[C * p + c] = volume * sum[c];
  }
};

#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
// Tuned CUDA path: one warp per particle, several particles per block, no shared memory.
constexpr int tunedWarpsPerBlock = 8;
constexpr unsigned fullWarp = 0xffffffffu;

// Lane `lane`'s point (ii, jj, kk) of a warp's sweep over a Px × Py × Pz support block, x fastest:
// at step s the lane holds t = 32 s + lane = ii + Px (jj + Py kk). advance() moves all three by
// 32 points as a mixed-radix addition (32 = rowStep rows + nodeStep nodes, rowStep = planeStep
// planes + rowInPlaneStep rows): Px and Py are runtime values, and two integer divisions per point
// would cost as much as the rest of the index math. Past the end kk may exceed Pz − 1.
struct WarpSupportCursor {
  int ii, jj, kk;
  int Px, Py, nodeStep, rowInPlaneStep, planeStep;
  __device__ __forceinline__ WarpSupportCursor(int px, int py, int lane)
      : ii(lane % px), jj((lane / px) % py), kk(lane / (px * py)), Px(px), Py(py) {
    const int rowStep = 32 / px;
    nodeStep = 32 - rowStep * px;
    planeStep = rowStep / py;
    rowInPlaneStep = rowStep - planeStep * py;
  }
  __device__ __forceinline__ void advance() {
    ii += nodeStep;
    jj += rowInPlaneStep;
    kk += planeStep;
    if (ii >= Px) {
      ii -= Px;
      ++jj;
    }
    if (jj >= Py) {
      jj -= Py;
      ++kk;
    }
  }
};

// Visits the support of the particle at r with the 32 lanes of one warp: visit(node, weight) for the
// points t = lane, lane + 32, ... of the P_x P_y P_z block, x fastest (t = ii + P_x (jj + P_y kk)),
// so that neighbouring lanes touch neighbouring nodes of a row (coalesced accesses). The support,
// the wrap rules and the weights are those of forEachSupportNode, computed by the same expressions
// in the same order, so S and J differ from the portable path only in the order of summation.
// Lane l holds plane l (l < P_z) and row l (l < P_y) in registers; the other lanes fetch them by
// shuffles (supports are at most maxKernelSupport = 32 per axis: one lane per row/plane suffices).
// All 32 lanes must call it with the same r: the shuffles use the full mask, so every lane runs the
// same number of steps and shuffles on each; only visit() is skipped past the end of the support
// (so visit() itself must not shuffle).
template <class K, class Visit>
__device__ __forceinline__ void forEachSupportNodeWarp(const Grid& grid, const TensorKernel<K>& kernel, Real3 r,
                                                       int lane, Visit&& visit) {
  static_assert(maxKernelSupport <= 32, "one lane per row and per plane needs supports of at most 32");
  const Int3 n = grid.size();
  const Real3 h = grid.spacing(), u = grid.gridCoordinates(r);
  const int Px = kernel.x.support(), Py = kernel.y.support(), Pz = kernel.z.support();
  const int k0 = firstNode(u.z, Pz), j0 = firstNode(u.y, Py);
  real planeWeight = 0, rowWeight = 0, rowCentre = 0;  // φ_z(d_z) of plane l; φ_y(d_y), c_j of row l
  int planeOffset = 0, rowFirst = 0, rowFirstWrapped = 0, rowOffset = 0;
  if (lane < Pz) {
    planeWeight = kernel.z(h.z * (real(k0 + lane) - u.z));
    planeOffset = Grid::wrap(k0 + lane, n.z) * n.x * n.y;
  }
  if (lane < Py) {
    const real dj = real(j0 + lane) - u.y;
    rowWeight = kernel.y(h.y * dj);
    rowCentre = u.x - grid.shear() * dj;
    rowFirst = firstNode(rowCentre, Px);
    rowFirstWrapped = Grid::wrap(rowFirst, n.x);
    rowOffset = Grid::wrap(j0 + lane, n.y) * n.x;
  }
  const int total = Px * Py * Pz;
  WarpSupportCursor t(Px, Py, lane);
  for (int base = 0; base < total; base += 32, t.advance()) {
    // Lanes past the end (t >= total) may have kk >= P_z: clamp so they read a real lane's value.
    const int plane = min(t.kk, Pz - 1);
    const real wz = __shfl_sync(fullWarp, planeWeight, plane);
    const int zOffset = __shfl_sync(fullWarp, planeOffset, plane);
    const real wy = __shfl_sync(fullWarp, rowWeight, t.jj);
    const real cx = __shfl_sync(fullWarp, rowCentre, t.jj);
    const int i0 = __shfl_sync(fullWarp, rowFirst, t.jj);
    const int i0w = __shfl_sync(fullWarp, rowFirstWrapped, t.jj);
    const int yOffset = __shfl_sync(fullWarp, rowOffset, t.jj);
    if (base + lane < total) {
      int iw = i0w + t.ii;
      if (iw >= n.x) iw -= n.x;
      visit(zOffset + yOffset + iw, wz * (wy * kernel.x(h.x * (real(i0 + t.ii) - cx))), t.ii, t.jj, t.kk);
    }
  }
}

// The particle of this warp: blockIdx.x · tunedWarpsPerBlock + warp, or -1 past the end (unsigned
// arithmetic: the last block's index may pass INT_MAX for n near it). All lanes of a warp agree.
__device__ __forceinline__ int tunedParticle(int n) {
  const unsigned p = blockIdx.x * unsigned(tunedWarpsPerBlock) + (threadIdx.x >> 5);
  return p < unsigned(n) ? int(p) : -1;
}
inline int tunedBlocks(int n) { return (n - 1) / tunedWarpsPerBlock + 1; }  // n > 0; no overflow

template <class K, int C>
__global__ void __launch_bounds__(32 * tunedWarpsPerBlock)
    spreadTunedKernel(Grid grid, TensorKernel<K> kernel, const Real3* positions, const real* values, real* out,
                      int n) {
  const int p = tunedParticle(n);
  if (p < 0) return;  // the whole warp: its lanes share p
  const int lane = threadIdx.x & 31;
  real v[C];
  for (int c = 0; c < C; ++c) v[c] = values[C * std::ptrdiff_t(p) + c];
  const std::ptrdiff_t stride = grid.points();
  forEachSupportNodeWarp(grid, kernel, positions[p], lane, [&](int node, real w, int, int, int) {
    for (int c = 0; c < C; ++c) atomicAdd(out + c * stride + node, w * v[c]);
  });
}

template <class K, int C>
__global__ void __launch_bounds__(32 * tunedWarpsPerBlock)
    interpolateTunedKernel(Grid grid, TensorKernel<K> kernel, const Real3* positions, const real* in, real* out,
                           int n) {
  const int p = tunedParticle(n);
  if (p < 0) return;  // the whole warp: its lanes share p
  const int lane = threadIdx.x & 31;
  const std::ptrdiff_t stride = grid.points();
  real sum[C];
  for (int c = 0; c < C; ++c) sum[c] = 0;
  forEachSupportNodeWarp(grid, kernel, positions[p], lane, [&](int node, real w, int, int, int) {
    for (int c = 0; c < C; ++c) sum[c] += w * in[c * stride + node];
  });
  for (int c = 0; c < C; ++c)
    for (int offset = 16; offset > 0; offset >>= 1) sum[c] += __shfl_xor_sync(fullWarp, sum[c], offset);
  if (lane == 0)
    for (int c = 0; c < C; ++c) out[C * std::ptrdiff_t(p) + c] = grid.cellVolume() * sum[c];
}

// Tiled S. The grid is cut into tiles of spreadTile³ nodes (the last ones along an axis may be
// smaller); a particle belongs to the tile of its window's first node (i0, j0, k0), wrapped, so its
// whole support lies in the tile's (spreadTile + P − 1)³ box. One block per tile sums its
// particles (one warp each, forEachSupportNodeWarp) into that box in shared memory, then adds the
// box to the grid: a row of the box is contiguous in the grid, so these global atomics are
// coalesced, and there are ((8 + P − 1)/8)³ ≈ 4.3 per node (P = 6) instead of one per particle per
// support point (7.2 at φ = 0.4, 10⁶ particles, 252³ nodes). Only for unsheared grids (a sheared
// support moves along x with the row) whose box fits tiledSharedLimit; otherwise the tuned path.
constexpr int spreadTile = 8;
constexpr std::size_t tiledSharedLimit = 48 * 1024;  // the default dynamic shared memory per block

inline Int3 tileCounts(const Grid& grid) {
  const Int3 n = grid.size();
  return {(n.x + spreadTile - 1) / spreadTile, (n.y + spreadTile - 1) / spreadTile,
          (n.z + spreadTile - 1) / spreadTile};
}
template <class K>
SK_INLINE Int3 tileBox(const TensorKernel<K>& kernel) {
  return {spreadTile + kernel.x.support() - 1, spreadTile + kernel.y.support() - 1, spreadTile + kernel.z.support() - 1};
}
template <class K, int C>
std::size_t tiledSharedBytes(const TensorKernel<K>& kernel) {
  const Int3 b = tileBox(kernel);
  return std::size_t(b.x) * b.y * b.z * C * sizeof(real);
}

// Wrapped first node of the window along each axis (unsheared grid).
template <class K>
SK_INLINE Int3 firstNodes(const Grid& grid, const TensorKernel<K>& kernel, Real3 r) {
  const Int3 n = grid.size();
  const Real3 u = grid.gridCoordinates(r);
  return {Grid::wrap(firstNode(u.x, kernel.x.support()), n.x), Grid::wrap(firstNode(u.y, kernel.y.support()), n.y),
          Grid::wrap(firstNode(u.z, kernel.z.support()), n.z)};
}

template <class K>
struct TileKeys {
  Grid grid;
  TensorKernel<K> kernel;
  const Real3* positions;
  Int3 tiles;
  int* tileOfParticle;
  int* order;
  SK_HD void operator()(int p) const {
    const Int3 f = firstNodes(grid, kernel, positions[p]);
    tileOfParticle[p] = f.x / spreadTile + tiles.x * (f.y / spreadTile + tiles.y * (f.z / spreadTile));
    order[p] = p;
  }
};
// tileStart[t] = the first sorted entry with key ≥ t (t = 0 .. tiles), by binary search.
struct TileStarts {
  const int* sortedKeys;
  int n;
  int* tileStart;
  SK_HD void operator()(int t) const {
    int lo = 0, hi = n;
    while (lo < hi) {
      const int mid = lo + (hi - lo) / 2;
      if (sortedKeys[mid] < t) lo = mid + 1; else hi = mid;
    }
    tileStart[t] = lo;
  }
};

template <class K, int C>
__global__ void __launch_bounds__(32 * tunedWarpsPerBlock)
    spreadTiledKernel(Grid grid, TensorKernel<K> kernel, const Real3* positions, const real* values,
                      const int* order, const int* tileStart, Int3 tiles, real* out) {
  extern __shared__ __align__(16) unsigned char tiledShared[];
  real* box = reinterpret_cast<real*>(tiledShared);
  const int tile = blockIdx.x, first = tileStart[tile], last = tileStart[tile + 1];
  if (first == last) return;  // the whole block
  const Int3 n = grid.size(), b = tileBox(kernel);
  const int volume = b.x * b.y * b.z;
  for (int i = threadIdx.x; i < C * volume; i += blockDim.x) box[i] = 0;
  __syncthreads();
  const int x0 = (tile % tiles.x) * spreadTile, y0 = (tile / tiles.x % tiles.y) * spreadTile,
            z0 = (tile / (tiles.x * tiles.y)) * spreadTile;
  const int lane = threadIdx.x & 31;
  for (int q = first + int(threadIdx.x >> 5); q < last; q += tunedWarpsPerBlock) {  // the warp's particles
    const int p = order[q];
    const Real3 r = positions[p];
    const Int3 f = firstNodes(grid, kernel, r);
    const int ox = f.x - x0, oy = f.y - y0, oz = f.z - z0;  // in [0, spreadTile)
    real v[C];
    for (int c = 0; c < C; ++c) v[c] = values[C * std::ptrdiff_t(p) + c];
    forEachSupportNodeWarp(grid, kernel, r, lane, [&](int, real w, int ii, int jj, int kk) {
      const int local = (ox + ii) + b.x * ((oy + jj) + b.y * (oz + kk));
      for (int c = 0; c < C; ++c) atomicAdd(box + c * volume + local, w * v[c]);
    });
  }
  __syncthreads();
  const std::ptrdiff_t stride = grid.points();
  for (int i = threadIdx.x; i < volume; i += blockDim.x) {
    const int a = i % b.x, row = i / b.x, bj = row % b.y, bk = row / b.y;
    int gx = x0 + a, gy = y0 + bj, gz = z0 + bk;  // past the grid's end only by the box's overhang
    gx = gx >= n.x ? Grid::wrap(gx, n.x) : gx;
    gy = gy >= n.y ? Grid::wrap(gy, n.y) : gy;
    gz = gz >= n.z ? Grid::wrap(gz, n.z) : gz;
    const std::ptrdiff_t node = gx + std::ptrdiff_t(n.x) * (gy + std::ptrdiff_t(n.y) * gz);
    for (int c = 0; c < C; ++c) {
      const real sum = box[c * volume + i];
      if (sum != 0) atomicAdd(out + c * stride + node, sum);  // halo nodes no particle reached: none
    }
  }
}

template <class K, int C>
bool tiledApplies(SpreadingAlgorithm algorithm, const Grid& grid, const TensorKernel<K>& kernel,
                  const SpreadingWorkspace* workspace) {
  return (algorithm == SpreadingAlgorithm::automatic || algorithm == SpreadingAlgorithm::tiled) && workspace &&
         grid.shear() == 0 && tiledSharedBytes<K, C>(kernel) <= tiledSharedLimit;
}

template <class K, int C>
void spreadTiled(const Grid& grid, const TensorKernel<K>& kernel, const Real3* positions, const real* values, int n,
                 real* gridValues, const Stream& stream, SpreadingWorkspace& w) {
  const Int3 tiles = tileCounts(grid);
  const int tileCount = tiles.x * tiles.y * tiles.z;
  if (w.tileOfParticle.size() < std::size_t(n)) {
    w.tileOfParticle.resize(n);
    w.order.resize(n);
  }
  if (w.tileStart.size() < std::size_t(tileCount) + 1) w.tileStart.resize(std::size_t(tileCount) + 1);
  parallelFor(n, TileKeys<K>{grid, kernel, positions, tiles, w.tileOfParticle.data(), w.order.data()}, stream);
  algorithms::sortByKey(w.tileOfParticle.data(), w.order.data(), n, stream);
  parallelFor(tileCount + 1, TileStarts{w.tileOfParticle.data(), n, w.tileStart.data()}, stream);
  spreadTiledKernel<K, C><<<tileCount, 32 * tunedWarpsPerBlock, tiledSharedBytes<K, C>(kernel),
                            static_cast<cudaStream_t>(stream.native())>>>(grid, kernel, positions, values,
                                                                           w.order.data(), w.tileStart.data(), tiles,
                                                                           gridValues);
  SK_CUDA_CHECK_LAUNCH(spreadTiledKernel);
}
#endif

inline bool useTuned(SpreadingAlgorithm algorithm) {
#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
  return algorithm != SpreadingAlgorithm::portable;
#else
  (void)algorithm;
  return false;
#endif
}

template <int C, class K>
void spreadImpl(const Grid& grid, const TensorKernel<K>& kernel, const Real3* positions, const real* values, int n,
                real* gridValues, const Stream& stream, SpreadingAlgorithm algorithm, SpreadingWorkspace* workspace) {
  checkSpreading("spread", grid, kernel, n, values, gridValues, positions);
  if (n == 0) return;
#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
  if (tiledApplies<K, C>(algorithm, grid, kernel, workspace)) {
    spreadTiled<K, C>(grid, kernel, positions, values, n, gridValues, stream, *workspace);
    return;
  }
  if (useTuned(algorithm)) {
    spreadTunedKernel<K, C><<<tunedBlocks(n), 32 * tunedWarpsPerBlock, 0,
                              static_cast<cudaStream_t>(stream.native())>>>(grid, kernel, positions, values,
                                                                             gridValues, n);
    SK_CUDA_CHECK_LAUNCH(spreadTunedKernel);
    return;
  }
#endif
  (void)algorithm;
  (void)workspace;
  parallelFor(n, PortableSpread<K, C>{grid, kernel, positions, values, gridValues}, stream);
}

template <int C, class K>
void interpolateImpl(const Grid& grid, const TensorKernel<K>& kernel, const real* gridValues,
                     const Real3* positions, int n, real* out, const Stream& stream, SpreadingAlgorithm algorithm) {
  checkSpreading("interpolate", grid, kernel, n, out, gridValues, positions);
  if (n == 0) return;
#if STOKESIAN_BACKEND_CUDA && defined(__CUDACC__)
  if (useTuned(algorithm)) {
    interpolateTunedKernel<K, C><<<tunedBlocks(n), 32 * tunedWarpsPerBlock, 0,
                                   static_cast<cudaStream_t>(stream.native())>>>(grid, kernel, positions,
                                                                                  gridValues, out, n);
    SK_CUDA_CHECK_LAUNCH(interpolateTunedKernel);
    return;
  }
#endif
  (void)algorithm;
  parallelFor(n, PortableInterpolate<K, C>{grid, kernel, positions, gridValues, out}, stream);
}

}  // namespace detail

// S, vector values: grid[c·points() + g] += Σ_i values_i.c Φ(x_g - x_i), c = x, y, z. A workspace
// (kept by the caller across calls) lets CUDA take the tiled path (automatic or tiled).
template <class K>
void spread(const Grid& grid, const TensorKernel<K>& kernel, const Real3* positions, const Real3* values, int n,
            real* gridValues, const Stream& stream = {},
            SpreadingAlgorithm algorithm = SpreadingAlgorithm::automatic, SpreadingWorkspace* workspace = nullptr) {
  detail::spreadImpl<3>(grid, kernel, positions, reinterpret_cast<const real*>(values), n, gridValues, stream,
                        algorithm, workspace);
}
// S, scalar values: grid[g] += Σ_i values_i Φ(x_g - x_i).
template <class K>
void spread(const Grid& grid, const TensorKernel<K>& kernel, const Real3* positions, const real* values, int n,
            real* gridValues, const Stream& stream = {},
            SpreadingAlgorithm algorithm = SpreadingAlgorithm::automatic, SpreadingWorkspace* workspace = nullptr) {
  detail::spreadImpl<1>(grid, kernel, positions, values, n, gridValues, stream, algorithm, workspace);
}
// J, vector: out_i.c = h³ Σ_g Φ(x_g - x_i) grid[c·points() + g].
template <class K>
void interpolate(const Grid& grid, const TensorKernel<K>& kernel, const real* gridValues, const Real3* positions,
                 int n, Real3* out, const Stream& stream = {},
                 SpreadingAlgorithm algorithm = SpreadingAlgorithm::automatic) {
  detail::interpolateImpl<3>(grid, kernel, gridValues, positions, n, reinterpret_cast<real*>(out), stream,
                             algorithm);
}
// J, scalar: out_i = h³ Σ_g Φ(x_g - x_i) grid[g].
template <class K>
void interpolate(const Grid& grid, const TensorKernel<K>& kernel, const real* gridValues, const Real3* positions,
                 int n, real* out, const Stream& stream = {},
                 SpreadingAlgorithm algorithm = SpreadingAlgorithm::automatic) {
  detail::interpolateImpl<1>(grid, kernel, gridValues, positions, n, out, stream, algorithm);
}

}  // namespace stokesian
