#pragma once
// Near-field (lubrication) resistance at force-torque-stresslet (FTS) level for polydisperse
// spheres, SEASD style (Wang & Brady, JCP 2016, Sec. 4.1, Eqs. 53-55):
//     R = M^-1 + R^nf,   R^nf = sum over pairs (R^exact_2body - (M^ff_2body)^-1),  s < cutoff,
// assembled as block-sparse matrices for a later SEASD solver.
//
// Per-particle vectors (11 per particle, split into the 6 + 5 parts below):
//     x = [U - U^inf (3), Omega - Omega^inf (3) | -E^inf (5)],   y = R x = [F (3), T (3) | S (5)],
// F, T, S exerted BY the particle ON the fluid (the hydrodynamic force on the particle is -F;
// SEASD Eq. 54: F^H = -R_FU U + R_FE E^inf). Stresslets and strain rates are 5-vectors in the
// orthonormal basis of utils/SymmetricTraceless.h (e1 = (xx - yy)/sqrt2, e2 = (2zz - xx - yy)/sqrt6,
// e3 = (xy + yx)/sqrt2, e4 = (xz + zx)/sqrt2, e5 = (yz + zy)/sqrt2); orthonormality keeps the
// matrix symmetric and y.x the dissipation. Matching convention of the far field
// (Interactor/GrandMobilityFTS.h): [U - U^inf; Omega - Omega^inf; -E^inf] = M [F; T; S].
//
// Two-sphere resistance (Kim & Karrila 1991 Ch. 11; Jeffrey & Onishi 1984 Eq. 1.1 [JO84];
// Jeffrey 1992 Eqs. 1.2-1.4 [J92]). Sphere 1 = the row particle i, sphere 2 = j,
// lambda = a_j/a_i, d = (x_j - x_i)/r, s = 2r/(a_i + a_j). For alpha, beta in {1, 2}:
//     F_a = A_ab U_b + Bt_ab W_b + Gt_ab E_b,   T_a = B_ab U_b + C_ab W_b + Ht_ab E_b,
//     S_a = G_ab U_b + H_ab W_b + M_ab E_b      (E_b: the -E^inf entry of particle b),
//     A_ij = X^A d_i d_j + Y^A (delta_ij - d_i d_j),  C likewise,  B_ij = Y^B eps_ijk d_k,
//     G_ijk = X^G (d_i d_j - delta_ij/3) d_k + Y^G (d_i delta_jk + d_j delta_ik - 2 d_i d_j d_k),
//     H_ijk = Y^H (eps_ikl d_l d_j + eps_jkl d_l d_i),
//     M_ijkl = X^M d0_ijkl + Y^M d1_ijkl + Z^M d2_ijkl   (K&K Eq. 11.x, J92 Eq. 1.4),
//     Bt_ab = (B_ba)^T, Gt_ab = (G_ba)^T, Ht_ab = (H_ba)^T (reciprocal theorem).
// Contracted with the basis, w_m = e_m.d and q_m = d.e_m.d:
//     G: S_m = [X^G q_m d_k + 2 Y^G ((w_m)_k - q_m d_k)] U_k,   H: S_m = 2 Y^H (d x w_m)_k W_k,
//     M: S_m = [1.5 X^M q_m q_n + 2 Y^M (w_m.w_n - q_m q_n) + Z^M (delta_mn - 2 w_m.w_n + q_m q_n/2)] E_n.
// Normalisations (dimensionless scalars of ResistanceFunctions.h; checked against the inverted
// far-field mobility in test/test_near_field_resistance.cu): X^A, Y^A by 3 pi eta (a_a + a_b);
// Y^B, X^G, Y^G by pi eta (a_a + a_b)^2; X^C, Y^C, Y^H by pi eta (a_a + a_b)^3; X^M, Y^M, Z^M by
// (5 pi/6) eta (a_a + a_b)^3 (so that the 11 functions of an isolated sphere give 6 pi eta a,
// 8 pi eta a^3 and 20/3 pi eta a^3).
// lambda <-> 1/lambda (JO84 Eq. 1.6; J92 Sec. 2): F_22(lambda) = sigma F_11(1/lambda),
// F_21(lambda) = sigma F_12(1/lambda), sigma = (-1)^(number of d's in the tensor form): -1 for
// Y^B, X^G, Y^G, +1 for the others (Y^H, with two d's, included). Tested: symmetry of the matrix
// assembled row by row from both spheres' view, far-field leading terms derived by hand, and the
// comparison with the inverted RPY far field at s = 12, 24.
//
// Far field subtracted (SEASD: "without the far-field contributions", standard SD): the inverse
// of the 22x22 two-body FTS mobility built from GrandMobilityFTS.h (pairBlocksFTS, selfBlocksFTS),
// inverted per pair in double precision in the frame d = e_z, where it splits by symmetry into
// {U_z, E2} (4x4), {W_z} (2x2), {U_x, W_y, E4} (6x6) and {E1} (2x2) problems (the remaining ones
// are copies); the 22 scalars are read off the inverse, so the subtraction is done on the scalars.
//
// Pressure moment (SEASD Sec. 2.3 and Sec. 4.1: "the near-field part of the pressure moment is
// evaluated along with other parts of the stresslets using the near-field resistance functions").
// S^P_i is SEASD's S^H_i of Eq. (25), the scalar -oint (x - x_i).sigma.n dS (PressureMomentFunctions.h
// for its sign: an isolated sphere in an expansion E_c = div v^inf has S^P = -(16/3) pi eta a^3 E_c,
// the same "on the fluid" sense as F, S here). Inputs as above plus the expansion slot -E_c (one
// scalar per particle, the sign chosen like the -E^inf slot, so that the isolated-sphere coupling
// is +(16/3) pi eta a^3). Row of sphere 1 (= i) of a pair, lambda = a_j/a_i, d = (x_j - x_i)/r,
// q_m = d.e_m.d, from the six scalars XP, XQ, XT (11: data on sphere i, 12: data on sphere j):
//     S^P_1 = pi eta (2a1)^2 XP11 d.U1 + pi eta (a1+a2)^2 XP12 d.U2
//           - (5/3) pi eta (2a1)^3 XQ11 q.x_E1 - (5/3) pi eta (a1+a2)^3 XQ12 q.x_E2
//           + (2/3) pi eta (2a1)^3 XT11 x_C1 + (2/3) pi eta (a1+a2)^3 XT12 x_C2,
// x_E = -E^inf (5-vector; d.E^inf.d = -q.x_E), x_C = -E_c (PressureMomentFunctions.h's definition,
// there with E_s = d.E^inf.d and E_c). No W column (axisymmetry: a rotation about or normal to d
// gives no scalar). Only sphere 1's 11 and 12 functions are needed (each particle's row is built
// from its own view), so no lambda <-> 1/lambda relation enters the assembly.
// Far field subtracted (subtractFarField): the pressure moment the two-body far-field model gives,
// obtained, by SEASD's ordering rule (Sec. 2.3, below Eq. (31); Sec. 4.1), AFTER the incompressible
// F, T, S of the pair are known, NOT by inverting a joint mobility:
//  (1) incompressible input: the rigid-body data x (U, W, -E^inf) of the pair, plus, for the
//      expansion data, the source flow v_s of the sphere b carrying it (SEASD Eq. (24) = Eq. (26)
//      with the isolated pressure moment) seen at the other sphere c as a disturbance (Eq. (27):
//      Faxen laws with v'_c = v' + v_s), i.e. x_U,c = -v_s(x_c) = sigma a_b^3 E_c/(3 r^2) d
//      (sigma = +1 for c = 2, -1 for c = 1) and x_E,c = -e(v_s)(x_c) = -(a_b^3 E_c/r^3)(dd - I/3)
//      (the Faxen Laplacian corrections vanish: v_s is harmonic);
//  (2) [F, T, S] = (M^ff_2body)^-1 x, the same inverted 22x22 FTS mobility as the R^ff above;
//  (3) the pressure-moment Faxen law Eq. (28) with Eq. (31) (physical sign: F, S exerted on the
//      fluid, PressureMomentFunctions.h), only the other sphere 2 contributing to p'(x_1):
//      S^P_1 = (16/3) pi eta a1^3 x_C1 + 4 pi a1^3 p'_2(x_1),
//      4 pi a1^3 p'_2(x_1) = a1^3 [ F_2.(x1 - x2)/r^3 + 3 (x1 - x2).S_2.(x1 - x2)/r^5 ]
//                         = a1^3 [ -d.F_2/r^2 + 3 d.S_2.d/r^3 ]
//      (the rotlet and the Faxen-Laplacian terms of Eq. (17) carry no pressure).
// Only the axial {U_z, E2} block (d = e_z) enters, and d.S_2.d = (2/sqrt6) S_2,E2. This is the
// truncation at the F, S level of the identity S_a = -(16/3) pi mu a_a^3 E + 4 pi a_a^3 p_b(x_a)
// that the exact functions obey (PressureMomentFunctions.h), so R^exact - R^ff starts at the
// higher reflections; its leading terms are PressureMomentFunctions' pressureMomentLeadingFarField
// (tested). XT11 (-> 1 isolated) and its far field share the isolated part, which cancels in R^nf.
//
// Sparse layout (block CSR, "BSR", zero-based, one block row per particle in storage order):
//     rowStart[N + 1], column[nnzb]: the blocks of row i are k = rowStart[i] .. rowStart[i+1]-1,
//     column[k] ascending, the diagonal block (column i) always present (zero for a particle
//     without neighbours), an off-diagonal block (i, j) for every j with 0 < r_ij and
//     s_ij = 2 r_ij/(a_i + a_j) <= cutoff (minimum image). The pattern is symmetric.
//     Four value arrays share this pattern, each block dense row-major (double):
//         FU[k*36 + 6a + b]  (6x6: rows F, T; columns U, W),
//         FE[k*30 + 5a + b]  (6x5: rows F, T; columns E),
//         SU[k*30 + 6a + b]  (5x6: rows S; columns U, W),
//         SE[k*25 + 5a + b]  (5x5).
//     Three more (the pressure-moment rows, not symmetric with anything stored) share it too:
//         PU[k*6 + b]  (1x6: S^P from U, W; the W entries are zero),
//         PE[k*5 + b]  (1x5: S^P from -E^inf),
//         PC[k]        (1x1: S^P from -E_c, the XT coefficient of the pair),
//     so S^P = PU [U W] + PE (-E^inf) + PC (-E_c) (applyPressure).
//     Diagonal block (i, i) = sum over neighbours j of the "11" terms of pair (i, j); block (i, j) =
//     the "12" terms. The whole matrix is symmetric: FU(j, i) = FU(i, j)^T, SU(j, i) = FE(i, j)^T,
//     SE(j, i) = SE(i, j)^T. FU and SE are square-block BSR as cusparse<t>bsrmv takes them
//     (CUSPARSE_DIRECTION_ROW); FE and SU are general BSR (row block 6/5, column block 5/6,
//     cuSPARSE "gebsr"). On the CPU, Eigen::Map of the expanded CSR or the SpMV below.
//
// Regularisation as in ResistanceTables: xi clamped to >= minimumGap; coincident centres skipped.
#include <cstdint>
#include <vector>

