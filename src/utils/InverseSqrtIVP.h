#pragma once
// InverseSqrtIVP: x = A^(-1/2) c for a symmetric positive-definite operator A known only through
// its action, by the initial-value problem of SEASD (Wang & Brady, J. Comput. Phys. 2016, Sec. 4.3,
// Eqs. (74)-(76); after Swan & Brady's scheme [40, 80, 81]):
//     dx/dτ = -½ [τI + (1 - τ)A]⁻¹ (A - I) x,   x(0) = c,   x(1) = A^(-1/2) c           (74)
// (for an eigenvalue λ, d ln x/dτ = -½(λ - 1)/(λ + τ(1 - λ)), whose integral over [0, 1] is
// -½ ln λ), integrated with steps Δτ, each a forward-Euler half step (75) and a backward-Euler half
// step (76) (together the trapezoidal rule: error O(Δτ²)):
//     B_i = τ_i I + (1 - τ_i) A,
//     x_{i+½} = x_i - (Δτ/4) B_i⁻¹ (A - I) x_i                                           (75)
//     [B_{i+1} + (Δτ/4)(A - I)] x_{i+1} = B_{i+1} x_{i+½}                                 (76)
// [derived: (76) rearranged], both linear solves by GMRES (utils/GMRES.h) to `solverTolerance`
// (the paper: 0.02 in Sec. 6.2, below Δτ; Δτ = 0.1 "often satisfactory", 0.2 in its timings).
// Cost: 2/Δτ solves of SPD systems whose condition number is at most that of A. The Lanczos
// alternative (utils/Lanczos.h, Parameters::inverse) needs no inner solves and is usually much
// cheaper at the same accuracy (test_lanczos compares the two); this is the paper's method.
#include <functional>
#include <memory>

#include "utils/Backend.h"
#include "utils/Buffer.h"
#include "utils/Stream.h"

namespace stokesian {

class FlexibleGMRES;

class InverseSqrtIVP {
 public:
  struct Parameters {
    double stepSize = 0.1;          // Δτ, in (0, 1]; 1/Δτ is rounded up to whole steps
    double solverTolerance = 0.02;  // relative residual of each linear solve, in (0, 1)
    int maxSolverIterations = 500;  // per solve (ConvergenceError beyond)
  };
  struct Result {
    int steps = 0;     // Δτ steps
    int matvecs = 0;   // products with A, all solves and right-hand sides together
  };
  using MatVec = std::function<void(const real* in, real* out)>;

  InverseSqrtIVP(int size, const Parameters& parameters, const Stream& stream);
  ~InverseSqrtIVP();
  InverseSqrtIVP(InverseSqrtIVP&&) noexcept;

  // x = A^(-1/2) c (device arrays of size() reals, distinct).
  Result compute(const MatVec& A, const real* c, real* x);
  int size() const { return n_; }

 private:
  int n_;
  Parameters parameters_;
  const Stream* stream_;
  std::unique_ptr<FlexibleGMRES> solver_;
  DeviceBuffer<real> ax_, rhs_, z_, half_;
};

}  // namespace stokesian
