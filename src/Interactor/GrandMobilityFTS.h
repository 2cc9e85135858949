#pragma once
// The free-space grand mobility 𝔐 of Stokesian dynamics at force-torque-stresslet (FTS) level for
// spheres of unequal radii: the far-field operator of SEASD (Wang & Brady, J. Comput. Phys. 2016,
// shared/papers/seasd-wang-brady-jcp2016.txt), as SK_HD pair and self blocks.
//
// Conventions (fixed here, used everywhere):
//  * F, T, S are the force, torque and stresslet each sphere exerts ON the fluid (F = -F^H of the
//    paper, Eqs. (7)-(9)); S is symmetric traceless, a 5-vector in the orthonormal basis of
//    utils/SymmetricTraceless.h (so S:E = s·e and 𝔐 is a symmetric matrix).
//  * Eq. (11) with F = -F^H:   [U - U∞; Ω - Ω∞; -E∞] = 𝔐 [F; T; S].
//    The third row, -E∞ (a 5-vector), is the rate of strain the sphere would have to be driven
//    against: an isolated sphere in a strain E∞ exerts S = -(20/3)πηa³ E∞ on the fluid.
//  * Per sphere pair (receiver i, source j) the 11x11 block is
//        [ uf ut us ]      u = translational velocity, w = angular velocity, e = the strain row;
//        [ wf wt ws ]      f = force (3), t = torque (3), s = stresslet (5)
//        [ ef et es ]
//    and 𝔐_ij = 𝔐_ji^T (Lorentz reciprocity): e.g. ut_ij = wf_ji^T, us_ij = ef_ji^T (test_grand_mobility).
//
// Derivation (scripts/generate_grand_mobility.py, sympy): the field of sphere j, Eq. (17) with the
// stresslet term (1 + aj²∇²/10) K:S (erratum E2 of shared/papers/notes/seasd-reading-guide.md),
//     8πη v(r) = (1 + aj²∇²/6) J·F + R·T - (1 + aj²∇²/10) K:S,      J = (I + r̂r̂)/r  (Eq. (18)),
// (signs for moments ON the fluid: v is the physical field) and the Faxén laws Eqs. (13)-(15) at
// sphere i, U = F/(6πηai) + (1 + ai²∇²/6) v, Ω = T/(8πηai³) + ½∇×v,
// -E∞ = S/((20/3)πηai³) + (1 + ai²∇²/10) ½[∇v + ∇v^T], evaluated at r = x_i - x_j. Valid for
// |r| > ai + aj (non-overlapping spheres); the caller checks that (FreeSpaceFTSMobility does).
//
// Every block is 1/(8πη) times scalar functions of r = |r| and the radii (PairScalarsFTS, the
// generated part below) times the tensor forms of Kim & Karrila (Microhydrodynamics, Ch. 11) in
// d = (x_j - x_i)/r = -r̂ (from the receiver to the source):
//     uf = xa dd + ya (I - dd),   wt = xc dd + yc (I - dd),   ut = ybTilde ε·d,   wf = yb ε·d
//     (ε·d)_ab = ε_abc d_c
//     ef: E_ab = [xg (d_a d_b - δ_ab/3) d_c + yg (d_a δ_bc + d_b δ_ac - 2 d_a d_b d_c)] F_c
//     us: U_c  = [xgTilde (same form 1) + ygTilde (same form 2)]_abc S_ab
//     et: E_ab = yh (ε_acm d_m d_b + ε_bcm d_m d_a) T_c,     ws: Ω_c = yhTilde (same form)_abc S_ab
//     es: E_ab = [xm d⁽⁰⁾ + ym d⁽¹⁾ + zm d⁽²⁾]_abcd S_cd, the projectors onto the parts of S of
//         azimuthal order 0, ±1, ±2 about d (d⁽⁰⁾ + d⁽¹⁾ + d⁽²⁾ = the identity):
//         d⁽⁰⁾:S = (3/2)(dd - I/3)(d·S·d),   d⁽¹⁾:S = d(S·d) + (S·d)d - 2dd(d·S·d),
//         d⁽²⁾:S = S - d(S·d) - (S·d)d + ½(I + dd)(d·S·d).
// For ai = aj = a, (3/4) a^n × these are the far-field two-sphere mobility functions of
// Durlofsky, Brady & Bossis (J. Fluid Mech. 180, 21 (1987)) in their 6πη a^n scaling, e.g.
// x^a_12 = 3/(2r) - 1/r³ (test_grand_mobility checks all eleven).
// The periodic (Ewald) analogue, the same operators on the real-space kernel of SEASD Eq. (22)
// with the same scalars and forms, is Interactor/EwaldRealSpaceFTS.h.
//
// ---- The compressible-solvent pressure moment (SEASD Sec. 2.3, Eqs. (24)-(34)) -------------------
// Definitions (library signs, the same as for F, T, S: moments exerted ON the fluid):
//  * s_i, the scalar pressure moment = the trace of the first moment of the force density sphere i
//    exerts on the fluid, Eq. (25). The paper's S_i^H of Eqs. (25)-(28) already has this sign (it is
//    the source strength of the fields (26), (31)): an isolated sphere in a uniform expansion
//    ∇·v∞ = E∞ > 0 is a sink, v_s = -(1/3)a³E∞ r/r³ (Eq. (24)), s = -(16/3)πηa³E∞ < 0. So s = S^H,
//    no sign change (unlike F = -F^H, S = -S̄^H, whose paper Faxén laws use the on-particle sign).
//  * Its velocity field, Eq. (26): v(r) = Q(r) s, Q = (1/16πη) r/r³ (a point source; ∇·Q = δ/(4η),
//    Eq. (32)). Q = P/(16πη) with P = r/r³ the pressure fundamental solution, Eq. (29); both are
//    -∇ψ (times constants) of the potential ψ = 1/r, harmonic off the origin.
//  * The pressure Faxén law, Eq. (28): s_i = -(16/3)πη ai³ E∞ + 4π ai³ p'(x_i), p' the pressure of
//    the OTHER spheres, Eq. (31): p'(x) = (1/4π) Σ'_j [P·F_j - ∇P:S_j](x - x_j) + ... (F, S on the
//    fluid: the physical Stokeslet and stresslet pressures, Eq. (30)).
//  * The 12th row ("pressure row") is -E∞, minus the expansion rate, the trace analogue of the -Ē∞
//    row: Eq. (28) solved for it,
//        -E∞ = 3 s_i/(16πη ai³) - (3/(4η)) p'(x_i),
//    so the isolated sphere (Eq. (28)'s first term) gives the self block pp = 3/(16πηa³) (cf.
//    es = 3/(20πηa³)), and "an isolated sphere in an expansion E∞ exerts s = -(16/3)πηa³E∞".
// What couples to what (and why). Extended operator: [U - U∞; Ω - Ω∞; -Ē∞; -E∞] = 𝔐 [F; T; S; s],
// 12x12 blocks per pair, the FTS 11x11 part unchanged:
//  * s_j drives U_i and E_i through Q (Eq. (27): v'_c = v' + Σ'_j Q S_j in Eqs. (13), (15)):
//    up = (1 + ai²∇²/6) Q, ep = (1 + ai²∇²/10) sym∇Q; wp = 0 (∇×Q = 0: a gradient).
//  * F_j, S_j drive the pressure row through p' (Eqs. (28), (31)): pf, ps; pt = 0 (a rotlet makes no
//    pressure).
//  * s_j makes no pressure (∇·P = 4πδ: the isotropic dipole has no pressure off the origin; the Q
//    field is a potential flow): pp_ij = 0 for i ≠ j.
//  * The ordering rule (Sec. 2.3, below Eq. (31); Sec. 4.1): "the pressure moment can cause particle
//    movement, but the incompressible force moments cannot generate compressible disturbances". The
//    compressible disturbance Q s_j is a sink whose strength is kinematic, the volume the rigid
//    sphere fails to expand, i.e. the isolated part s_j = -(16/3)πηa_j³E∞; the interaction part
//    4πa_j³p'(x_j) of s_j is a stress caused by F, S̄ and must NOT be fed back as a source. So the
//    operator is applied, not inverted as a whole: a solver puts the isolated s_j (known from E∞) in
//    the s input while solving for F, T, S̄ with the 11x11 rows, and evaluates the 12th row AFTER
//    (s_i = -(16/3)πηai³E∞ + 4πai³p'(x_i), the paper's Eq. (57) procedure). Inverting the full 12N
//    matrix would create exactly the spurious s ↔ F, S̄ loops the paper warns about.
//  * Not symmetric by construction (Sec. 6.1.3): the pressure row and column obey, for i ≠ j,
//        pf_ij = 3 up_ji^T,   ps_ij = 3 ep_ji^T,   pp_ij = 0,   pt = wp = 0
//    (test_grand_mobility): -E∞ is the conjugate of s/3 (D:∇v∞ = s E∞/3), so diag(1, ..., 1, 1/3)𝔐
//    is symmetric; the periodic (Ewald) operator keeps the same pattern (P = 16πηQ there too).
// Forms (d = (x_j - x_i)/r as above; 8πη × each block = scalar × form, PairScalarsPressure):
//     up: U_a = uq d_a s,     ep: E_k = eq (d·e_k·d) s,     pf: -E∞ = pf d·F,     ps: -E∞ = ps d·S·d
// Free space: uq = -1/(2r²), eq = -3/(2r³), pf = 3/(2r²), ps = -9/(2r³) (the Laplacians vanish).
#include "utils/Backend.h"
#include "utils/SymmetricTraceless.h"