#include "core/NeighbourList.h"
#include "Interactor/GrandMobilityFTS.h"
#include "Interactor/lubrication/ResistanceTables.h"
#include "utils/Backend.h"
#include "utils/Buffer.h"
#include "utils/SymmetricTraceless.h"

namespace stokesian {
class ParticleData;
}

namespace stokesian::lubrication {

// The 11 scalar families in the order of ResistanceFunctions (scalar index 2f is the 11 function,
// 2f + 1 the 12 function).
enum Family : int { fXA, fYA, fYB, fXC, fYC, fXG, fYG, fYH, fXM, fYM, fZM, familyCount };

// sigma of F_22(lambda) = sigma F_11(1/lambda), F_21(lambda) = sigma F_12(1/lambda).
SK_INLINE double inversionSign(int f) { return (f == fYB || f == fXG || f == fYG) ? -1.0 : 1.0; }

// Dimensional scale of family f for the pair of radii (aa, ab): see the normalisations above.
SK_INLINE double normalisation(int f, double aa, double ab, double eta) {
  const double pi = 3.14159265358979323846;
  const double t = aa + ab;
  switch (f) {
    case fXA: case fYA: return 3 * pi * eta * t;
    case fYB: case fXG: case fYG: return pi * eta * t * t;
    case fXC: case fYC: case fYH: return pi * eta * t * t * t;
    default: return 5 * pi / 6 * eta * t * t * t;  // XM, YM, ZM
  }
}

// The dimensionless scalars of a pair (sphere 1 radius 1, sphere 2 radius lambda): f11[f] etc.
// p1: sphere 1's six pressure-moment scalars (PressureRow order: XP11, XP12, XQ11, XQ12, XT11, XT12).
struct ResistanceScalarsFTS {
  double f11[familyCount], f12[familyCount], f21[familyCount], f22[familyCount];
  double p1[pressureTabulatedCount];
};

// Sphere 1's pressure-moment scalars (normalisations of the header comment) of the two-body far
// field, from the axial block of the inverted mobility: R4[2c + i][2b + j] = (M^ff_2body)^-1 entry
// of row (sphere c, i = 0: F_z, 1: S_E2) and column (sphere b, j = 0: U_z, 1: x_E2), frame d = e_z,
// radii a1 = 1, a2 = lam, eta = 1, r = centre distance. Steps (1)-(3) of the header comment.
SK_INLINE void farFieldPressureScalars(const double R4[4][4], double r, double lam, double out[pressureTabulatedCount]) {
  const double pi = 3.14159265358979323846, sqrt6 = 2.44948974278317809820;
  const double radius[2] = {1.0, lam};
  // 4 pi a1^3 p'_2(x_1) from sphere 2's F_z and S_E2 (a1 = 1): -F_z/r^2 + 3 (2/sqrt6) S_E2/r^3.
  auto moment = [&](double F2z, double S2) { return -F2z / (r * r) + sqrt6 * S2 / (r * r * r); };
  for (int b = 0; b < 2; ++b) {
    const double t = 1 + radius[b], n2 = pi * t * t, n3 = n2 * t;
    // Translation U_bz = 1.
    out[pXP11 + b] = moment(R4[2][2 * b], R4[3][2 * b]) / n2;
    // Strain x_E2,b = 1, i.e. d.E^inf.d = -2/sqrt6: S^P = -(5/3) n3 XQ (2/sqrt6).
    out[pXQ11 + b] = -moment(R4[2][2 * b + 1], R4[3][2 * b + 1]) / (5.0 / 3 * n3 * (2 / sqrt6));
    // Expansion E_c,b = 1: sphere b's source flow seen at the other sphere c.
    const int c = 1 - b;
    const double ab3 = radius[b] * radius[b] * radius[b], sigma = c == 1 ? 1.0 : -1.0;
    const double xU = sigma * ab3 / (3 * r * r), xE = -sqrt6 * ab3 / (3 * r * r * r);
    const double F2z = R4[2][2 * c] * xU + R4[2][2 * c + 1] * xE, S2 = R4[3][2 * c] * xU + R4[3][2 * c + 1] * xE;
    const double isolated = b == 0 ? -16.0 / 3 * pi : 0.0;
    out[pXT11 + b] = (isolated + moment(F2z, S2)) / (-2.0 / 3 * n3);
  }
}

// An 11x11 matrix from the nine blocks of GrandMobilityFTS.h: rows [U W E], columns [F T S] for a
// mobility block, or, used for a resistance block, rows [F T S] and columns [U W E].
SK_INLINE void blocksToMatrix(const grandmobility::PairBlocksFTS<double>& b, double out[11][11]) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      out[i][j] = b.uf[i][j]; out[i][3 + j] = b.ut[i][j];
      out[3 + i][j] = b.wf[i][j]; out[3 + i][3 + j] = b.wt[i][j];
    }
    for (int k = 0; k < 5; ++k) {
      out[i][6 + k] = b.us[i][k]; out[3 + i][6 + k] = b.ws[i][k];
      out[6 + k][i] = b.ef[k][i]; out[6 + k][3 + i] = b.et[k][i];
    }
  }
  for (int k = 0; k < 5; ++k)
    for (int l = 0; l < 5; ++l) out[6 + k][6 + l] = b.es[k][l];
}

