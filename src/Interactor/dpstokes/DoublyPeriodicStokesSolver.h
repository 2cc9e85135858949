#pragma once
// DoublyPeriodicStokesSolver: the grid-level Stokes solver of the doubly periodic (DP) force
// coupling method (Hashemi, Peláez, Natesh, Sprinkle, Maxian, Gan, Donev, J. Chem. Phys. 158,
// 154101 (2023), Sec. III; equation numbers below are the paper's, see also
// shared/papers/notes/dp-stokes-reading-guide.md §2). Independent of particles: given a force
// density f on the grid it returns the fluid velocity u (and optionally the pressure p) solving
//     −η ∇²u + ∇p = f,   ∇·u = 0                                                   (4)–(5)
// periodic in x, y (periods Lx, Ly, the FULL periods; k = 2π n / L) and, in z, one of
//  * open      ("nowall"): f supported in [0, H], u bounded as z → ±∞;
//  * bottomWall: no-slip u = 0 at z = 0 (6), bounded as z → ∞, f supported in [0, H];
//  * slit:     walls at z = 0 and z = H, no-slip or partial slip (A1) with slip lengths ℓ0, ℓH.
// f is taken as f on [0, H] and zero outside. The paper's DtN condition (17) assumes f̂_z = 0 at
// z = 0 and H (p̂ C¹ across them; it holds for kernels that stay inside, or are mirrored at
// walls). Here (17) carries the jump of f̂_z: (∂z − k) p̂(0) = f̂_z(0), (∂z + k) p̂(H) = f̂_z(H) (the
// δ in ∂z f̂_z at a face where f_z jumps to 0), which is (17) when f̂_z vanishes there and makes the
// DP subproblem the exact free-space solution for any f·χ[0,H] (without it, u_DP is not divergence
// free and the wall geometries inherit the error; found by the manufactured tests). (22) and (24)
// are unchanged (u and p stay continuous).
//
// Grid. x, y uniform, h = L/n, node i at x = i Lx/nx; z on the nz-point Chebyshev extrema grid of
// utils/Chebyshev.h, node k at z_k = (H/2)(1 + cos(π k/(nz − 1))) — node 0 is the TOP, z = H.
// A field component is nx·ny·nz reals, value (i, j, k) at i + nx (j + ny k); the velocity holds
// the three components one after the other (x, y, z), the pressure one component.
//
// Method (Sec. III D; all steps on the device, no host copies in solve()):
//  1. 2D R2C FFT in x, y of each z plane, then the Chebyshev transform along z (utils/Chebyshev.h).
//  2. Every k ≠ 0 (one thread per Fourier mode, batched with parallelFor): the DP subproblem —
//     pressure BVP (15) with the DtN/Robin conditions (17), then the velocity BVPs (18) with (22),
//     (24), whose data are the boundary values of p̂. Each BVP (∂z² − k²) y = r is solved by
//     Greengard's spectral integration (SIAM J. Numer. Anal. 28, 1071 (1991)), the method of
//     Maxian et al., J. Chem. Phys. 154, 204107 (2021), App. A (the paper's Ref. 13): unknowns are
//     the Chebyshev coefficients c of y'' and two integration constants d0, d1 (y = d0 + d1 s +
//     ∬c, s = 2z/H − 1). The projected equations split into an even and an odd TRIDIAGONAL system
//     (the paper's "pentadiagonal" matrix with bandwidth 2, offsets −2, 0, +2), each bordered by
//     one constant. They are solved by a Schur complement: the homogeneous responses to d0 = 1 and
//     d1 = 1 (computed once per k, shared by the four BVPs), a particular solve per BVP, and a 2×2
//     system for the Robin conditions. Rows n ≥ 1 are diagonally dominant (|A_nn| = 1 + Σ_off
//     |A_nm|), so elimination without pivoting is stable for every k. The per-mode work is in
//     double also in float builds: the formulation solves for y'' ≈ R + κ²y with y ~ R/κ², which
//     amplifies rounding by ~(kH)²/16. The series of y and y' are truncated to nz coefficients;
//     boundary conditions are imposed on the truncated series, so that the stored solution
//     satisfies them exactly. The end values of the truncated series are linear in (c, d0, d1)
//     with k-independent weights (computed once per solver), so each BVP's boundary data are one
//     pass over c folded into the back substitution, the right-hand sides are formed inside the
//     forward sweep, and y is written by streaming the integration recurrences: each per-mode
//     array is read and written a few times, not O(nz) times per boundary value (the pass is
//     memory bound: 40 ms per solve for 5.6e6 modes at nz = 15 on an H200 before this, 57% of the
//     solve).
//     Where Maxian et al. write the boundary rows in their own scaling (UAMMD: (H/2)∂z ± k(H/2)²),
//     this uses the plain a·y + b·∂z y = g form; the discrete solution is the same.
//  3. Wall corrections for k ≠ 0 (k = 0 has none): bottom wall by the closed forms (40)–(44);
//     slit by the 8×8 system (A8), (A10) per k (partial pivoting, in double), in the rescaled basis
//     e^{−kz}, z e^{−kz}, e^{k(z−H)}, z e^{k(z−H)} (D ← D e^{kH}), so that no e^{+kH} is ever formed:
//     safe in float for any kH (the guide's overflow warning for kH > 88.7). The wall data
//     (36), (A3) come from the truncated DP series (direct summation, footnote 46 for ∂z û_DP).
//     The corrections are evaluated analytically on the nodes after the inverse Chebyshev
//     transform (instead of transforming them to coefficients and back: the same result, one
//     transform fewer), so the no-slip conditions hold to round-off on the wall nodes.
//  4. k = 0 for the total field (45)–(52), (A11)–(A12): ŵ = 0; p̂(0, z) = ∫₀^z ĥ dz' (50) by
//     Chebyshev integration (p̂(0, 0) = 0 in every geometry); û(0, z), v̂(0, z) from the BVP (51)
//     with (52) (bottom wall: û(0) = U_bottom, ∂z û(H) = 0) or (A12) (slit). Open: the paper leaves
//     k = 0 open (ill-posed for a net force); here û(0, z) = −(1/2η) ∫ |z − z'| f̂(0, z') dz', the
//     k → 0 limit of the DP Green's function e^{−k|z|}/(2ηk) without its divergent constant, i.e.
//     the BVP (51) with û(0) = −(1/2η)∫ z' f̂ dz' and ∂z û(0) = (1/2η)∫ f̂ dz'. With zero net force
//     it is the bounded solution, fixed up to its (arbitrary) constant.
//  5. Nyquist modes (kx = nx/2 or ky = ny/2 of even sizes) have no real-valued derivative; they are
//     set to zero in u and p (as PSEMobility does).
//  6. Inverse Chebyshev transform, wall corrections, 2D C2R FFT. Normalisation 1/(nx ny).
// Cost per solve: 3 forward and 3 (4) inverse 2D FFTs of nz planes, 3 (4) Chebyshev transforms
// each way through FFTs of length 2(nz − 1), and O(nz) per Fourier mode for the BVPs.
//
// Partial slip is supported for the slit only (bottomWall and open require slip lengths 0). Wall
// velocities: uniform tangential velocities of the walls (they enter k = 0 only), zero for open.
#include <memory>