namespace stokesian::grandmobility {

template <class T>
struct PairBlocksFTS {
  T uf[3][3], ut[3][3], us[3][5], wf[3][3], wt[3][3], ws[3][5], ef[5][3], et[5][3], es[5][5];
};

// ===== BEGIN GENERATED by scripts/generate_grand_mobility.py -- do not edit by hand; regenerate with
//       python3 scripts/generate_grand_mobility.py
// 8πη × the scalar functions of r = |x_i - x_j| of every pair block (receiver radius ai, source
// radius aj), in the tensor forms of the header comment, with d = (x_j - x_i)/r.
template <class T>
struct PairScalarsFTS {
  T xa;  // uf, d d
  T ya;  // uf, I - d d
  T ybTilde;  // ut, ε·d
  T xgTilde;  // us, g-form 1 transposed
  T ygTilde;  // us, g-form 2 transposed
  T yb;  // wf, ε·d
  T xc;  // wt, d d
  T yc;  // wt, I - d d
  T yhTilde;  // ws, h-form transposed
  T xg;  // ef, g-form 1
  T yg;  // ef, g-form 2
  T yh;  // et, h-form
  T xm;  // es, m-form 0
  T ym;  // es, m-form 1
  T zm;  // es, m-form 2
};

// Kernel: free space: the Oseen tensor J = (I + r̂r̂)/r, Eq. (18).
template <class T>
SK_INLINE PairScalarsFTS<T> freeSpacePairScalarsFTS(T r, T ai, T aj) {
  const T ir = T(1) / r;
  const T ai2 = ai * ai, aj2 = aj * aj;
  (void)ai2; (void)aj2;
  PairScalarsFTS<T> s;
  s.xa = ir*((ir * ir)*(-T(2) / T(3)*ai2 - T(2) / T(3)*aj2) + T(2));
  s.ya = ir*((ir * ir)*((T(1) / T(3))*ai2 + (T(1) / T(3))*aj2) + T(1));
  s.ybTilde = -(ir * ir);
  s.xgTilde = (ir * ir)*((ir * ir)*(T(3)*ai2 + (T(9) / T(5))*aj2) + T(-3));
  s.ygTilde = (ir * ir * ir * ir)*(-ai2 - T(3) / T(5)*aj2);
  s.yb = -(ir * ir);
  s.xc = (ir * ir * ir);
  s.yc = -T(1) / T(2)*(ir * ir * ir);
  s.yhTilde = -T(3) / T(2)*(ir * ir * ir);
  s.xg = (ir * ir)*((ir * ir)*(-T(9) / T(5)*ai2 - T(3)*aj2) + T(3));
  s.yg = (ir * ir * ir * ir)*((T(3) / T(5))*ai2 + aj2);
  s.yh = -T(3) / T(2)*(ir * ir * ir);
  s.xm = (ir * ir * ir)*((ir * ir)*((T(36) / T(5))*ai2 + (T(36) / T(5))*aj2) + T(-6));
  s.ym = (ir * ir * ir)*((ir * ir)*(-T(24) / T(5)*ai2 - T(24) / T(5)*aj2) + T(3));
  s.zm = (ir * ir * ir * ir * ir)*((T(6) / T(5))*ai2 + (T(6) / T(5))*aj2);
  return s;
}

// 8πη × the pressure-moment pair scalars (Sec. 2.3; forms in the header comment).
template <class T>
struct PairScalarsPressure {
  T uq;  // up: U from the pressure moment s_j, d
  T eq;  // ep: E from s_j, (d d - I/3)
  T pf;  // pf: pressure row from F_j, d
  T ps;  // ps: pressure row from S_j, (d d - I/3)
};

// Free space: ψ = 1/r, P = -∇ψ = r/r³ (Eq. (29)), Q = P/(16πη) (Eq. (26)).
template <class T>
SK_INLINE PairScalarsPressure<T> freeSpacePairScalarsPressure(T r, T ai, T aj) {
  const T ir = T(1) / r;
  const T ai2 = ai * ai, aj2 = aj * aj;
  (void)ai2; (void)aj2;
  PairScalarsPressure<T> s;
  s.uq = -T(1) / T(2)*(ir * ir);
  s.eq = -T(3) / T(2)*(ir * ir * ir);
  s.pf = (T(3) / T(2))*(ir * ir);
  s.ps = -T(9) / T(2)*(ir * ir * ir);
  return s;
}
// ===== END GENERATED

namespace detail {
template <class T>
SK_INLINE T levi(int a, int b, int c) {
  return T((a - b) * (b - c) * (c - a) / 2);
}
}  // namespace detail

// The blocks for scalars s (8πη × the mobility) and the unit vector d = (x_j - x_i)/r; every
// entry is multiplied by `scale` (1/(8πη)).
template <class T>
SK_INLINE PairBlocksFTS<T> pairBlocksFromScalars(const PairScalarsFTS<T>& s, const T d[3], T scale) {
  PairBlocksFTS<T> b;
  T q[5][3], dSd[5], dxq[5][3];  // q_k = e_k·d, dSd_k = d·e_k·d, dxq_k = d × q_k
  for (int k = 0; k < 5; ++k) {
    T e[3][3];
    symmetricTracelessBasis(k, e);
    for (int a = 0; a < 3; ++a) q[k][a] = e[a][0] * d[0] + e[a][1] * d[1] + e[a][2] * d[2];
    dSd[k] = d[0] * q[k][0] + d[1] * q[k][1] + d[2] * q[k][2];
    dxq[k][0] = d[1] * q[k][2] - d[2] * q[k][1];
    dxq[k][1] = d[2] * q[k][0] - d[0] * q[k][2];
    dxq[k][2] = d[0] * q[k][1] - d[1] * q[k][0];
  }
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) {
      const T dd = d[a] * d[c];
      const T transverse = (a == c ? T(1) : T(0)) - dd;
      T epsD = 0;
      for (int m = 0; m < 3; ++m) epsD += detail::levi<T>(a, c, m) * d[m];
      b.uf[a][c] = scale * (s.xa * dd + s.ya * transverse);
      b.wt[a][c] = scale * (s.xc * dd + s.yc * transverse);
      b.ut[a][c] = scale * s.ybTilde * epsD;
      b.wf[a][c] = scale * s.yb * epsD;
    }
  // g-forms contracted with e_k: form 1 gives (d·e_k·d) d, form 2 gives 2 (e_k·d - (d·e_k·d) d);
  // the h-form gives 2 d × (e_k·d).
  for (int k = 0; k < 5; ++k)
    for (int a = 0; a < 3; ++a) {
      const T g1 = dSd[k] * d[a], g2 = T(2) * (q[k][a] - dSd[k] * d[a]);
      b.us[a][k] = scale * (s.xgTilde * g1 + s.ygTilde * g2);
      b.ef[k][a] = scale * (s.xg * g1 + s.yg * g2);
      b.ws[a][k] = scale * T(2) * s.yhTilde * dxq[k][a];
      b.et[k][a] = scale * T(2) * s.yh * dxq[k][a];
    }
  // e_k : d⁽ⁿ⁾ : e_l from the contractions above
  for (int k = 0; k < 5; ++k)
    for (int l = 0; l < 5; ++l) {
      const T qq = q[k][0] * q[l][0] + q[k][1] * q[l][1] + q[k][2] * q[l][2];
      const T ss = dSd[k] * dSd[l];
      const T m0 = T(3) / T(2) * ss;
      const T m1 = T(2) * qq - T(2) * ss;
      const T m2 = (k == l ? T(1) : T(0)) - T(2) * qq + ss / T(2);
      b.es[k][l] = scale * (s.xm * m0 + s.ym * m1 + s.zm * m2);
    }
  return b;
}

