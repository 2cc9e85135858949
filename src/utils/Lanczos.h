#pragma once
// LanczosSqrt: x = sqrt(A) v (or, with Parameters::inverse, x = A^(-1/2) v) for a symmetric
// positive-definite operator A that is known only
// through its action out = A in (a "matvec"), by the Krylov method of Ando, Chow, Saad & Skolnick,
// J. Chem. Phys. 137, 064106 (2012), Sec. II C 1. This is how Brownian dynamics draws noise with
// covariance 2 kT M dt from a mobility M it never forms: x = sqrt(M) ξ with ξ ~ N(0, 1); and how
// Stokesian dynamics draws the far-field Brownian force of covariance 2 kT 𝔐⁻¹ / dt (SEASD Eq. (73),
// the Lanczos alternative to the paper's IVP scheme, Eqs. (74)-(76)): x = 𝔐^(-1/2) ψ.
//
// Method (Ando et al. 2012, Sec. II C 1). The Lanczos process on A with v_1 = v / ||v|| builds an
// orthonormal basis V_m = [v_1 .. v_m] of the Krylov space span{v, Av, .., A^(m-1) v} and the
// tridiagonal T_m = V_m^T A V_m (alpha_j on the diagonal, beta_j beside it) through
//     beta_j v_{j+1} = A v_j - alpha_j v_j - beta_(j-1) v_(j-1),
// and approximates
//     sqrt(A) v ≈ x_m = ||v|| V_m sqrt(T_m) e_1    (inverse: T_m^(-1/2) in place of sqrt(T_m)).
// sqrt(T_m) e_1 is computed on the host, in double, from the eigen-decomposition of T_m by implicit
// QL (the algorithm of symmetricTridiagonalEigen below), O(m^2) per iteration: the eigenvectors
// are applied as the product of their Givens rotations, never formed (about 1.2 m^2 rotations at
// step m: some 0.5 ms of host time for a 30-iteration call, 17 ms for 100, on one CPU core). The
// iteration stops at the first m with
//     ||x_m - x_(m-1)|| / ||x_m|| < tolerance,
// the stopping rule of Ando et al.; as the columns of V_m are orthonormal this is measured on the
// small coefficient vectors, ||y_m - (y_(m-1), 0)|| / ||y_m|| with y_m = sqrt(T_m) e_1. The
// measure estimates the error of x_(m-1); the error of x_m is usually smaller, but where the
// iteration converges slowly it exceeds the last change: with log-spaced spectra of condition
// number 10, 1e2, 1e3, 1e4 the relative error of x was 0.5, 2, 6 and 15 times the tolerance
// (test/test_lanczos.cu). Iterations grow with the condition number (9, 19, 36, 56 there at 1e-4).
//
//  * Exact invariant subspace: if beta_m vanishes (to rounding, relative to ||T_m||) or m reaches
//    the dimension n, the Krylov space is invariant under A and x_m is exact: compute() returns
//    it, with invariantSubspace set and relativeChange 0 (one more step would change nothing).
//    E.g. v an eigenvector of A converges in one iteration.
//  * Reorthogonalisation. fullReorthogonalization (the default) orthogonalises each new Lanczos
//    vector against all previous ones by two passes of classical Gram–Schmidt ("twice is enough",
//    an Arnoldi step on a symmetric A): costs 4 m n reads of V at step m, on the device, and keeps
//    V_m orthonormal to working precision, so ill-conditioned operators and tight tolerances
//    converge as in exact arithmetic. Off: the plain three-term recurrence (Paige's ordering),
//    adequate for the well-conditioned, loose-tolerance sampling of Ando et al.
//  * Errors (ConvergenceError, utils/Error.h): no convergence within maxIterations (the message
//    names the iterations, the last relative change and the tolerance); T_m with an eigenvalue
//    <= 0, which proves that A is not positive definite (the message gives the eigenvalue); a
//    non-finite alpha or beta (the matvec returned NaN or Inf).
//
// Execution. v, result and the pointers handed to matvec are device pointers
// (DeviceBuffer::data()) of size() reals. matvec(in, out) must write A·in to out (in and out do
// not overlap; in must not be modified) and queue its work on the solver's stream, or finish it
// before returning. Per iteration exactly one transfer comes back to the host: alpha_j and beta_j,
// two doubles (the tridiagonal matrix the stopping rule needs); besides, ||v|| comes back once at
// the start and the m coefficients of x go to the device once at the end. All vector work (dot
// products and combinations accumulate in double, in a fixed order: results are reproducible) runs
// on the stream; on return the result is queued there. result may be v.
//
// Memory. The Krylov basis (size() reals per vector) lives on the device and grows on demand, by
// doubling, up to min(maxIterations, size()) vectors; it is kept between calls, so once it has
// grown to the iterations a problem needs, compute() allocates nothing. One solver may be used by
// one host thread at a time; the stream must outlive it.
#include <functional>
#include <memory>
#include <vector>

