#pragma once
// Rotne–Prager–Blake (RPB) mobility of equal spheres of radius a above a no-slip wall at z = 0,
// free space in x, y (no periodic images), double precision: the test reference for
// DoublyPeriodicFCMMobility (the paper's "PRPB" is this tensor summed over periodic images).
//
// Source: J. W. Swan & J. F. Brady, "Simulation of hydrodynamically interacting particles near a
// no-slip boundary", Phys. Fluids 19, 113306 (2007): the RPY tensor plus the Blake (1971) image
// system of the Stokeslet, with the Faxén (1 + a²/6 ∇²) regularisation applied at source and
// receiver, truncated at the orders they keep; the same formulas RigidMultiblobsWall uses
// (mobility/mobility_numba.py, single_wall_mobility_{trans,rot}_times_{force,torque}). The
// coefficients below were read from the formulas there and re-typed in this file's own notation;
// checked (test_dp_fcm_mobility, ReferenceRotnePragerBlakeIsConsistent): (i) the self blocks are the
// pair wall terms at coincidence (the Swan–Brady self series 1 − 9/16 s + 1/8 s³ − 1/16 s⁵, ...);
// (ii) ν_ij = ν_jiᵀ for every block (Lorentz reciprocity); (iii) far apart the tt block tends to
// the point Blake tensor and the rt / tr / rr blocks to its half-curls, by finite differences of
// an independently coded Blake (1971) tensor (fixes every sign, including the couplings).
//
// Convention (as in the paper's (58), [U; Ω] = M [F; τ]):
//   pair(ri, rj): the blocks of the velocity of sphere i (RECEIVER, at ri) due to the force /
//   torque on sphere j (SOURCE, at rj):  U_i = tt F_j + tr τ_j,  Ω_i = rt F_j + rr τ_j,
//   block[a][b] = response component a per unit forcing component b.
//   self(r): the same for one sphere with its own wall image (i = j).
// Units: SI-like, with the viscosity eta: tt ~ 1/(6πηa) free-space self, rr ~ 1/(8πηa³), tr and rt
// ~ 1/(8πηa²) × (a/r)² far field.
// Signs of the couplings: free space tr_ab = rt_ab = ε_abc r_c/(8πη r³), r = ri − rj (a point
// torque τ at rj drives the rotlet u = τ × r/(8πη r³); a point force F drives Ω = F × r/(8πη r³)).
// Self, wall: tr_xy = U_x/τ_y = +(1/8)(a/h)⁴/(8πηa²) = +(3/32)(a/h)⁴/(6πηa²) > 0, tr_yx = −tr_xy:
// a sphere spun about +ŷ above the wall translates along +x̂, the direction it would roll on it
// (rolling without slip on the wall: U + Ω × (−a ẑ) = 0, U_x = a Ω_y). rt = trᵀ (rt_yx = Ω_y/F_x
// > 0: a sphere pushed along +x̂ near the wall rotates as if rolling).
// Valid for non-overlapping spheres above the wall, z ≥ a; the r < 2a RPY overlap forms of the
// free-space part are included, the wall terms are the far-field ones (as in Swan & Brady).
#include <cmath>