// The coupling of sphere j (radius aj) to sphere i (radius ai) at r = x_i - x_j, |r| > ai + aj,
// viscosity eta: U_i, Ω_i, -E∞_i from F_j, T_j, S_j (see the conventions above).
template <class T>
SK_INLINE PairBlocksFTS<T> pairBlocksFTS(T rx, T ry, T rz, T ai, T aj, T eta) {
  const T r = sqrt(rx * rx + ry * ry + rz * rz);
  const T d[3] = {-rx / r, -ry / r, -rz / r};
  return pairBlocksFromScalars(freeSpacePairScalarsFTS(r, ai, aj), d, T(1) / (T(8) * T(pi) * eta));
}

// The self block of a sphere of radius a: uf = I/(6πηa), wt = I/(8πηa³), es = I/((20/3)πηa³)
// (the single-sphere terms of Eqs. (13)-(15)), zero couplings.
template <class T>
SK_INLINE PairBlocksFTS<T> selfBlocksFTS(T a, T eta) {
  PairBlocksFTS<T> b = {};
  const T translation = T(1) / (T(6) * T(pi) * eta * a);
  const T rotation = T(1) / (T(8) * T(pi) * eta * a * a * a);
  const T strain = T(3) / (T(20) * T(pi) * eta * a * a * a);
  for (int c = 0; c < 3; ++c) {
    b.uf[c][c] = translation;
    b.wt[c][c] = rotation;
  }
  for (int k = 0; k < 5; ++k) b.es[k][k] = strain;
  return b;
}

