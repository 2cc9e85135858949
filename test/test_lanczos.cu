// LanczosSqrt (utils/Lanczos.h): sqrt(A) v for symmetric positive-definite operators given as
// matvecs, against references computed on the host in double from a known eigen-decomposition
// (diagonal operators, and dense A = Q diag(lambda) Q^T with a random orthogonal Q); stopping,
// iteration cap, rejection of indefinite operators, exact invariant subspaces, parameter checks,
// the basis reuse, and the covariance <x x^T> = A of x = sqrt(A) xi for Gaussian xi.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "utils/Buffer.h"
#include "utils/Error.h"
#include "utils/InverseSqrtIVP.h"
#include "utils/Lanczos.h"
#include "utils/Launch.h"
#include "utils/Stream.h"
#include "DenseMatrixTesting.h"

using namespace stokesian;
using stokesian::testing::gaussianVector;
using stokesian::testing::norm;
using stokesian::testing::relativeError;

namespace {

constexpr bool doubleBuild = sizeof(real) == sizeof(double);
using Matrix = std::vector<double>;  // row-major n x n
using Vector = std::vector<double>;

// ---- Operators on the device (free functions: nvcc's extended lambdas may not live in TEST bodies)

void diagonalMatVec(const real* d, int n, const real* in, real* out, const Stream& stream) {
  parallelFor(n, SK_LAMBDA(int i) { out[i] = real(double(d[i]) * double(in[i])); }, stream);
}

void denseMatVec(const real* a, int n, const real* in, real* out, const Stream& stream) {
  parallelFor(n, SK_LAMBDA(int i) {
    double s = 0;
    for (int j = 0; j < n; ++j) s += double(a[std::size_t(i) * n + j]) * double(in[j]);
    out[i] = real(s);
  }, stream);
}

void fillNaN(real* out, int n, const Stream& stream) {
  parallelFor(n, SK_LAMBDA(int i) { out[i] = std::numeric_limits<real>::quiet_NaN(); }, stream);
}

std::vector<real> toReal(const Vector& v) { return std::vector<real>(v.begin(), v.end()); }

// An operator held on the device: diag(d) or a dense matrix, applied on `stream`.
struct DeviceOperator {
  DeviceBuffer<real> data;
  int n = 0;
  bool dense = false;
  const Stream* stream = nullptr;
  int calls = 0;  // matvecs done

  static DeviceOperator diagonal(const Vector& d, const Stream& s) {
    return {DeviceBuffer<real>(toReal(d)), int(d.size()), false, &s};
  }
  static DeviceOperator fromDense(const Matrix& a, int n, const Stream& s) {
    return {DeviceBuffer<real>(toReal(a)), n, true, &s};
  }

  LanczosSqrt::MatVec matvec() {
    return [this](const real* in, real* out) {
      ++calls;
      if (dense) denseMatVec(data.data(), n, in, out, *stream);
      else diagonalMatVec(data.data(), n, in, out, *stream);
    };
  }
};

// ---- Host references in double

// A = Q diag(lambda) Q^T, with f(A) v = Q diag(f(lambda)) Q^T v known exactly.
struct SymmetricMatrix {
  int n;
  Matrix q;
  Vector lambda;

  Matrix dense() const {
    Matrix a(std::size_t(n) * n, 0.0);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        double s = 0;
        for (int k = 0; k < n; ++k) s += q[std::size_t(i) * n + k] * lambda[k] * q[std::size_t(j) * n + k];
        a[std::size_t(i) * n + j] = s;
      }
    return a;
  }
  // A^power v, power = 1/2 or -1/2.
  Vector powerTimes(const Vector& v, double power = 0.5) const {
    Vector c(n, 0.0), x(n, 0.0);
    for (int k = 0; k < n; ++k)
      for (int i = 0; i < n; ++i) c[k] += q[std::size_t(i) * n + k] * v[i];
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < n; ++k) x[i] += q[std::size_t(i) * n + k] * std::pow(lambda[k], power) * c[k];
    return x;
  }
};