// The 11x11 coupling block (alpha, beta) of the two-sphere resistance: rows [F, T, S] of sphere
// alpha, columns [U, W, E] of sphere beta, from the dimensional scalars ab (of alpha-beta) and ba
// (of beta-alpha: only Y^B, X^G, Y^G, Y^H are used, for Bt, Gt, Ht), d = (x2 - x1)/r. The tensor
// forms are those of the grand mobility (same Kim & Karrila forms, same basis), so the contraction
// is GrandMobilityFTS.h's pairBlocksFromScalars with: xa, ya = X^A, Y^A; yb = Y^B_ab (T from U:
// B_ij = Y^B eps_ijk d_k); ybTilde = -Y^B_ba (F from W: Bt W = Y^B_ba d x W = -Y^B_ba eps.d W);
// xg, yg = X^G_ab, Y^G_ab (S from U); xgTilde, ygTilde = X^G_ba, Y^G_ba (F from E, Gt = G_ba^T);
// yh = Y^H_ab (S from W); yhTilde = Y^H_ba (T from E); xm, ym, zm = X^M, Y^M, Z^M.
SK_INLINE void couplingBlock(const double ab[familyCount], const double ba[familyCount], Vec3d d, double out[11][11]) {
  grandmobility::PairScalarsFTS<double> c{};
  c.xa = ab[fXA]; c.ya = ab[fYA];
  c.yb = ab[fYB]; c.ybTilde = -ba[fYB];
  c.xc = ab[fXC]; c.yc = ab[fYC];
  c.xg = ab[fXG]; c.yg = ab[fYG]; c.xgTilde = ba[fXG]; c.ygTilde = ba[fYG];
  c.yh = ab[fYH]; c.yhTilde = ba[fYH];
  c.xm = ab[fXM]; c.ym = ab[fYM]; c.zm = ab[fZM];
  const double dv[3] = {d.x, d.y, d.z};
  blocksToMatrix(grandmobility::pairBlocksFromScalars(c, dv, 1.0), out);
}