// U += uf F + ut T + us S,  W += wf F + wt T + ws S,  E += ef F + et T + es S.
template <class T>
SK_INLINE void addBlocksTimesMoments(const PairBlocksFTS<T>& b, const T F[3], const T L[3], const T S[5], T U[3],
                                     T W[3], T E[5]) {
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) {
      U[a] += b.uf[a][c] * F[c] + b.ut[a][c] * L[c];
      W[a] += b.wf[a][c] * F[c] + b.wt[a][c] * L[c];
    }
  for (int a = 0; a < 3; ++a)
    for (int k = 0; k < 5; ++k) {
      U[a] += b.us[a][k] * S[k];
      W[a] += b.ws[a][k] * S[k];
    }
  for (int k = 0; k < 5; ++k) {
    for (int c = 0; c < 3; ++c) E[k] += b.ef[k][c] * F[c] + b.et[k][c] * L[c];
    for (int l = 0; l < 5; ++l) E[k] += b.es[k][l] * S[l];
  }
}

// The scalars of the transposed block: pairBlocksFromScalars(transposedScalars(s), d) is the
// transpose of pairBlocksFromScalars(s, d). uf, wt and es are symmetric forms; ut and wf^T share the
// antisymmetric ε·d (ybTilde' = -yb, yb' = -ybTilde); us and ef^T the g-forms (xgTilde ↔ xg,
// ygTilde ↔ yg); ws and et^T the h-form (yhTilde ↔ yh). With 𝔐_ji = 𝔐_ij^T (reciprocity) this
// gives the (j, i) block from the (i, j) one's scalars and d.
template <class T>
SK_INLINE PairScalarsFTS<T> transposedScalars(const PairScalarsFTS<T>& s) {
  PairScalarsFTS<T> t = s;
  t.ybTilde = -s.yb, t.yb = -s.ybTilde;
  t.xgTilde = s.xg, t.xg = s.xgTilde;
  t.ygTilde = s.yg, t.yg = s.ygTilde;
  t.yhTilde = s.yh, t.yh = s.yhTilde;
  return t;
}