SymmetricMatrix randomSpd(int n, double lo, double hi, std::mt19937& gen) {
  std::uniform_real_distribution<double> u(lo, hi);
  SymmetricMatrix m{n, stokesian::testing::randomOrthogonal(n, gen), Vector(n)};
  for (double& l : m.lambda) l = u(gen);
  m.lambda[0] = lo;  // pin the condition number
  m.lambda[1] = hi;
  return m;
}

// sqrt(A) v through LanczosSqrt, back on the host in double.
struct Sample {
  LanczosSqrt::Result result;
  Vector x;
};
Sample lanczosSqrt(LanczosSqrt& solver, const LanczosSqrt::MatVec& matvec, const Vector& v) {
  DeviceBuffer<real> in(toReal(v)), out(v.size());
  Sample s;
  s.result = solver.compute(matvec, in.data(), out.data());
  synchronizeDevice();
  const std::vector<real> x = out.toHost();
  s.x.assign(x.begin(), x.end());
  return s;
}

LanczosSqrt::Parameters withTolerance(double tolerance, bool full = true, int maxIterations = 100) {
  LanczosSqrt::Parameters p;
  p.tolerance = real(tolerance);
  p.fullReorthogonalization = full;
  p.maxIterations = maxIterations;
  return p;
}

std::vector<double> tolerancesForThisBuild() {
  std::vector<double> t = {1e-2, 1e-3, 1e-4};
  if (doubleBuild) t.insert(t.end(), {1e-6, 1e-8, 1e-10});
  return t;
}

// The stopping measure, the last step's relative change (Ando et al. 2012), estimates the error;
// a slowly converging iteration changes little per step, so the error exceeds it by a factor that
// grows with the condition number kappa (measured: error / tolerance = 0.5, 2, 6, 15 for kappa =
// 10, 1e2, 1e3, 1e4 with log-spaced spectra). The bound leaves a factor of about 2 above that,
// plus the operator's own rounding in `real`.
double errorBound(double tolerance, double kappa = 100) {
  return tolerance * (2 + std::sqrt(kappa) / 4) + (doubleBuild ? 1e-12 : 3e-6);
}

std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Lanczos, DiagonalOperatorMatchesElementwiseSquareRoot) {
  const Stream stream = Stream::create();
  std::mt19937 gen(11);
  const int n = 500;
  Vector d(n);
  std::uniform_real_distribution<double> u(std::log(0.1), std::log(10.0));
  for (double& x : d) x = std::exp(u(gen));
  DeviceOperator op = DeviceOperator::diagonal(d, stream);
  const Vector v = gaussianVector(n, gen);
  Vector reference(n);
  for (int i = 0; i < n; ++i) reference[i] = std::sqrt(d[i]) * v[i];
  const double rms = norm(reference) / std::sqrt(double(n));

  int previousIterations = 0;
  for (double tolerance : tolerancesForThisBuild()) {
    LanczosSqrt solver(n, withTolerance(tolerance), stream);
    op.calls = 0;
    const Sample s = lanczosSqrt(solver, op.matvec(), v);
    SCOPED_TRACE(::testing::Message() << "tolerance " << tolerance << ", " << s.result.iterations << " iterations");
    EXPECT_LT(s.result.relativeChange, tolerance);
    EXPECT_FALSE(s.result.invariantSubspace);
    EXPECT_EQ(op.calls, s.result.iterations);  // one matvec per iteration
    EXPECT_GE(s.result.iterations, previousIterations);
    previousIterations = s.result.iterations;
    EXPECT_LT(relativeError(s.x, reference), errorBound(tolerance));
    // Elementwise, in units of the rms of sqrt(d_i) v_i: the error concentrates where d_i is
    // smallest (sqrt is least like a low-degree polynomial there); measured up to 25 tolerance.
    for (int i = 0; i < n; ++i) ASSERT_NEAR(s.x[i], reference[i], 10 * errorBound(tolerance) * rms) << "i = " << i;
  }
}

