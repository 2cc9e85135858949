#pragma once
// Axisymmetric Stokes flow past K rigid spheres centred on the z axis, solved numerically to
// spectral accuracy: an exact reference for two- and three-sphere problems (test_pressure_moments,
// the SD three-sphere test). Lamb's singular solutions of order n = 1..N about every sphere
// (pressure harmonics A_n r^-n-1 P_n and potential harmonics B_n r^-n-1 P_n), optional point
// sources (the flow of SEASD Eq. (24)), the boundary data on each sphere projected on Legendre
// modes by Gauss quadrature, the other spheres' fields included by evaluating them on that
// sphere's nodes (no re-expansion formulas), one dense solve. Viscosity 1; host code, double.
// Checked (test_pressure_moments) against the Jeffrey–Onishi X^A functions to 1e-7.
#include <cmath>
#include <functional>
#include <utility>
#include <vector>

namespace stokesian::reference {

// Legendre P_n(x) and P_n'(x), n = 0..N.
inline void legendre(int N, double x, std::vector<double>& P, std::vector<double>& dP) {
  P.assign(N + 1, 0.0);
  dP.assign(N + 1, 0.0);
  P[0] = 1;
  if (N >= 1) P[1] = x, dP[1] = 1;
  for (int n = 1; n < N; ++n) {
    P[n + 1] = ((2 * n + 1) * x * P[n] - n * P[n - 1]) / (n + 1);
    dP[n + 1] = dP[n - 1] + (2 * n + 1) * P[n];
  }
}

// m-point Gauss–Legendre nodes and weights on [-1, 1].
inline void gaussLegendre(int m, std::vector<double>& xs, std::vector<double>& ws) {
  const double pi = 3.14159265358979323846;
  xs.clear(), ws.clear();
  std::vector<double> P, dP;
  for (int i = 1; i <= m; ++i) {
    double x = std::cos(pi * (i - 0.25) / (m + 0.5));
    for (int it = 0; it < 100; ++it) {
      legendre(m, x, P, dP);
      const double dx = P[m] / dP[m];
      x -= dx;
      if (std::fabs(dx) < 1e-16) break;
    }
    legendre(m, x, P, dP);
    xs.push_back(x), ws.push_back(2 / ((1 - x * x) * dP[m] * dP[m]));
  }
}

struct AxisymmetricSpheres {
  static constexpr double pi = 3.14159265358979323846, mu = 1.0;
  std::vector<double> a, zc;  // radii and centres z_k on the axis
  int N;
  std::vector<std::vector<double>> A, B;
  std::vector<double> source;  // v = source_k (x - x_k)/|x - x_k|^3

  AxisymmetricSpheres(std::vector<double> radii, std::vector<double> centres, int n)
      : a(std::move(radii)), zc(std::move(centres)), N(n), A(a.size()), B(a.size()), source(a.size(), 0.0) {}
  int size() const { return int(a.size()); }

  // (u_rho, u_z) of a unit basis term (kind 0: pressure, 1: potential) at local (rho, z).
  static void basis(int kind, int n, double rho, double z, const std::vector<double>& P, const std::vector<double>& dP,
                    double& vr, double& vz) {
    const double r = std::hypot(rho, z), c = z / r, s = rho / r;
    const double dth = -s * dP[n];
    double ur, ut;
    if (kind == 1) {
      ur = -(n + 1) * std::pow(r, -n - 2) * P[n];
      ut = std::pow(r, -n - 2) * dth;
    } else {
      const double al = (2.0 - n) / (2 * mu * n * (2 * n - 1)), be = (n + 1.0) / (mu * n * (2 * n - 1));
      ur = std::pow(r, -n) * P[n] * (-(n + 1) * al + be);
      ut = al * std::pow(r, -n) * dth;
    }
    vr = ur * s + ut * c;
    vz = ur * c - ut * s;
  }