// In-place Gauss-Jordan inverse of the n x n matrix a (row stride lda), no pivoting: for the
// symmetric positive definite mobility blocks. Returns false on a non-positive pivot.
SK_INLINE bool invertSPD(double* a, int n, int lda) {
  for (int k = 0; k < n; ++k) {
    const double p = a[k * lda + k];
    if (!(p > 0)) return false;
    const double ip = 1 / p;
    a[k * lda + k] = 1;
    for (int j = 0; j < n; ++j) a[k * lda + j] *= ip;
    for (int i = 0; i < n; ++i) {
      if (i == k) continue;
      const double f = a[i * lda + k];
      a[i * lda + k] = 0;
      for (int j = 0; j < n; ++j) a[i * lda + j] -= f * a[k * lda + j];
    }
  }
  return true;
}

// Block (alpha, beta) of the two-body FTS mobility of spheres a1 at x1 and a2 at x2 = x1 + r d
// (viscosity eta): rows [U W E] of alpha, columns [F T S] of beta (GrandMobilityFTS.h).
SK_INLINE void twoBodyMobilityBlock(int alpha, int beta, double r, Vec3d d, double a1, double a2, double eta,
                                    double out[11][11]) {
  const double radius[2] = {a1, a2};
  if (alpha == beta) {
    blocksToMatrix(grandmobility::selfBlocksFTS<double>(radius[alpha], eta), out);
    return;
  }
  const double sg = alpha == 0 ? -1.0 : 1.0;  // pairBlocksFTS takes r = x_alpha - x_beta
  blocksToMatrix(grandmobility::pairBlocksFTS<double>(sg * r * d.x, sg * r * d.y, sg * r * d.z, radius[alpha],
                                                      radius[beta], eta),
                 out);
}