TEST(Lanczos, DenseRandomSpdMatrixErrorFollowsTheTolerance) {
  const Stream stream = Stream::create();
  std::mt19937 gen(5);
  for (int n : {60, 200}) {
    const SymmetricMatrix a = randomSpd(n, 0.1, 10, gen);
    DeviceOperator op = DeviceOperator::fromDense(a.dense(), n, stream);
    const Vector v = gaussianVector(n, gen);
    const Vector reference = a.powerTimes(v);
    // kappa = 100: the plain three-term recurrence reaches these tolerances as well.
    for (bool full : {true, false}) {
      int previousIterations = 0;
      for (double tolerance : tolerancesForThisBuild()) {
        LanczosSqrt solver(n, withTolerance(tolerance, full), stream);
        const Sample s = lanczosSqrt(solver, op.matvec(), v);
        const double error = relativeError(s.x, reference);
        SCOPED_TRACE(::testing::Message() << "n " << n << (full ? ", full" : ", no") << " reorthogonalisation, "
                                        << "tolerance " << tolerance << ": " << s.result.iterations
                                        << " iterations, change " << s.result.relativeChange << ", error " << error);
        EXPECT_LT(s.result.relativeChange, tolerance);
        EXPECT_LT(error, errorBound(tolerance));
        EXPECT_GE(s.result.iterations, previousIterations);
        EXPECT_LT(s.result.iterations, n);  // converged by the tolerance, not by exhausting R^n
        previousIterations = s.result.iterations;
      }
    }
  }
}

// Parameters::inverse: A^(-1/2) v (SEASD's far-field Brownian force, Eq. (73)) to the same error
// bound, on the dense random SPD matrices (κ = 100) of the test above.
TEST(Lanczos, InverseSquareRootOfADenseRandomSpdMatrixFollowsTheTolerance) {
  const Stream stream = Stream::create();
  std::mt19937 gen(8);
  const int n = 120;
  const SymmetricMatrix a = randomSpd(n, 0.1, 10, gen);
  DeviceOperator op = DeviceOperator::fromDense(a.dense(), n, stream);
  const Vector v = gaussianVector(n, gen);
  const Vector reference = a.powerTimes(v, -0.5), forward = a.powerTimes(v, 0.5);
  for (double tolerance : tolerancesForThisBuild()) {
    LanczosSqrt::Parameters p = withTolerance(tolerance);
    p.inverse = true;
    LanczosSqrt solver(n, p, stream);
    const Sample s = lanczosSqrt(solver, op.matvec(), v);
    const double error = relativeError(s.x, reference);
    SCOPED_TRACE(::testing::Message() << "tolerance " << tolerance << ": " << s.result.iterations << " iterations, error "
                                      << error);
    EXPECT_LT(s.result.relativeChange, tolerance);
    EXPECT_LT(error, errorBound(tolerance));
    EXPECT_GT(relativeError(s.x, forward), 0.5);  // not the square root
  }
}

