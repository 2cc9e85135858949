#pragma once
// The near-field Brownian force of SEASD (Wang & Brady, JCP 2016, Sec. 4.3, Eqs. (69)-(70); the
// pairwise construction of Banchio & Brady 2003 [39]): forces and torques F^{B,nf} (6 per
// particle, exerted BY the particle ON the fluid like R^nf's rows) with zero mean and covariance
//     <F^{B,nf} F^{B,nf}> = (2 kT/dt) R^nf_FU,
// built pair by pair. R^nf_FU = sum_p R_p, where R_p is the 12x12 FU block that NearFieldResistance
// adds for pair p (exact two-body resistance minus the inverted two-body far field; its blocks
// (i,i), (i,j), (j,i), (j,j)), so with L_p L_p^T = R_p and independent 12-vectors psi_p ~ N(0, I),
//     F^{B,nf} = sqrt(2 kT/dt) sum_p L_p psi_p
// has exactly that covariance. The caller passes amplitude = sqrt(2 kT/dt).
//
// R_p (pairForceTorqueResistance) comes from the functions NearFieldResistance assembles with
// (pairScalarsFTS, pairBlockFTS), rows of each sphere from its own view as in the assembly, then
// symmetrised (their asymmetry is the rounding of the lambda <-> 1/lambda table look-ups).
// L_p = V sqrt(max(Lambda, 0)) V^T, the principal square root, from a cyclic Jacobi eigen-
// decomposition in double: unlike V sqrt(Lambda) it does not depend on the eigenvector basis
// chosen inside degenerate eigenspaces (the pair's transverse directions are degenerate), so
// rounding differences between backends or storage orders change the noise by rounding only.
// Negative eigenvalues (R_p not positive semidefinite) are clipped to zero and counted
// (Statistics): the covariance is then (2 kT/dt) sum_p R_p^+ instead.
//
// Positive semidefiniteness (test PairResistanceIsPositiveDefinite): with the default
// ResistanceTables R_p is positive definite over s in (2, 4] for size ratios 1..8 (either sphere
// the larger), lambda_min/lambda_max >= ~2e-11 (at contact, xi = minimumGap, ratio 8; 4e-10 for
// ratio 4; ~1e-2 .. 3e-5 at s = 4), so nothing is clipped there. With SEASD's bare near-contact
// forms (tables blendNearContact = false) it is NOT: R_p is indefinite just below the join s = 2.1
// (from s ~ 2.05 at ratio 1, ~ 2.015 at ratio 4; lambda_min/lambda_max down to -1.5e-2 at ratio 4),
// where the clipping statistics report it (test ClippedPairsAreCounted).
//
// Noise keying: psi_p from Philox keyed by (seed, step, pair), the pair named by the particle ids
// (stable under sorting) of its two spheres, so both backends and any storage order draw the same
// psi_p. Sphere 1 of the pair is the one with the smaller id: the counter index is its id, the
// key mixes the seed with the larger id (an injective mix, so for one seed every pair has its own
// stream), and the purpose field (RandomPurpose::NearFieldBrownian) separates it from the library's other
// consumers at the same (seed, step).
//
// Parallel layout: one thread per particle walks its row of the assembled R^nf, recomputes L_p psi_p
// of each pair and keeps its own 6 rows, like NearFieldResistance's fill pass: no atomics,
// deterministic. Each pair is factorised by both of its threads (identically: both evaluate it
// from sphere 1's view), the price of having no pair list or atomics.
#include <cmath>
#include <cstdint>

#include "Interactor/lubrication/NearFieldResistance.h"
#include "utils/Backend.h"
#include "utils/Buffer.h"
#include "utils/Philox.h"
#include "utils/Vector.h"

namespace stokesian {
class ParticleData;
}

