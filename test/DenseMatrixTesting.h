#pragma once
// Small dense-matrix checks shared by the mobility tests (test_grand_mobility, test_ewald_fts,
// test_dp_fcm_mobility), symmetry, and positive definiteness by Cholesky, and the random
// orthogonal matrices and host vector helpers of the Krylov solver tests (test_lanczos, test_gmres).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <random>
#include <vector>

namespace stokesian::testing {

inline std::vector<double> gaussianVector(int n, std::mt19937& gen) {
  std::normal_distribution<double> normal;
  std::vector<double> v(n);
  for (double& x : v) x = normal(gen);
  return v;
}
inline double norm(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s);
}
// ||x - reference|| / ||reference||
inline double relativeError(const std::vector<double>& x, const std::vector<double>& reference) {
  double d = 0;
  for (std::size_t i = 0; i < x.size(); ++i) d += (x[i] - reference[i]) * (x[i] - reference[i]);
  return std::sqrt(d) / norm(reference);
}

// A random n x n orthogonal matrix (row-major; columns orthonormal): Gram–Schmidt, twice, on
// Gaussian columns.
inline std::vector<double> randomOrthogonal(int n, std::mt19937& gen) {
  std::normal_distribution<double> normal;
  std::vector<double> q(std::size_t(n) * n);
  for (double& x : q) x = normal(gen);
  auto at = [&](int i, int k) -> double& { return q[std::size_t(i) * n + k]; };
  for (int k = 0; k < n; ++k) {
    for (int pass = 0; pass < 2; ++pass)
      for (int l = 0; l < k; ++l) {
        double p = 0;
        for (int i = 0; i < n; ++i) p += at(i, l) * at(i, k);
        for (int i = 0; i < n; ++i) at(i, k) -= p * at(i, l);
      }
    double s = 0;
    for (int i = 0; i < n; ++i) s += at(i, k) * at(i, k);
    s = std::sqrt(s);
    for (int i = 0; i < n; ++i) at(i, k) /= s;
  }
  return q;
}

// Cholesky A = L L^T of the symmetric m x m row-major A (a copy); false if a pivot is <= 0.
// smallestPivot: min_k L_kk² (it reaches 0 as the matrix loses definiteness).
inline bool cholesky(std::vector<double> A, int m, double& smallestPivot) {
  smallestPivot = INFINITY;
  for (int k = 0; k < m; ++k) {
    double pivot = A[std::size_t(k) * m + k];
    for (int p = 0; p < k; ++p) pivot -= A[std::size_t(k) * m + p] * A[std::size_t(k) * m + p];
    if (!(pivot > 0)) return false;
    smallestPivot = std::min(smallestPivot, pivot);
    const double l = std::sqrt(pivot);
    A[std::size_t(k) * m + k] = l;
    for (int i = k + 1; i < m; ++i) {
      double s = A[std::size_t(i) * m + k];
      for (int p = 0; p < k; ++p) s -= A[std::size_t(i) * m + p] * A[std::size_t(k) * m + p];
      A[std::size_t(i) * m + k] = s / l;
    }
  }
  return true;
}

// Of an assembled m x m row-major mobility M: max|M - M^T|, max|M|, and the Cholesky of its
// symmetric part (M + M^T)/2 (positive definite? smallest pivot).
struct SymmetryCheck {
  double asymmetry = 0, scale = 0, smallestPivot = 0;
  bool positiveDefinite = false;
};
inline SymmetryCheck checkSymmetryAndDefiniteness(const std::vector<double>& M, int m) {
  SymmetryCheck c;
  std::vector<double> symmetric(M);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      const double a = M[std::size_t(i) * m + j], b = M[std::size_t(j) * m + i];
      c.asymmetry = std::max(c.asymmetry, std::fabs(a - b));
      c.scale = std::max(c.scale, std::fabs(a));
      symmetric[std::size_t(i) * m + j] = 0.5 * (a + b);
    }
  c.positiveDefinite = cholesky(symmetric, m, c.smallestPivot);
  return c;
}

}  // namespace stokesian::testing