// SEASD's IVP scheme (utils/InverseSqrtIVP.h, Eqs. (74)-(76)) for A^(-1/2) v: second order in Δτ
// (the trapezoidal rule) down to its solver tolerance, against the exact result, and its cost
// against Lanczos (Parameters::inverse) at the same accuracy.
TEST(Lanczos, InverseSquareRootByTheIvpSchemeIsSecondOrderAndCostsMoreThanLanczos) {
  const Stream stream = Stream::create();
  std::mt19937 gen(13);
  const int n = 100;
  const SymmetricMatrix a = randomSpd(n, 0.2, 5, gen);  // κ = 25, a far-field 𝔐's range
  DeviceOperator op = DeviceOperator::fromDense(a.dense(), n, stream);
  const Vector v = gaussianVector(n, gen);
  const Vector reference = a.powerTimes(v, -0.5);
  double previous = 0;
  int ivpMatvecs = 0;
  // Halving Δτ quarters the error down to the floor the solves leave, κ · solverTolerance (~2e-4
  // in float), so the steps stay above it.
  for (double step : {0.5, 0.25, 0.125, 0.1}) {
    InverseSqrtIVP::Parameters p;
    p.stepSize = step;
    p.solverTolerance = doubleBuild ? 1e-10 : 1e-5;
    InverseSqrtIVP ivp(n, p, stream);
    DeviceBuffer<real> in(toReal(v)), out(v.size());
    const InverseSqrtIVP::Result r = ivp.compute(op.matvec(), in.data(), out.data());
    const std::vector<real> x = out.toHost();
    const double error = relativeError(Vector(x.begin(), x.end()), reference);
    std::printf("[ Lanczos  ] IVP step %.2f: %d steps, %d matvecs, error %.2e\n", step, r.steps, r.matvecs, error);
    if (previous > 0 && step != 0.1) EXPECT_LT(error, 0.35 * previous) << "step " << step;  // 1/4 per halving
    previous = error;
    if (step == 0.1) {
      EXPECT_LT(error, 1e-2);
      ivpMatvecs = r.matvecs;
    }
  }
  LanczosSqrt::Parameters lp = withTolerance(1e-3);
  lp.inverse = true;
  LanczosSqrt lanczos(n, lp, stream);
  const Sample s = lanczosSqrt(lanczos, op.matvec(), v);
  std::printf("[ Lanczos  ] Lanczos A^(-1/2) at tolerance 1e-3: %d matvecs, error %.2e\n", s.result.iterations,
              relativeError(s.x, reference));
  EXPECT_LT(s.result.iterations, ivpMatvecs);
}

TEST(Lanczos, IterationsGrowWithTheConditionNumberAndTheCapThrows) {
  const Stream stream = Stream::create();
  std::mt19937 gen(3);
  const int n = 1000;
  const Vector v = gaussianVector(n, gen);
  int previousIterations = 0;
  for (double kappa : {10.0, 100.0, 1000.0, 10000.0}) {
    Vector d(n);  // log-spaced in [1, kappa]
    for (int i = 0; i < n; ++i) d[i] = std::pow(kappa, double(i) / (n - 1));
    DeviceOperator op = DeviceOperator::diagonal(d, stream);
    LanczosSqrt solver(n, withTolerance(1e-4, true, 300), stream);
    const Sample s = lanczosSqrt(solver, op.matvec(), v);
    Vector reference(n);
    for (int i = 0; i < n; ++i) reference[i] = std::sqrt(d[i]) * v[i];
    SCOPED_TRACE(::testing::Message() << "kappa " << kappa << ": " << s.result.iterations << " iterations");
    EXPECT_GT(s.result.iterations, previousIterations);
    EXPECT_LT(relativeError(s.x, reference), errorBound(1e-4, kappa));
    previousIterations = s.result.iterations;

    if (kappa == 10000.0) {
      const int cap = s.result.iterations / 2;
      LanczosSqrt capped(n, withTolerance(1e-4, true, cap), stream);
      DeviceBuffer<real> in(toReal(v)), out(n);
      EXPECT_THROW(capped.compute(op.matvec(), in.data(), out.data()), ConvergenceError);
      const std::string what = messageOf([&] { capped.compute(op.matvec(), in.data(), out.data()); });
      EXPECT_NE(what.find("after " + std::to_string(cap) + " iterations"), std::string::npos) << what;
      EXPECT_NE(what.find("maxIterations"), std::string::npos) << what;
      EXPECT_NE(what.find("tolerance"), std::string::npos) << what;
      EXPECT_NE(what.find("relative change"), std::string::npos) << what;
    }
  }
}