namespace stokesian::reference {

struct RPBBlocks {
  double tt[3][3] = {}, tr[3][3] = {}, rt[3][3] = {}, rr[3][3] = {};
};

namespace rpb_detail {

constexpr double kPi = 3.14159265358979323846;

// Free-space RPY blocks in units of 1/(8πηa), 1/(8πηa²), 1/(8πηa³), r = (ri − rj)/a, r ≠ 0.
inline void freeSpace(const double r[3], double tt[3][3], double rt[3][3], double rr[3][3]) {
  const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2], d = std::sqrt(r2);
  double ttI, ttRR, rtC, rrI, rrRR;  // tt = ttI δ + ttRR r r; rt = rtC ε r; rr = rrI δ + rrRR r r
  if (d >= 2) {
    ttI = (1 + 2 / (3 * r2)) / d;
    ttRR = (1 - 2 / r2) / (r2 * d);
    rtC = 1 / (r2 * d);
    rrI = -0.5 / (r2 * d);
    rrRR = 1.5 / (r2 * r2 * d);
  } else {  // overlap (RPY), continuous at r = 2
    ttI = 4.0 / 3 * (1 - 9.0 / 32 * d);
    ttRR = 4.0 / 3 * 3.0 / 32 / d;
    rtC = 0.5 * (1 - 3.0 / 8 * d);
    rrI = 1 - 27.0 / 32 * d + 5.0 / 64 * d * d * d;
    rrRR = 9.0 / 32 / d - 3.0 / 64 * d;
  }
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      tt[a][b] = (a == b ? ttI : 0) + ttRR * r[a] * r[b];
      rr[a][b] = (a == b ? rrI : 0) + rrRR * r[a] * r[b];
      const int c = 3 - a - b;  // ε_abc r_c
      rt[a][b] = a == b ? 0 : ((b - a + 3) % 3 == 1 ? 1.0 : -1.0) * rtC * r[c];
    }
}

// Wall (image) terms, Swan & Brady 2007, in the same units. Receiver i at ri, source j at rj
// (lengths / a): R = (xi − xj, yi − yj, zi + zj) (receiver minus the source's mirror image),
// e = R/|R|, hh = zj/(zi + zj) (the source's share of the image distance).
inline void wall(const double ri[3], const double rj[3], double tt[3][3], double rt[3][3], double rr[3][3]) {
  const double R[3] = {ri[0] - rj[0], ri[1] - rj[1], ri[2] + rj[2]};
  const double Rn = std::sqrt(R[0] * R[0] + R[1] * R[1] + R[2] * R[2]);
  const double iR = 1 / Rn, iR2 = iR * iR, iR3 = iR2 * iR, iR4 = iR2 * iR2, iR5 = iR4 * iR;
  const double ex = R[0] * iR, ey = R[1] * iR, ez = R[2] * iR, ez2 = ez * ez;
  const double hh = rj[2] / R[2];
  // tt
  {
    const double A = -(3 * (1 + 2 * hh * (1 - hh) * ez2) * iR + 2 * (1 - 3 * ez2) * iR3 - 2 * (1 - 5 * ez2) * iR5) / 3;
    const double B = -(3 * (1 - 6 * hh * (1 - hh) * ez2) * iR - 6 * (1 - 5 * ez2) * iR3 + 10 * (1 - 7 * ez2) * iR5) / 3;
    const double C = 2.0 / 3 * ez * (3 * hh * (1 - 6 * (1 - hh) * ez2) * iR - 6 * (1 - 5 * ez2) * iR3 + 10 * (2 - 7 * ez2) * iR5);
    const double D = 2.0 / 3 * ez * (3 * hh * iR - 10 * iR5);
    const double E = -4.0 / 3 * (3 * hh * hh * ez2 * iR + 3 * ez2 * iR3 + (2 - 15 * ez2) * iR5);
    const double e[3] = {ex, ey, ez};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) tt[a][b] = (a == b ? A : 0) + B * e[a] * e[b];
    // Terms along the wall normal: C (velocity a ∈ {x, y, z}, force along z) and D (velocity z).
    for (int a = 0; a < 3; ++a) tt[a][2] += C * e[a];
    for (int b = 0; b < 3; ++b) tt[2][b] += D * e[b];
    tt[2][2] += E;
  }
  // rt: Ω_i per F_j
  {
    const double P = iR2;
    const double Q = 2 * (6 * hh * ez2 * iR2 + (1 - 10 * ez2) * iR4);
    const double S = -2 * ez * (3 * hh * iR2 - 5 * iR4);
    const double T = -2 * ez * (hh * iR2 - iR4);
    rt[0][0] = S * ex * ey;
    rt[0][1] = -(P * ez - S * ey * ey + T);
    rt[0][2] = P * ey + Q * ey + S * ey * ez;
    rt[1][0] = P * ez - S * ex * ex + T;
    rt[1][1] = -S * ex * ey;
    rt[1][2] = -(P * ex + Q * ex + S * ex * ez);
    rt[2][0] = -P * ey;
    rt[2][1] = P * ex;
    rt[2][2] = 0;
  }
  // rr: Ω_i per τ_j
  {
    const double A = 0.5 * (1 - 6 * ez2) * iR3, B = -1.5 * iR3, C = 3 * ez * iR3, D = 3 * iR3;
    rr[0][0] = A + B * ex * ex + D * ey * ey;
    rr[1][1] = A + B * ey * ey + D * ex * ex;
    rr[2][2] = A + B * ez2 + C * ez;
    rr[0][1] = rr[1][0] = (B - D) * ex * ey;
    rr[0][2] = B * ex * ez;
    rr[1][2] = B * ey * ez;
    rr[2][0] = B * ez * ex + C * ex;
    rr[2][1] = B * ez * ey + C * ey;
  }
}