// U += uf F + ut L + us S, W += wf F + wt L + ws S, E += ef F + et L + es S for the block
// pairBlocksFromScalars(s, d, 1), without forming it: the forms of the header contracted with the
// moments (about 150 operations, against the block's 121 entries). With S the matrix of the
// 5-vector, Sd = S·d, and e_k:(v dᵀ) = d·e_k·v:
//     U = ya F + (xa - ya)(d·F) d + ybTilde L×d + (xgTilde - 2ygTilde)(d·Sd) d + 2ygTilde Sd
//     W = yb F×d + yc L + (xc - yc)(d·L) d + 2yhTilde d×Sd
//     E_k = zm S_k + e_k : (α d dᵀ + v dᵀ),  α = (xg - 2yg)(d·F) + (3xm/2 - 2ym + zm/2)(d·Sd),
//                                           v = 2yg F + 2yh L×d + 2(ym - zm) Sd
// d = 0 leaves the isotropic block uf = ya I, wt = yc I, es = zm I (a self block).
template <class T>
SK_INLINE void addScalarFormsTimesMoments(const PairScalarsFTS<T>& s, const T d[3], const T F[3], const T L[3],
                                          const T S[5], T U[3], T W[3], T E[5]) {
  T Sm[3][3];
  symmetricTracelessToMatrix(S, Sm);
  const T Sd[3] = {Sm[0][0] * d[0] + Sm[0][1] * d[1] + Sm[0][2] * d[2], Sm[1][0] * d[0] + Sm[1][1] * d[1] + Sm[1][2] * d[2],
                   Sm[2][0] * d[0] + Sm[2][1] * d[1] + Sm[2][2] * d[2]};
  const T dF = d[0] * F[0] + d[1] * F[1] + d[2] * F[2], dL = d[0] * L[0] + d[1] * L[1] + d[2] * L[2];
  const T dSd = d[0] * Sd[0] + d[1] * Sd[1] + d[2] * Sd[2];
  const T Lxd[3] = {L[1] * d[2] - L[2] * d[1], L[2] * d[0] - L[0] * d[2], L[0] * d[1] - L[1] * d[0]};
  const T Fxd[3] = {F[1] * d[2] - F[2] * d[1], F[2] * d[0] - F[0] * d[2], F[0] * d[1] - F[1] * d[0]};
  const T dxSd[3] = {d[1] * Sd[2] - d[2] * Sd[1], d[2] * Sd[0] - d[0] * Sd[2], d[0] * Sd[1] - d[1] * Sd[0]};
  const T uD = (s.xa - s.ya) * dF + (s.xgTilde - T(2) * s.ygTilde) * dSd, wD = (s.xc - s.yc) * dL;
  const T alpha = (s.xg - T(2) * s.yg) * dF + (T(1.5) * s.xm - T(2) * s.ym + T(0.5) * s.zm) * dSd;
  T A[3][3];
  for (int a = 0; a < 3; ++a) {
    U[a] += s.ya * F[a] + uD * d[a] + s.ybTilde * Lxd[a] + T(2) * s.ygTilde * Sd[a];
    W[a] += s.yb * Fxd[a] + s.yc * L[a] + wD * d[a] + T(2) * s.yhTilde * dxSd[a];
    const T v = T(2) * (s.yg * F[a] + s.yh * Lxd[a] + (s.ym - s.zm) * Sd[a]) + alpha * d[a];
    for (int b = 0; b < 3; ++b) A[a][b] = v * d[b];
  }
  T e[5];
  symmetricTracelessFromMatrix(A, e);
  for (int k = 0; k < 5; ++k) E[k] += s.zm * S[k] + e[k];
}