TEST(Lanczos, IndefiniteOperatorsAreRejectedWithTheEigenvalue) {
  const Stream stream = Stream::create();
  std::mt19937 gen(9);
  const int n = 80;
  SymmetricMatrix a = randomSpd(n, 0.5, 4, gen);
  a.lambda[7] = -1;  // one negative eigenvalue
  DeviceOperator op = DeviceOperator::fromDense(a.dense(), n, stream);
  for (bool full : {true, false}) {
    LanczosSqrt solver(n, withTolerance(1e-4, full), stream);
    DeviceBuffer<real> in(toReal(gaussianVector(n, gen))), out(n);
    EXPECT_THROW(solver.compute(op.matvec(), in.data(), out.data()), ConvergenceError);
    const std::string what = messageOf([&] { solver.compute(op.matvec(), in.data(), out.data()); });
    EXPECT_NE(what.find("not positive definite"), std::string::npos) << what;
    EXPECT_NE(what.find("eigenvalue"), std::string::npos) << what;
  }

  // Negative definite: alpha_1 = v^T A v / v^T v < 0 is caught at the first iteration.
  DeviceOperator negative = DeviceOperator::diagonal(Vector(n, -2.0), stream);
  LanczosSqrt solver(n, LanczosSqrt::Parameters{}, stream);
  DeviceBuffer<real> in(toReal(gaussianVector(n, gen))), out(n);
  const std::string what = messageOf([&] { solver.compute(negative.matvec(), in.data(), out.data()); });
  EXPECT_NE(what.find("at iteration 1 "), std::string::npos) << what;
  EXPECT_NE(what.find("eigenvalue -2"), std::string::npos) << what;

  // A matvec that returns NaN is reported, not propagated.
  const std::string nan = messageOf([&] {
    solver.compute([&](const real*, real* o) { fillNaN(o, n, stream); }, in.data(), out.data());
  });
  EXPECT_NE(nan.find("NaN"), std::string::npos) << nan;
}

TEST(Lanczos, SampleCovarianceOfSqrtATimesGaussianNoiseIsA) {
  // Fluctuation–dissipation: x = sqrt(A) xi with xi ~ N(0, I) has <x x^T> = A. Over S samples the
  // estimate of A_ij has standard error sqrt((A_ii A_jj + A_ij^2) / S); every entry must lie within
  // 4.5 of them (a false alarm somewhere among the 15 entries has probability 1e-4).
  const Stream stream = Stream::create();
  std::mt19937 gen(2024);
  const int n = 5, samples = 20000;
  const SymmetricMatrix a = randomSpd(n, 0.3, 3, gen);
  const Matrix dense = a.dense();
  DeviceOperator op = DeviceOperator::fromDense(dense, n, stream);
  LanczosSqrt solver(n, withTolerance(1e-3), stream);
  const LanczosSqrt::MatVec matvec = op.matvec();
  DeviceBuffer<real> xi(n), x(n);
  Matrix covariance(n * n, 0.0);
  for (int s = 0; s < samples; ++s) {
    xi.copyFromHost(toReal(gaussianVector(n, gen)));
    solver.compute(matvec, xi.data(), x.data());
    synchronizeDevice();
    const std::vector<real> h = x.toHost();
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) covariance[i * n + j] += double(h[i]) * h[j] / samples;
  }
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) {
      const double aij = dense[i * n + j];
      const double standardError = std::sqrt((dense[i * n + i] * dense[j * n + j] + aij * aij) / samples);
      EXPECT_NEAR(covariance[i * n + j], aij, 4.5 * standardError) << "entry (" << i << ", " << j << ")";
    }
}

TEST(Lanczos, BadParametersThrowInvalidArgumentNamingTheField) {
  const auto rejects = [](int size, LanczosSqrt::Parameters p, const std::string& field) {
    EXPECT_THROW((void)LanczosSqrt(size, p), InvalidArgument) << field;
    const std::string what = messageOf([&] { (void)LanczosSqrt(size, p); });
    EXPECT_NE(what.find(field), std::string::npos) << what;
  };
  const real tooSmall = doubleBuild ? real(1e-16) : real(1e-7);
  for (real t : {real(0), real(-1e-3), real(1), real(2), std::numeric_limits<real>::quiet_NaN(), tooSmall})
    rejects(10, withTolerance(t), "tolerance");
  for (int m : {0, -3, 100000}) rejects(10, withTolerance(1e-3, true, m), "maxIterations");
  rejects(-1, LanczosSqrt::Parameters{}, "size");
  EXPECT_NO_THROW(LanczosSqrt(10, withTolerance(10 * std::numeric_limits<real>::epsilon())));
  EXPECT_NO_THROW(LanczosSqrt(0));
}