// The dimensionless two-sphere resistance scalars of the inverted two-body FTS far-field mobility
// (radii 1 and lambda, eta = 1), s > 2: the part SEASD subtracts. Per-pair, SK_HD, double.
SK_INLINE ResistanceScalarsFTS farFieldFTS(double s, double lam) {
  const double a1 = 1, a2 = lam, r = 0.5 * s * (a1 + a2);
  // Local indices [Ux Uy Uz Wx Wy Wz E1 E2 E3 E4 E5]; the independent symmetry classes about e_z.
  const int axial[2] = {2, 7}, twist = 5, transverse[3] = {0, 4, 9}, quad = 6;
  double A4[4][4], T2[2][2], X6[6][6], Q2[2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      double M[11][11];
      twoBodyMobilityBlock(a, b, r, Vec3d{0, 0, 1}, a1, a2, 1.0, M);
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) A4[2 * a + i][2 * b + j] = M[axial[i]][axial[j]];
      T2[a][b] = M[twist][twist];
      Q2[a][b] = M[quad][quad];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) X6[3 * a + i][3 * b + j] = M[transverse[i]][transverse[j]];
    }
  invertSPD(&A4[0][0], 4, 4);
  invertSPD(&T2[0][0], 2, 2);
  invertSPD(&X6[0][0], 6, 6);
  invertSPD(&Q2[0][0], 2, 2);
  // Entries of couplingBlock at d = e_z with unit scalars: S_E2 from U_z is (sqrt6/3) X^G, S_E4
  // from U_x is sqrt2 Y^G, from W_y sqrt2 Y^H; T_y from U_x is -Y^B; M acts as X^M on E2, Y^M on
  // E4, Z^M on E1.
  const double r6 = 0.81649658092772603273, r2 = 1.41421356237309504880;  // sqrt6/3, sqrt2
  ResistanceScalarsFTS o{};
  double* out[2][2] = {{o.f11, o.f12}, {o.f21, o.f22}};
  const double radius[2] = {a1, a2};
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      double* c = out[a][b];
      double n[familyCount];
      for (int f = 0; f < familyCount; ++f) n[f] = normalisation(f, radius[a], radius[b], 1.0);
      c[fXA] = A4[2 * a][2 * b] / n[fXA];
      c[fXG] = A4[2 * a + 1][2 * b] / (r6 * n[fXG]);
      c[fXM] = A4[2 * a + 1][2 * b + 1] / n[fXM];
      c[fXC] = T2[a][b] / n[fXC];
      c[fYA] = X6[3 * a][3 * b] / n[fYA];
      c[fYB] = -X6[3 * a + 1][3 * b] / n[fYB];
      c[fYC] = X6[3 * a + 1][3 * b + 1] / n[fYC];
      c[fYG] = X6[3 * a + 2][3 * b] / (r2 * n[fYG]);
      c[fYH] = X6[3 * a + 2][3 * b + 1] / (r2 * n[fYH]);
      c[fYM] = X6[3 * a + 2][3 * b + 2] / n[fYM];
      c[fZM] = Q2[a][b] / n[fZM];
    }
  farFieldPressureScalars(A4, r, lam, o.p1);
  return o;
}