namespace stokesian::lubrication {


// Eigendecomposition of the symmetric n x n matrix a (row stride n, destroyed: its diagonal ends
// as the eigenvalues) by cyclic Jacobi rotations in double (Golub & Van Loan, Matrix Computations,
// 4th ed., Sec. 8.5): a = V diag(lambda) V^T, v row-major with the eigenvectors as columns. Sweeps
// until the off-diagonal Frobenius norm is below 1e-15 of the whole matrix's (Jacobi gives every
// eigenvalue to an absolute error of that order). Returns the number of sweeps, or -1 if maxSweeps
// did not converge (never observed: the convergence is quadratic; 12 x 12 takes < 10, see the test).
SK_INLINE int symmetricEigenJacobi(double* a, int n, double* v, double* lambda, int maxSweeps = 30) {
  double total = 0;
  for (int i = 0; i < n * n; ++i) total += a[i] * a[i];
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) v[i * n + j] = i == j ? 1 : 0;
  int sweeps = -1;
  for (int sweep = 0; sweep <= maxSweeps; ++sweep) {
    double off = 0;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) off += 2 * a[p * n + q] * a[p * n + q];
    if (off <= 1e-30 * total) {
      sweeps = sweep;
      break;
    }
    if (sweep == maxSweeps) break;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) {
        const double apq = a[p * n + q];
        if (apq == 0) continue;
        // Rotation in the (p, q) plane that zeroes a_pq: t = tan of the smaller angle.
        const double tau = (a[q * n + q] - a[p * n + p]) / (2 * apq);
        const double t = (tau >= 0 ? 1.0 : -1.0) / (fabs(tau) + sqrt(1 + tau * tau));
        const double c = 1 / sqrt(1 + t * t), s = t * c;
        for (int k = 0; k < n; ++k) {  // a <- a J (columns p, q)
          const double akp = a[k * n + p], akq = a[k * n + q];
          a[k * n + p] = c * akp - s * akq;
          a[k * n + q] = s * akp + c * akq;
        }
        for (int k = 0; k < n; ++k) {  // a <- J^T a (rows p, q)
          const double apk = a[p * n + k], aqk = a[q * n + k];
          a[p * n + k] = c * apk - s * aqk;
          a[q * n + k] = s * apk + c * aqk;
        }
        a[p * n + q] = a[q * n + p] = 0;
        for (int k = 0; k < n; ++k) {  // V <- V J
          const double vkp = v[k * n + p], vkq = v[k * n + q];
          v[k * n + p] = c * vkp - s * vkq;
          v[k * n + q] = s * vkp + c * vkq;
        }
      }
  }
  for (int i = 0; i < n; ++i) lambda[i] = a[i * n + i];
  return sweeps;
}

// R_p: the 12x12 FU block NearFieldResistance adds for a pair, rows [F1 T1 F2 T2], columns
// [U1 W1 U2 W2] (sphere 1 of radius a1, sphere 2 of radius a2 at x1 + r d, s = 2r/(a1 + a2),
// viscosity eta). Sphere 1's rows from its view (lambda = a2/a1, d) and sphere 2's from its own
// (a1/a2, -d), as the assembly's threads build them; then symmetrised.
SK_INLINE void pairForceTorqueResistance(const ResistanceTableView& table, bool subtractFarField, double s, double a1,
                                         double a2, double eta, Vec3d d, double out[12][12]) {
  const ResistanceScalarsFTS view1 = pairScalarsFTS(table, s, a2 / a1, subtractFarField);
  const ResistanceScalarsFTS view2 = pairScalarsFTS(table, s, a1 / a2, subtractFarField);
  const Vec3d minusD{-d.x, -d.y, -d.z};
  double block[11][11];
  for (int row = 0; row < 2; ++row)
    for (int column = 0; column < 2; ++column) {
      // pairBlockFTS's (0, 1) block is the coupling to the other sphere of that view.
      const int other = row == column ? 0 : 1;
      if (row == 0) pairBlockFTS(view1, 0, other, a1, a2, eta, d, block);
      else pairBlockFTS(view2, 0, other, a2, a1, eta, minusD, block);
      for (int a = 0; a < 6; ++a)
        for (int b = 0; b < 6; ++b) out[6 * row + a][6 * column + b] = block[a][b];
    }
  for (int a = 0; a < 12; ++a)
    for (int b = a + 1; b < 12; ++b) out[a][b] = out[b][a] = 0.5 * (out[a][b] + out[b][a]);
}