#include "utils/Backend.h"
#include "utils/Buffer.h"
#include "utils/Chebyshev.h"
#include "utils/FFT.h"
#include "utils/Stream.h"
#include "utils/Vector.h"

namespace stokesian {

enum class DPGeometry { open, bottomWall, slit };
const char* toString(DPGeometry geometry);

class DoublyPeriodicStokesSolver {
 public:
  struct Parameters {
    int nx = 0, ny = 0, nz = 0;  // grid: nx, ny ≥ 2 uniform nodes, nz ≥ 3 Chebyshev nodes
    real Lx = 0, Ly = 0;         // full periods
    real H = 0;                  // z ∈ [0, H]
    real viscosity = 0;          // η
    DPGeometry geometry = DPGeometry::bottomWall;
    real slipBottom = 0, slipTop = 0;        // slip lengths ℓ0, ℓH (A1), slit only
    Real3 bottomWallVelocity{0, 0, 0};       // u^wall at z = 0 (z component 0); walls only
    Real3 topWallVelocity{0, 0, 0};          // u^wall at z = H; slit only
  };

  // Validates the parameters (InvalidArgument naming the field and value), creates FFT plans and
  // scratch. The stream must outlive the solver.
  explicit DoublyPeriodicStokesSolver(const Parameters& parameters, const Stream& stream = Stream::null());
  ~DoublyPeriodicStokesSolver();
  DoublyPeriodicStokesSolver(DoublyPeriodicStokesSolver&&) noexcept;
  DoublyPeriodicStokesSolver& operator=(DoublyPeriodicStokesSolver&&) noexcept;

  // force: 3 · points() reals (fx, fy, fz); velocity: 3 · points() reals; pressure: points() reals
  // or nullptr. Device pointers; force is kept. Queued on the stream (CUDA) / done on return (CPU).
  void solve(const real* force, real* velocity, real* pressure = nullptr);

  const Parameters& parameters() const { return parameters_; }
  std::size_t points() const { return std::size_t(parameters_.nx) * parameters_.ny * parameters_.nz; }
  double nodeZ(int k) const { return chebyshevNode(k, parameters_.nz, parameters_.H); }

 private:
  Parameters parameters_;
  const Stream* stream_ = nullptr;
  int modes_ = 0;  // (nx/2 + 1) ny
  std::unique_ptr<FFTPlan<real>> forward_, inverse_;  // 2D, batch nz (one component)
  std::unique_ptr<ChebyshevTransform> chebyshev_;
  DeviceBuffer<Complex<real>> force_;     // 3 blocks [nz][modes]
  DeviceBuffer<Complex<real>> solution_;  // 4 blocks u, v, w, p
  DeviceBuffer<Complex<real>> correction_;           // 8 wall-correction constants per mode
  DeviceBuffer<Complex<double>> rhs_, slope_;        // per-mode BVP work (double, see the .cu)
  DeviceBuffer<double> upper_, inverseDiagonal_, responses_;  // tridiagonal factors, homogeneous responses
  DeviceBuffer<double> boundaryWeights_;                      // end values of the integrated series (4 nz)
  DeviceBuffer<double> nodeHeights_;                          // z_k of the nz nodes
};

}  // namespace stokesian