// ---- Pressure-moment blocks (see "The compressible-solvent pressure moment" at the top) ----------
// The 12th row and column of a pair (receiver i, source j) or self block, beyond the FTS 11x11:
template <class T>
struct PairBlocksPressure {
  T up[3];  // U_i from s_j
  T ep[5];  // E_i (the -Ē∞ row, 5-vector) from s_j
  T pf[3];  // pressure row (-E∞) of i from F_j
  T ps[5];  // pressure row of i from S_j (5-vector)
  T pp;     // pressure row of i from s_j: 0 for pairs, 3/(16πηa³) for the isolated sphere
};

// The pressure blocks for scalars s (8πη × the mobility) and d = (x_j - x_i)/r, times `scale`.
template <class T>
SK_INLINE PairBlocksPressure<T> pressureBlocksFromScalars(const PairScalarsPressure<T>& s, const T d[3], T scale) {
  PairBlocksPressure<T> b;
  for (int a = 0; a < 3; ++a) {
    b.up[a] = scale * s.uq * d[a];
    b.pf[a] = scale * s.pf * d[a];
  }
  for (int k = 0; k < 5; ++k) {
    T e[3][3];
    symmetricTracelessBasis(k, e);
    T dSd = 0;
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) dSd += d[a] * e[a][c] * d[c];
    b.ep[k] = scale * s.eq * dSd;
    b.ps[k] = scale * s.ps * dSd;
  }
  b.pp = 0;
  return b;
}