// The pair's noise L_p psi_p (12: [F1 T1 F2 T2]) with L_p = V sqrt(max(Lambda, 0)) V^T, and R_p's
// extreme eigenvalues (before clipping) for the statistics.
struct PairNoise {
  double value[12];
  double smallestEigenvalue, largestEigenvalue;
};

SK_INLINE PairNoise pairBrownianNoise(const double R[12][12], const double psi[12]) {
  double a[144], v[144], lambda[12];
  for (int i = 0; i < 12; ++i)
    for (int j = 0; j < 12; ++j) a[12 * i + j] = R[i][j];
  symmetricEigenJacobi(a, 12, v, lambda);
  PairNoise out;
  out.smallestEigenvalue = out.largestEigenvalue = lambda[0];
  double w[12];  // sqrt(Lambda^+) V^T psi
  for (int k = 0; k < 12; ++k) {
    out.smallestEigenvalue = fmin(out.smallestEigenvalue, lambda[k]);
    out.largestEigenvalue = fmax(out.largestEigenvalue, lambda[k]);
    double projection = 0;
    for (int i = 0; i < 12; ++i) projection += v[12 * i + k] * psi[i];
    w[k] = sqrt(fmax(lambda[k], 0.0)) * projection;
  }
  for (int i = 0; i < 12; ++i) {
    double sum = 0;
    for (int k = 0; k < 12; ++k) sum += v[12 * i + k] * w[k];
    out.value[i] = sum;
  }
  return out;
}

// psi_p of the pair of particle ids firstId < secondId (Philox, keying in the header comment).
SK_INLINE void pairNoiseSample(std::uint64_t seed, std::uint64_t step, int firstId, int secondId, double psi[12]) {
  // Multiplication by an odd constant is a bijection of 64-bit words: distinct secondIds give
  // distinct keys for one seed.
  const std::uint64_t key = seed ^ (std::uint64_t(std::uint32_t(secondId)) * 0x9E3779B97F4A7C15ull);
  Philox rng(key, step, std::uint32_t(firstId), RandomPurpose::NearFieldBrownian);
  for (int k = 0; k < 12; k += 4) {
    const Real4 g = rng.normal4();
    psi[k] = g.x, psi[k + 1] = g.y, psi[k + 2] = g.z, psi[k + 3] = g.w;
  }
}

}  // namespace stokesian::lubrication

namespace stokesian {

class NearFieldBrownianForce {
 public:
  // Of the last compute(): pairs within the cutoff, pairs with a negative eigenvalue of R_p
  // (clipped), and the most negative eigenvalue relative to the largest of its pair, min over
  // the pairs of lambda_min/lambda_max (0 when no pair was clipped).
  struct Statistics {
    std::int64_t pairs = 0;
    std::int64_t clippedPairs = 0;
    double mostNegativeEigenvalueRatio = 0;
  };

  explicit NearFieldBrownianForce(ParticleData& particles);

  // WRITES F^{B,nf} (forces and torques, N each, storage order) for the current configuration:
  // nearField must have been assembled (NearFieldResistance::assemble) for the current positions
  // and storage order. amplitude = sqrt(2 kT/dt) (>= 0). Keyed by (seed, step): the same arguments
  // give the same forces on either backend and in any storage order.
  void compute(const NearFieldResistance& nearField, std::uint64_t seed, std::uint64_t step, double amplitude,
               DeviceBuffer<Real3>& force, DeviceBuffer<Real3>& torque);

  // Reduces the last compute()'s per-pair statistics (synchronises the stream).
  Statistics lastStatistics() const;

 private:
  ParticleData* particles_;
  // Per particle, over the pairs it is sphere 1 of: their number, the clipped ones among them and
  // the most negative lambda_min/lambda_max of the clipped ones (0 if none).
  DeviceBuffer<int> pairs_, clippedPairs_;
  DeviceBuffer<double> mostNegativeRatio_;
};

}  // namespace stokesian