  // The disturbance velocity (u_rho, u_z) at (rho, z).
  void velocity(double rho, double z, double& vr, double& vz) const {
    vr = vz = 0;
    std::vector<double> P, dP;
    for (int k = 0; k < size(); ++k) {
      const double zl = z - zc[k], r = std::hypot(rho, zl);
      legendre(N, zl / r, P, dP);
      for (int n = 1; n <= N; ++n) {
        double br, bz;
        basis(0, n, rho, zl, P, dP, br, bz);
        vr += A[k][n] * br, vz += A[k][n] * bz;
        basis(1, n, rho, zl, P, dP, br, bz);
        vr += B[k][n] * br, vz += B[k][n] * bz;
      }
      const double r3 = r * r * r;
      vr += source[k] * rho / r3, vz += source[k] * zl / r3;
    }
  }

  // The pressure of sphere k's singular solutions at (rho, z).
  double pressureOf(int k, double rho, double z) const {
    const double zl = z - zc[k], r = std::hypot(rho, zl);
    std::vector<double> P, dP;
    legendre(N, zl / r, P, dP);
    double p = 0;
    for (int n = 1; n <= N; ++n) p += A[k][n] * std::pow(r, -n - 1) * P[n];
    return p;
  }

  // target(k, rho, z_local, vr, vz): the required disturbance velocity on sphere k's surface
  // (rigid-body motion minus the ambient flow, minus the sources' flow).
  void solve(const std::function<void(int, double, double, double&, double&)>& target) {
    const int K = size();
    std::vector<double> xs, ws;
    gaussLegendre(2 * N + 8, xs, ws);
    const int nq = int(xs.size());
    std::vector<std::vector<double>> LP(nq), LdP(nq);
    for (int i = 0; i < nq; ++i) legendre(N, xs[i], LP[i], LdP[i]);
    auto idx = [&](int k, int kind, int n) { return (k * 2 + kind) * N + (n - 1); };
    const int M = 2 * K * N;
    // Response (A, B) of sphere k to surface data (radial ur_i, tangential ut_i at the nodes).
    auto respond = [&](int k, const std::vector<double>& ur, const std::vector<double>& ut, double* outA, double* outB) {
      for (int n = 1; n <= N; ++n) {
        double gr = 0, gt = 0;
        for (int i = 0; i < nq; ++i) {
          const double s = std::sqrt(1 - xs[i] * xs[i]);
          gr += (2 * n + 1) / 2.0 * ws[i] * ur[i] * LP[i][n];
          gt += (2 * n + 1) / (2.0 * n * (n + 1)) * ws[i] * ut[i] * (-s * LdP[i][n]);
        }
        const double An = std::pow(a[k], n) * mu * n * (2 * n - 1) / (n + 1) * (gr + (n + 1) * gt);
        outA[n - 1] = An;
        outB[n - 1] = (gt - (2.0 - n) / (2 * mu * n * (2 * n - 1)) * An * std::pow(a[k], -n)) * std::pow(a[k], n + 2);
      }
    };
    std::vector<double> Mat(std::size_t(M) * (M + 1), 0.0);
    auto at = [&](int i, int j) -> double& { return Mat[std::size_t(i) * (M + 1) + j]; };
    std::vector<double> ur(nq), ut(nq), oA(N), oB(N);
    for (int k = 0; k < K; ++k) {
      for (int i = 0; i < nq; ++i) {  // right-hand side
        const double x = xs[i], s = std::sqrt(1 - x * x);
        double vr, vz;
        target(k, a[k] * s, a[k] * x, vr, vz);
        ur[i] = vr * s + vz * x, ut[i] = vr * x - vz * s;
      }
      respond(k, ur, ut, oA.data(), oB.data());
      for (int n = 1; n <= N; ++n) at(idx(k, 0, n), M) = oA[n - 1], at(idx(k, 1, n), M) = oB[n - 1];
      for (int o = 0; o < K; ++o) {  // coupling to every other sphere's basis
        if (o == k) continue;
        std::vector<std::vector<double>> vur(2 * N, std::vector<double>(nq)), vut(2 * N, std::vector<double>(nq));
        std::vector<double> P, dP;
        for (int i = 0; i < nq; ++i) {
          const double x = xs[i], s = std::sqrt(1 - x * x);
          const double rho = a[k] * s, zl = a[k] * x + zc[k] - zc[o];
          legendre(N, zl / std::hypot(rho, zl), P, dP);
          for (int kind = 0; kind < 2; ++kind)
            for (int n = 1; n <= N; ++n) {
              double vr, vz;
              basis(kind, n, rho, zl, P, dP, vr, vz);
              vur[kind * N + n - 1][i] = vr * s + vz * x, vut[kind * N + n - 1][i] = vr * x - vz * s;
            }
        }
        for (int kind = 0; kind < 2; ++kind)
          for (int n = 1; n <= N; ++n) {
            respond(k, vur[kind * N + n - 1], vut[kind * N + n - 1], oA.data(), oB.data());
            for (int m = 1; m <= N; ++m) {
              at(idx(k, 0, m), idx(o, kind, n)) += oA[m - 1];
              at(idx(k, 1, m), idx(o, kind, n)) += oB[m - 1];
            }
          }
      }
    }
    for (int i = 0; i < M; ++i) at(i, i) += 1;
    // Rescale the unknowns by their natural size (A ~ a^n, B ~ a^(n+2)): D^-1 (I + T) D y = D^-1 b.
    std::vector<double> D(M);
    for (int k = 0; k < K; ++k)
      for (int n = 1; n <= N; ++n) D[idx(k, 0, n)] = std::pow(a[k], n), D[idx(k, 1, n)] = std::pow(a[k], n + 2);
    for (int i = 0; i < M; ++i) {
      for (int j = 0; j < M; ++j) at(i, j) *= D[j] / D[i];
      at(i, M) /= D[i];
    }
    for (int c = 0; c < M; ++c) {  // Gaussian elimination with partial pivoting
      int piv = c;
      for (int i = c + 1; i < M; ++i)
        if (std::fabs(at(i, c)) > std::fabs(at(piv, c))) piv = i;
      if (piv != c)
        for (int j = 0; j <= M; ++j) std::swap(at(c, j), at(piv, j));
      for (int i = c + 1; i < M; ++i) {
        const double f = at(i, c) / at(c, c);
        if (f != 0)
          for (int j = c; j <= M; ++j) at(i, j) -= f * at(c, j);
      }
    }
    std::vector<double> x(M);
    for (int i = M - 1; i >= 0; --i) {
      double v = at(i, M);
      for (int j = i + 1; j < M; ++j) v -= at(i, j) * x[j];
      x[i] = v / at(i, i);
    }
    for (int i = 0; i < M; ++i) x[i] *= D[i];
    for (int k = 0; k < K; ++k) {
      A[k].assign(N + 1, 0.0), B[k].assign(N + 1, 0.0);
      for (int n = 1; n <= N; ++n) A[k][n] = x[idx(k, 0, n)], B[k][n] = x[idx(k, 1, n)];
    }
  }