// Exact scalars of the pair from the tables (21 and 22 by the lambda <-> 1/lambda relations).
SK_INLINE ResistanceScalarsFTS exactScalarsFTS(const ResistanceTableView& v, double s, double lam) {
  double e[tabulatedScalarCount], ei[tabulatedScalarCount];
  v.exactAll(s, lam, e);
  v.exactAll(s, 1 / lam, ei);
  ResistanceScalarsFTS o;
  for (int f = 0; f < familyCount; ++f) {
    const double sg = inversionSign(f);
    o.f11[f] = e[2 * f];
    o.f12[f] = e[2 * f + 1];
    o.f21[f] = sg * ei[2 * f + 1];
    o.f22[f] = sg * ei[2 * f];
  }
  v.exactPressure(s, lam, o.p1);
  return o;
}

// R^exact (subtractFarField = false) or R^nf = R^exact - R^ff scalars at s (clamped to
// 2 + minimumGap from below; all zero for s > cutoff).
SK_INLINE ResistanceScalarsFTS pairScalarsFTS(const ResistanceTableView& v, double s, double lam, bool subtractFarField) {
  if (s > v.cutoff) return ResistanceScalarsFTS{};
  if (s < 2 + v.minimumGap) s = 2 + v.minimumGap;
  ResistanceScalarsFTS o = exactScalarsFTS(v, s, lam);
  if (subtractFarField) {
    const ResistanceScalarsFTS f = farFieldFTS(s, lam);
    for (int k = 0; k < familyCount; ++k) {
      o.f11[k] -= f.f11[k]; o.f12[k] -= f.f12[k]; o.f21[k] -= f.f21[k]; o.f22[k] -= f.f22[k];
    }
    for (int k = 0; k < pressureTabulatedCount; ++k) o.p1[k] -= f.p1[k];
  }
  return o;
}