TEST(Lanczos, EigenvectorIsAnInvariantSubspaceAndConvergesInOneIteration) {
  const Stream stream = Stream::create();
  const int n = 64;
  Vector d(n);
  for (int i = 0; i < n; ++i) d[i] = 1 + i;
  DeviceOperator op = DeviceOperator::diagonal(d, stream);
  LanczosSqrt solver(n, LanczosSqrt::Parameters{}, stream);
  Vector v(n, 0.0);
  v[5] = 3;
  const Sample s = lanczosSqrt(solver, op.matvec(), v);
  EXPECT_EQ(s.result.iterations, 1);
  EXPECT_TRUE(s.result.invariantSubspace);
  EXPECT_EQ(s.result.relativeChange, 0);
  for (int i = 0; i < n; ++i) {
    ASSERT_TRUE(std::isfinite(s.x[i])) << i;
    EXPECT_NEAR(s.x[i], i == 5 ? 3 * std::sqrt(6.0) : 0.0, 1e-5) << i;
  }

  // v in the span of three eigenvectors: the Krylov space is exhausted after 3 steps, and the
  // answer is exact there even for a tolerance the stopping rule alone would not reach sooner.
  Vector w(n, 0.0);
  w[0] = 1, w[10] = -2, w[40] = 0.5;
  LanczosSqrt tight(n, withTolerance(doubleBuild ? 1e-13 : 2e-6), stream);
  const Sample t = lanczosSqrt(tight, op.matvec(), w);
  Vector reference(n, 0.0);
  for (int i : {0, 10, 40}) reference[i] = std::sqrt(d[i]) * w[i];
  EXPECT_LE(t.result.iterations, 4);
  EXPECT_LT(relativeError(t.x, reference), doubleBuild ? 1e-12 : 1e-5);

  // A dense eigenvector, rounded to `real`: invariant to rounding, one or two iterations, no NaN.
  std::mt19937 gen(1);
  const SymmetricMatrix a = randomSpd(50, 0.1, 10, gen);
  DeviceOperator dense = DeviceOperator::fromDense(a.dense(), 50, stream);
  Vector q(50);
  for (int i = 0; i < 50; ++i) q[i] = a.q[std::size_t(i) * 50 + 3];
  LanczosSqrt solver50(50, LanczosSqrt::Parameters{}, stream);
  const Sample e = lanczosSqrt(solver50, dense.matvec(), q);
  EXPECT_LE(e.result.iterations, 2);
  EXPECT_LT(relativeError(e.x, a.powerTimes(q)), errorBound(1e-3));
}

TEST(Lanczos, ZeroVectorGivesZeroWithoutIterating) {
  const int n = 16;
  const Stream stream;  // the default stream
  DeviceOperator op = DeviceOperator::diagonal(Vector(n, 2.0), stream);
  LanczosSqrt solver(n);
  DeviceBuffer<real> in(std::vector<real>(n, 0)), out(std::vector<real>(n, 7));
  const LanczosSqrt::Result r = solver.compute(op.matvec(), in.data(), out.data());
  synchronizeDevice();
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(op.calls, 0);
  for (real x : out.toHost()) EXPECT_EQ(x, 0);

  const real inf = std::numeric_limits<real>::infinity();
  DeviceBuffer<real> bad(std::vector<real>(n, inf));
  EXPECT_THROW(solver.compute(op.matvec(), bad.data(), out.data()), InvalidArgument);  // a non-finite input
}