#include "utils/Backend.h"
#include "utils/Stream.h"

namespace stokesian {

class LanczosSqrt {
 public:
  struct Parameters {
    // Stopping rule ||x_m - x_(m-1)|| / ||x_m|| < tolerance; at least 10 epsilon of `real`, below 1.
    real tolerance = real(1e-3);
    // Lanczos iterations (matvecs) at most; reaching it unconverged throws ConvergenceError.
    int maxIterations = 100;
    // Orthogonalise against every previous Lanczos vector (see above).
    bool fullReorthogonalization = true;
    // x = A^(-1/2) v instead of sqrt(A) v (the same iteration and stopping rule; convergence is
    // governed by the condition number as for sqrt(A), the small eigenvalues weighing more).
    bool inverse = false;
  };
  struct Result {
    int iterations = 0;             // Lanczos iterations = matvecs done (0 for v = 0)
    double relativeChange = 0;      // the stopping measure at the last iteration
    bool invariantSubspace = false; // the Krylov space became invariant: x is exact
  };
  // matvec(in, out): out = A in, device pointers of size() reals.
  using MatVec = std::function<void(const real* in, real* out)>;

  // Validates the parameters (InvalidArgument naming the field and its value); allocates the
  // scratch vectors, not yet the basis.
  LanczosSqrt(int size, const Parameters& parameters, const Stream& stream);
  LanczosSqrt(int size, const Parameters& parameters);  // on the default stream
  explicit LanczosSqrt(int size);                       // default parameters, default stream
  ~LanczosSqrt();
  LanczosSqrt(LanczosSqrt&&) noexcept;
  LanczosSqrt& operator=(LanczosSqrt&&) noexcept;
  LanczosSqrt(const LanczosSqrt&) = delete;
  LanczosSqrt& operator=(const LanczosSqrt&) = delete;

  // result = sqrt(A) v, or A^(-1/2) v with Parameters::inverse (see above). v = 0 gives result = 0
  // after 0 iterations.
  Result compute(const MatVec& matvec, const real* v, real* result);

  int size() const;
  const Parameters& parameters() const;
  // Lanczos vectors currently allocated on the device (grows on demand; see "Memory").
  int basisCapacity() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Eigen-decomposition of the symmetric tridiagonal matrix with `diagonal` (m values) and
// `offDiagonal` (m - 1 values: entry (i, i+1) = (i+1, i)) by the implicit QL algorithm with
// Wilkinson shifts, in double. On return eigenvalues[k] (unsorted) has the unit eigenvector in
// column k of the row-major m x m `eigenvectors` (entry (i, k) at i * m + k). The output vectors
// are resized, so reusing them across calls does not allocate. Throws ConvergenceError if an
// eigenvalue needs more than 60 QL sweeps (not seen for finite input).
void symmetricTridiagonalEigen(const std::vector<double>& diagonal, const std::vector<double>& offDiagonal,
                               std::vector<double>& eigenvalues, std::vector<double>& eigenvectors);

}  // namespace stokesian