// Block (alpha, beta) of the pair, dimensional: alpha, beta in {0, 1} (0 = sphere 1 of radius a1).
SK_INLINE void pairBlockFTS(const ResistanceScalarsFTS& c, int alpha, int beta, double a1, double a2, double eta, Vec3d d,
                            double out[11][11]) {
  const double* const table[2][2] = {{c.f11, c.f12}, {c.f21, c.f22}};
  const double radius[2] = {a1, a2};
  double ab[familyCount], ba[familyCount];
  for (int f = 0; f < familyCount; ++f) {
    const double n = normalisation(f, radius[alpha], radius[beta], eta);
    ab[f] = n * table[alpha][beta][f];
    ba[f] = n * table[beta][alpha][f];
  }
  couplingBlock(ab, ba, d, out);
}

// Sphere 1's pressure-moment row of the pair, dimensional (radii a1, a2, viscosity eta, d = (x2 -
// x1)/r): beta = 0 the 11 terms (columns of sphere 1), 1 the 12 terms (columns of sphere 2).
// pu: S^P from [U W] (W entries zero), pe: from -E^inf, pc: from -E_c (header comment).
SK_INLINE void pairPressureRow(const ResistanceScalarsFTS& c, int beta, double a1, double a2, double eta, Vec3d d,
                               double pu[6], double pe[5], double& pc) {
  const double pi = 3.14159265358979323846;
  const double t = beta == 0 ? 2 * a1 : a1 + a2, n2 = pi * eta * t * t, n3 = n2 * t;
  const double xp = n2 * c.p1[pXP11 + beta], xq = -5.0 / 3 * n3 * c.p1[pXQ11 + beta];
  const double dv[3] = {d.x, d.y, d.z};
  for (int a = 0; a < 3; ++a) {
    pu[a] = xp * dv[a];
    pu[3 + a] = 0;
  }
  for (int m = 0; m < 5; ++m) {
    double e[3][3];
    symmetricTracelessBasis(m, e);
    double q = 0;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) q += dv[a] * e[a][b] * dv[b];
    pe[m] = xq * q;
  }
  pc = 2.0 / 3 * n3 * c.p1[pXT11 + beta];
}

// Device view of the assembled matrix (see the layout above).
struct NearFieldMatrixView {
  int n = 0;
  const int* rowStart = nullptr;
  const int* column = nullptr;
  const double* fu = nullptr;
  const double* fe = nullptr;
  const double* su = nullptr;
  const double* se = nullptr;
  const double* pu = nullptr;
  const double* pe = nullptr;
  const double* pc = nullptr;
};

// Host copy of the matrix (tests, export).
struct NearFieldMatrixHost {
  int n = 0;
  std::vector<int> rowStart, column;
  std::vector<double> fu, fe, su, se, pu, pe, pc;
};

// The pair geometry of an assembly: the particles (storage order), their list and the box.
// pair(): whether j is a stored neighbour of i (0 < r, s <= cutoff, minimum image), with s and
// d = (x_j - x_i)/r; the count and fill passes of the assembly and the pairwise consumers of R^nf
// (NearFieldBrownianForce) all call it, so they agree.
struct NearFieldGeometry {
  Box box;
  NeighbourListView list;
  const Real3* position;
  const real* radius;
  double cutoff;

  SK_HD bool pair(int i, int j, double& s, Vec3d& d) const {
    const Real3 rij = box.minimumImage(position[i] - position[j]);  // x_i - x_j
    const double r = sqrt(double(rij.x) * rij.x + double(rij.y) * rij.y + double(rij.z) * rij.z);
    if (!(r > 0)) return false;
    s = 2 * r / (double(radius[i]) + double(radius[j]));
    if (s > cutoff) return false;
    d = {-rij.x / r, -rij.y / r, -rij.z / r};
    return true;
  }
};

}  // namespace stokesian::lubrication