  // Hydrodynamic force on sphere k along +z (Lamb: F = -4 pi grad(r^3 p_{-2})).
  double force(int k) const { return -4 * pi * A[k][1]; }
  // S_k = -oint (x - x_k).sigma.n dS = -(16/3) pi mu a^3 E_own + 4 pi a^3 p_others(x_k).
  double pressureMomentViaIdentity(int k, double ownExpansion) const {
    double p = 0;
    for (int o = 0; o < size(); ++o)
      if (o != k) p += pressureOf(o, 0, zc[k]);
    return -16.0 / 3 * pi * mu * std::pow(a[k], 3) * ownExpansion + 4 * pi * std::pow(a[k], 3) * p;
  }
  // The same by integrating -x.sigma.n = -a(-p + 2 mu du_r/dr) over the surface (FD in r).
  double pressureMomentDirect(int k) const {
    std::vector<double> xs, ws;
    gaussLegendre(48, xs, ws);
    const double h = 1e-5;
    double S = 0;
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const double x = xs[i], s = std::sqrt(1 - x * x);
      auto urad = [&](double r) {
        double vr, vz;
        velocity(r * s, r * x + zc[k], vr, vz);
        return vr * s + vz * x;
      };
      const double dur = (urad(a[k] + h) - urad(a[k] - h)) / (2 * h);
      double p = 0;
      for (int o = 0; o < size(); ++o) p += pressureOf(o, a[k] * s, a[k] * x + zc[k]);
      S += ws[i] * 2 * pi * a[k] * a[k] * (-a[k] * (-p + 2 * mu * dur));
    }
    return S;
  }
};

}  // namespace stokesian::reference