TEST(Lanczos, BasisIsKeptAcrossCallsAndTheResultMayOverwriteTheInput) {
  const Stream stream = Stream::create();
  std::mt19937 gen(17);
  const int n = 150;
  const SymmetricMatrix a = randomSpd(n, 0.1, 10, gen);
  DeviceOperator op = DeviceOperator::fromDense(a.dense(), n, stream);
  LanczosSqrt solver(n, withTolerance(1e-4), stream);
  EXPECT_EQ(solver.basisCapacity(), 0);  // nothing before the first call
  const Vector v = gaussianVector(n, gen);
  const Sample first = lanczosSqrt(solver, op.matvec(), v);
  const int capacity = solver.basisCapacity();
  EXPECT_GE(capacity, first.result.iterations);
  EXPECT_LE(capacity, 2 * first.result.iterations + 16);

  for (int call = 0; call < 5; ++call) {  // same size and difficulty: no growth, same answer
    const Vector u = gaussianVector(n, gen);
    DeviceBuffer<real> buffer(toReal(u));
    const LanczosSqrt::Result r = solver.compute(op.matvec(), buffer.data(), buffer.data());  // in place
    stream.synchronize();
    const std::vector<real> x = buffer.toHost();
    EXPECT_LT(relativeError(Vector(x.begin(), x.end()), a.powerTimes(u)), errorBound(1e-4));
    EXPECT_LE(r.iterations, capacity);
    EXPECT_EQ(solver.basisCapacity(), capacity);
  }
  const Sample again = lanczosSqrt(solver, op.matvec(), v);
  EXPECT_EQ(again.result.iterations, first.result.iterations);
  EXPECT_EQ(again.x, first.x);  // deterministic: no atomics in the reductions
}

TEST(Lanczos, TridiagonalEigenSolverMatchesKnownSpectra) {
  // tridiag(-1, 2, -1) of order m: eigenvalues 2 - 2 cos(k pi / (m + 1)), k = 1 .. m.
  for (int m : {1, 2, 7, 100}) {
    const std::vector<double> diagonal(m, 2.0), off(std::max(m - 1, 0), -1.0);
    std::vector<double> values, vectors;
    symmetricTridiagonalEigen(diagonal, off, values, vectors);
    ASSERT_EQ(int(values.size()), m);
    std::vector<double> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    const double pi = std::acos(-1.0);
    for (int k = 0; k < m; ++k) EXPECT_NEAR(sorted[k], 2 - 2 * std::cos((k + 1) * pi / (m + 1)), 1e-13);
    // T z_k = lambda_k z_k and Z^T Z = I
    for (int k = 0; k < m; ++k) {
      for (int i = 0; i < m; ++i) {
        double tz = diagonal[i] * vectors[i * m + k];
        if (i > 0) tz += off[i - 1] * vectors[(i - 1) * m + k];
        if (i < m - 1) tz += off[i] * vectors[(i + 1) * m + k];
        EXPECT_NEAR(tz, values[k] * vectors[i * m + k], 1e-12);
      }
      for (int l = 0; l < m; ++l) {
        double p = 0;
        for (int i = 0; i < m; ++i) p += vectors[i * m + k] * vectors[i * m + l];
        EXPECT_NEAR(p, k == l ? 1.0 : 0.0, 1e-12);
      }
    }
  }
  // Decoupled blocks (a zero off-diagonal entry) and a graded matrix.
  std::vector<double> values, vectors;
  symmetricTridiagonalEigen({3, 1, 5, 2}, {0.5, 0, 1e-9}, values, vectors);
  std::sort(values.begin(), values.end());
  const double r = std::sqrt(1 + 0.25);  // the block [[3, .5], [.5, 1]]: 2 -+ sqrt(1 + 1/4)
  EXPECT_NEAR(values[0], 2 - r, 1e-13);
  EXPECT_NEAR(values[3], 5, 1e-13);
  EXPECT_NEAR(values[2], 2 + r, 1e-13);
  EXPECT_NEAR(values[1], 2, 1e-13);
  symmetricTridiagonalEigen({1e6, 1, 1e-6}, {1e2, 1e-3}, values, vectors);
  for (double l : values) EXPECT_TRUE(std::isfinite(l));
}