namespace stokesian {

class NearFieldResistance {
 public:
  struct Parameters {
    lubrication::ResistanceTables::Parameters tables;
    bool subtractFarField = true;  // false: R^exact pairwise (tests, pure pairwise-resistance models)
    NeighbourList::Parameters list;
  };
  NearFieldResistance(ParticleData& particles, const Parameters& parameters);
  // The largest cutoff s_c (in s = 2r/(a_i + a_j)) whose neighbour search, with the list skin
  // `skin`, fits half the smallest face spacing of `box` over its whole strain range for spheres
  // up to maxRadius: small periodic boxes (a few hundred spheres) cannot hold s_c = 4 for their
  // largest pairs, and a caller may choose min(4, this) explicitly instead of enlarging the box.
  static double largestFittingCutoff(const Box& box, double maxRadius, double skin);
  explicit NearFieldResistance(ParticleData& particles) : NearFieldResistance(particles, Parameters{}) {}

  // Updates the neighbour list for `box` and assembles R^nf for the current positions and radii
  // (viscosity eta > 0). Checks the size ratio against the tables' maxSizeRatio at the first call.
  // One scalar (the number of blocks) comes back to the host; the block arrays grow when needed.
  void assemble(const Box& box, double viscosity);
  // y = R^nf x for per-particle vectors in storage order: xUW, yFT hold 6N doubles
  // ([Ux Uy Uz Wx Wy Wz] per particle), xE, yS 5N doubles. Either half of x may be null (zero).
  void apply(const double* xUW, const double* xE, double* yFT, double* yS) const;
  // The near-field pressure moments S^P (N doubles, SEASD Eq. (25) sense, layout above) from
  // xUW (6N), xE (5N, -E^inf) and xC (N, -E_c per particle); any input may be null (zero).
  void applyPressure(const double* xUW, const double* xE, const double* xC, double* yP) const;
  // The force-expansion and stresslet-expansion couplings of the compressible problem (SEASD Sec.
  // 2.3): yFT += R^nf_FC xC (6N; the torque rows are zero by axisymmetry), yS += R^nf_SC xC (5N),
  // xC = -E_c per particle (N). Not stored: by reciprocity (the on-fluid first moment is S + (s/3)I,
  // so E_c is conjugate to s/3), R_FC = R_PU^T/3 and R_SC = R_PE^T/3 for the exact two-sphere
  // functions (PressureMomentFunctions.h, tested) and for the subtracted far field alike (its
  // pressure row obeys pf = 3 up^T, ps = 3 ep^T, GrandMobilityFTS.h, and (M^ff_2body)^-1 is
  // symmetric), hence for R^nf; tested through the exact two-sphere expansion problem.
  void addExpansion(const double* xC, double* yFT, double* yS) const;

  lubrication::NearFieldMatrixView view() const;
  lubrication::NearFieldMatrixHost toHost() const;
  std::int64_t numberOfBlocks() const { return blocks_; }
  const lubrication::ResistanceTables& tables() const { return tables_; }
  NeighbourList& neighbourList() { return list_; }
  // For pairwise consumers that recompute a pair's blocks as the last assemble() did
  // (NearFieldBrownianForce): the particles, whether assemble() has run for their current storage
  // order (the positions are the caller's business), and that assembly's geometry and viscosity.
  const ParticleData& particles() const { return *particles_; }
  bool isAssembled() const;
  // A process-wide unique id of the last assemble() (0 before the first): consumers that derive
  // data from the matrix (the SD solver's IC0 factor) redo it only when this changed.
  std::uint64_t assemblyId() const { return assemblyId_; }
  lubrication::NearFieldGeometry geometry() const;
  double viscosity() const { return viscosity_; }
  bool subtractsFarField() const { return parameters_.subtractFarField; }

 private:
  ParticleData* particles_;
  Parameters parameters_;
  lubrication::ResistanceTables tables_;
  NeighbourList list_;
  bool radiiChecked_ = false;
  std::int64_t blocks_ = 0;
  bool assembled_ = false;
  std::uint64_t assembledStorageVersion_ = 0;
  std::uint64_t assemblyId_ = 0;
  Box box_ = Box::open();
  double viscosity_ = 0;
  DeviceBuffer<int> rowCount_, rowStart_, column_;
  DeviceBuffer<double> fu_, fe_, su_, se_, pu_, pe_, pc_;
};

}  // namespace stokesian
