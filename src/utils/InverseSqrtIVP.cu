#include "utils/InverseSqrtIVP.h"

#include <cmath>

#include "utils/Error.h"
#include "utils/GMRES.h"
#include "utils/Launch.h"

namespace stokesian {

namespace {
struct LinearCombination {  // out = a u + b v
  double a, b;
  const real* u;
  const real* v;
  real* out;
  SK_HD void operator()(int i) const { out[i] = real(a * double(u[i]) + b * double(v[i])); }
};
}  // namespace

InverseSqrtIVP::InverseSqrtIVP(int size, const Parameters& parameters, const Stream& stream)
    : n_(size), parameters_(parameters), stream_(&stream) {
  require(size > 0, "InverseSqrtIVP: size must be positive, got ", size);
  require(parameters.stepSize > 0 && parameters.stepSize <= 1, "InverseSqrtIVP: stepSize must be in (0, 1], got ",
          parameters.stepSize);
  require(parameters.solverTolerance > 0 && parameters.solverTolerance < 1,
          "InverseSqrtIVP: solverTolerance must be in (0, 1), got ", parameters.solverTolerance);
  require(parameters.maxSolverIterations >= 1, "InverseSqrtIVP: maxSolverIterations must be >= 1, got ",
          parameters.maxSolverIterations);
  FlexibleGMRES::Parameters gp;
  gp.tolerance = real(parameters.solverTolerance);
  gp.maxIterations = parameters.maxSolverIterations;
  gp.useInitialGuess = true;
  solver_ = std::make_unique<FlexibleGMRES>(size, gp, stream);
  ax_.resize(size), rhs_.resize(size), z_.resize(size), half_.resize(size);
}

InverseSqrtIVP::~InverseSqrtIVP() = default;
InverseSqrtIVP::InverseSqrtIVP(InverseSqrtIVP&&) noexcept = default;

InverseSqrtIVP::Result InverseSqrtIVP::compute(const MatVec& A, const real* c, real* x) {
  require(c != x, "InverseSqrtIVP::compute: c and x must be distinct");
  const int n = n_;
  const Stream& stream = *stream_;
  Result result;
  const int steps = int(std::ceil(1 / parameters_.stepSize - 1e-12));
  const double dtau = 1.0 / steps;
  memory::copyOnDevice(x, c, std::size_t(n) * sizeof(real), stream);
  // out = (α I + β A) in; every product with A is counted here.
  const auto shifted = [&](double alpha, double beta) {
    return [&, alpha, beta](const real* in, real* out) {
      A(in, ax_.data());
      ++result.matvecs;
      parallelFor(n, LinearCombination{alpha, beta, in, ax_.data(), out}, stream);
    };
  };
  for (int i = 0; i < steps; ++i) {
    const double t0 = i * dtau, t1 = (i + 1) * dtau;
    // (75): z = B_i⁻¹ (A - I) x, x_half = x - (Δτ/4) z.
    shifted(-1, 1)(x, rhs_.data());
    memory::copyOnDevice(z_.data(), x, std::size_t(n) * sizeof(real), stream);  // initial guess
    solver_->solve(shifted(t0, 1 - t0), rhs_.data(), z_.data());
    parallelFor(n, LinearCombination{1, -dtau / 4, x, z_.data(), half_.data()}, stream);
    // (76): [(τ₁ - Δτ/4) I + (1 - τ₁ + Δτ/4) A] x = τ₁ x_half + (1 - τ₁) A x_half.
    shifted(t1, 1 - t1)(half_.data(), rhs_.data());
    memory::copyOnDevice(x, half_.data(), std::size_t(n) * sizeof(real), stream);
    solver_->solve(shifted(t1 - dtau / 4, 1 - t1 + dtau / 4), rhs_.data(), x);
  }
  result.steps = steps;
  return result;
}

}  // namespace stokesian
