#pragma once
// Helpers for the lubrication tests (host, double).
#include <array>
#include <cmath>
#include <cstddef>

#include "Interactor/lubrication/ResistanceTables.h"

namespace stokesian::testing {

// Whether the Cholesky factorisation of the symmetric A succeeds (A positive definite).
template <std::size_t N>
bool choleskySucceeds(std::array<std::array<double, N>, N> A) {
  for (std::size_t j = 0; j < N; ++j) {
    double dsum = A[j][j];
    for (std::size_t k = 0; k < j; ++k) dsum -= A[j][k] * A[j][k];
    if (!(dsum > 0)) return false;
    const double l = std::sqrt(dsum);
    A[j][j] = l;
    for (std::size_t i = j + 1; i < N; ++i) {
      double v = A[i][j];
      for (std::size_t k = 0; k < j; ++k) v -= A[i][k] * A[j][k];
      A[i][j] = v / l;
    }
  }
  return true;
}

// The default tables, built once per test program.
inline const lubrication::ResistanceTables& defaultTables() {
  static const lubrication::ResistanceTables t{};
  return t;
}

using lubrication::PairScalarsFT;
using lubrication::ResistanceTableView;
using lubrication::Vec3d;

using Mat12 = std::array<std::array<double, 12>, 12>;

// The 12x12 pair resistance (rows/cols U1, U2, W1, W2) assembled from the row functions of both
// spheres, exactly as the interactor's two threads do: sphere 1 with lambda and d, sphere 2 with
// 1/lambda and -d. a1 = 1, a2 = lambda, eta = 1, d = e(theta, phi).
inline Mat12 assembleForceTorque(const ResistanceTableView& v, double s, double lam, bool subtract, Vec3d d) {
  const PairScalarsFT c1 = v.scalars(s, lam, subtract), c2 = v.scalars(s, 1 / lam, subtract);
  Mat12 M{};
  const Vec3d md{-d.x, -d.y, -d.z};
  for (int col = 0; col < 12; ++col) {
    double x[12] = {};
    x[col] = 1;
    const Vec3d U1{x[0], x[1], x[2]}, U2{x[3], x[4], x[5]}, W1{x[6], x[7], x[8]}, W2{x[9], x[10], x[11]};
    Vec3d F1, L1, F2, L2;
    rowOneForceTorque(c1, 1, lam, 1, d, U1, U2, W1, W2, F1, L1);
    rowOneForceTorque(c2, lam, 1, 1, md, U2, U1, W2, W1, F2, L2);
    const double out[12] = {F1.x, F1.y, F1.z, F2.x, F2.y, F2.z, L1.x, L1.y, L1.z, L2.x, L2.y, L2.z};
    for (int row = 0; row < 12; ++row) M[row][col] = out[row];
  }
  return M;
}

}  // namespace stokesian::testing
