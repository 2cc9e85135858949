#pragma once
// Dense double-precision forms of the SD resistance model R = 𝔐⁻¹ + R^nf for the tests of the
// solver and the SEASD integrator: 11N x 11N matrices interleaved per sphere, rows [F T S] and
// columns [U W x_E] (NearFieldResistance.h, GrandMobilityFTS.h).
#include <Eigen/Dense>
#include <vector>

#include "Interactor/FreeSpaceFTSMobility.h"
#include "Interactor/lubrication/NearFieldResistance.h"
#include "core/ParticleData.h"

namespace stokesian::testing {

// R^nf (or R^exact) of an assembled NearFieldResistance.
inline Eigen::MatrixXd denseNearField(const NearFieldResistance& R) {
  const lubrication::NearFieldMatrixHost h = R.toHost();
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(11 * h.n, 11 * h.n);
  for (int i = 0; i < h.n; ++i)
    for (int k = h.rowStart[i]; k < h.rowStart[i + 1]; ++k) {
      const int j = h.column[k];
      for (int a = 0; a < 6; ++a) {
        for (int b = 0; b < 6; ++b) D(11 * i + a, 11 * j + b) = h.fu[k * 36 + 6 * a + b];
        for (int b = 0; b < 5; ++b) D(11 * i + a, 11 * j + 6 + b) = h.fe[k * 30 + 5 * a + b];
      }
      for (int a = 0; a < 5; ++a) {
        for (int b = 0; b < 6; ++b) D(11 * i + 6 + a, 11 * j + b) = h.su[k * 30 + 6 * a + b];
        for (int b = 0; b < 5; ++b) D(11 * i + 6 + a, 11 * j + 6 + b) = h.se[k * 25 + 5 * a + b];
      }
    }
  return D;
}

// 𝔐 of FreeSpaceFTSMobility (rows [U W E], columns [F T S]) for the particles' positions and radii
// in storage order.
inline Eigen::MatrixXd denseFreeSpaceMobility(ParticleData& particles, double eta) {
  const std::vector<Real3> x = particles.positions().toHost();
  const std::vector<real> a = particles.radii().toHost();
  std::vector<Double3> p;
  for (const Real3& r : x) p.push_back({double(r.x), double(r.y), double(r.z)});
  const FreeSpaceFTSMobility M(p, std::vector<double>(a.begin(), a.end()), eta);
  const std::vector<double> d = M.dense();
  const int D = 11 * int(x.size());
  Eigen::MatrixXd out(D, D);
  for (int r = 0; r < D; ++r)
    for (int c = 0; c < D; ++c) out(r, c) = d[std::size_t(r) * D + c];
  return out;
}

}  // namespace stokesian::testing