// The pressure coupling of sphere j to sphere i at r = x_i - x_j, |r| > ai + aj.
template <class T>
SK_INLINE PairBlocksPressure<T> pairBlocksPressure(T rx, T ry, T rz, T ai, T aj, T eta) {
  const T r = sqrt(rx * rx + ry * ry + rz * rz);
  const T d[3] = {-rx / r, -ry / r, -rz / r};
  return pressureBlocksFromScalars(freeSpacePairScalarsPressure(r, ai, aj), d, T(1) / (T(8) * T(pi) * eta));
}

// The isolated sphere: pp = 3/(16πηa³) (Eq. (28)'s first term), no couplings.
template <class T>
SK_INLINE PairBlocksPressure<T> selfBlocksPressure(T a, T eta) {
  PairBlocksPressure<T> b = {};
  b.pp = T(3) / (T(16) * T(pi) * eta * a * a * a);
  return b;
}

// U += up s,  E += ep s,  P += pf·F + ps·S + pp s   (P: the pressure row, -E∞).
template <class T>
SK_INLINE void addPressureBlocksTimesMoments(const PairBlocksPressure<T>& b, const T F[3], const T S[5], T s, T U[3],
                                             T E[5], T& P) {
  for (int a = 0; a < 3; ++a) {
    U[a] += b.up[a] * s;
    P += b.pf[a] * F[a];
  }
  for (int k = 0; k < 5; ++k) {
    E[k] += b.ep[k] * s;
    P += b.ps[k] * S[k];
  }
  P += b.pp * s;
}

}  // namespace stokesian::grandmobility