// Blocks (receiver i, source j) in the units above, without the tr block.
inline void blocks(const double ri[3], const double rj[3], bool self, double tt[3][3], double rt[3][3],
                   double rr[3][3]) {
  double wtt[3][3], wrt[3][3], wrr[3][3];
  wall(ri, rj, wtt, wrt, wrr);
  if (self) {
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        tt[a][b] = (a == b ? 4.0 / 3 : 0) + wtt[a][b];
        rt[a][b] = wrt[a][b];
        rr[a][b] = (a == b ? 1.0 : 0) + wrr[a][b];
      }
    return;
  }
  const double r[3] = {ri[0] - rj[0], ri[1] - rj[1], ri[2] - rj[2]};
  freeSpace(r, tt, rt, rr);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      tt[a][b] += wtt[a][b];
      rt[a][b] += wrt[a][b];
      rr[a][b] += wrr[a][b];
    }
}

inline RPBBlocks assemble(const double ri[3], const double rj[3], bool self, double a, double eta) {
  const double pi[3] = {ri[0] / a, ri[1] / a, ri[2] / a}, pj[3] = {rj[0] / a, rj[1] / a, rj[2] / a};
  RPBBlocks out;
  double tt[3][3], rt[3][3], rr[3][3], rtT[3][3], ttT[3][3], rrT[3][3];
  blocks(pi, pj, self, tt, rt, rr);
  // tr_ij = (rt_ji)ᵀ (reciprocity: U_i·τ_j-coefficient = Ω_j·F_i-coefficient), as Swan & Brady.
  blocks(pj, pi, self, ttT, rtT, rrT);
  const double ct = 1 / (8 * kPi * eta * a), cr = ct / a, crr = cr / a;
  for (int p = 0; p < 3; ++p)
    for (int q = 0; q < 3; ++q) {
      out.tt[p][q] = ct * tt[p][q];
      out.rt[p][q] = cr * rt[p][q];
      out.tr[p][q] = cr * rtT[q][p];
      out.rr[p][q] = crr * rr[p][q];
    }
  return out;
}

}  // namespace rpb_detail

// Pair blocks: velocity of sphere i (at ri, receiver) per force / torque on sphere j (at rj).
inline RPBBlocks rotnePragerBlakePair(const double ri[3], const double rj[3], double a, double eta = 1) {
  return rpb_detail::assemble(ri, rj, false, a, eta);
}
// Self blocks of one sphere at r (z ≥ a): free-space 1/(6πηa), 1/(8πηa³) plus its wall image.
inline RPBBlocks rotnePragerBlakeSelf(const double r[3], double a, double eta = 1) {
  return rpb_detail::assemble(r, r, true, a, eta);
}

}  // namespace stokesian::reference
