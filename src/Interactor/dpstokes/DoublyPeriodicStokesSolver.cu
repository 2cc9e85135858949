// The doubly periodic Stokes solver (see DoublyPeriodicStokesSolver.h for the method and its
// sources; equation numbers are those of Hashemi et al., J. Chem. Phys. 158, 154101 (2023)).
#include "Interactor/dpstokes/DoublyPeriodicStokesSolver.h"

#include <cmath>
#include <vector>

#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

const char* toString(DPGeometry geometry) {
  switch (geometry) {
    case DPGeometry::open: return "open";
    case DPGeometry::bottomWall: return "bottomWall";
    case DPGeometry::slit: return "slit";
  }
  return "unknown";
}

namespace {

using C = Complex<real>;
using CD = Complex<double>;

SK_INLINE CD toDouble(C a) { return {double(a.re), double(a.im)}; }
SK_INLINE C toReal(CD a) { return {real(a.re), real(a.im)}; }
SK_INLINE CD asCD(CD a) { return a; }  // the series values of the BVP work: complex or real
SK_INLINE CD asCD(double a) { return {a, 0}; }
SK_INLINE CD operator/(CD a, CD b) {
  const double d = b.re * b.re + b.im * b.im;
  return {(a.re * b.re + a.im * b.im) / d, (a.im * b.re - a.re * b.im) / d};
}
SK_INLINE double norm2(CD a) { return a.re * a.re + a.im * a.im; }
SK_INLINE CD timesI(double s, CD a) { return {-s * a.im, s * a.re}; }  // (i s) a

// ---- the spectral-integration BVP (Greengard 1991; Maxian et al. 2021, App. A) --------------
// y_ss − κ² y = R on s ∈ [−1, 1], unknowns c_n (n < N) with y_ss = Σ c_n T_n, and d0, d1:
//   y_s = d1 + I c,   y = d0 + I(y_s),   (I a)_n = (σ_{n−1} a_{n−1} − a_{n+1}) / 2n, σ_0 = 2.
// Projected on T_0 .. T_{N−1}: row 0: c_0 − κ² d0 = R_0; row 1: (1 + κ²/8) c_1 − κ²/8 c_3 − κ² d1 =
// R_1; rows n ≥ 2: lower(n) c_{n−2} + diag(n) c_n + upper(n) c_{n+2} = R_n (c_m = 0 for m ≥ N).
SK_INLINE double lowerCoef(int n, double k2) {  // n ≥ 2
  return -k2 * (n == 2 ? 2 : 1) / double(4 * n * (n - 1));
}
SK_INLINE double diagCoef(int n, double k2) {
  if (n == 0) return 1;
  if (n == 1) return 1 + k2 / 8;
  return 1 + k2 / double(2 * (n * n - 1));
}
SK_INLINE double upperCoef(int n, int N, double k2) {
  if (n == 0 || n + 2 >= N) return 0;
  if (n == 1) return -k2 / 8;
  return -k2 / double(4 * n * (n + 1));
}

// Strided view of one mode's series: element n at p[n * stride].
template <class V>
struct Series {
  V* p;
  int stride;
  SK_HD V& operator[](int n) const { return p[n * stride]; }
};

// Forward elimination of both parity systems: upper'[n] = upper(n) / denom(n), inv[n] = 1/denom(n).
SK_INLINE void factor(Series<double> up, Series<double> inv, int N, double k2) {
  for (int n = 0; n < N; ++n) {
    const double denom = diagCoef(n, k2) - (n >= 2 ? lowerCoef(n, k2) * up[n - 2] : 0.0);
    inv[n] = 1 / denom;
    up[n] = upperCoef(n, N, k2) * inv[n];
  }
}

// Truncated series of y_s (Y1) and y (Y0) from (c, d0, d1) (c_m = 0 for m ≥ N):
//   Y1_0 = d1, Y1_n = (σ_{n−1} c_{n−1} − c_{n+1}) / 2n (1 ≤ n ≤ N);
//   Y0_0 = d0, Y0_n = (σ_{n−1} Y1_{n−1} − Y1_{n+1}) / 2n (1 ≤ n < N).
// Host side only: it defines the boundary weights below; the device streams the same recurrences
// (writeSolution).
struct Integrated {
  const double* c;
  double d0, d1;
  int N;
  double cc(int n) const { return n < 0 || n >= N ? 0.0 : c[n]; }
  double y1(int n) const { return n == 0 ? d1 : ((n == 1 ? 2.0 : 1.0) * cc(n - 1) - cc(n + 1)) / (2 * n); }
  double y0(int n) const { return n == 0 ? d0 : ((n == 1 ? 2.0 : 1.0) * y1(n - 1) - y1(n + 1)) / (2 * n); }
};

// The end values of the truncated series are linear in (c, d0, d1) with k-independent weights:
//   y(±1) = d0 ± d1 + Σ_n v±_n c_n,   y_s(±1) = d1 + Σ_n s±_n c_n
// (d0 enters Y0_0 only, d1 enters Y1_0 and through it Y0_1). weights[4n + q], q = 0 .. 3 for
// v+, v−, s+, s−, computed once per solver from unit vectors c = e_n (boundaryWeights). With them
// each BVP's boundary data cost one pass over c, folded into the back substitution.
enum { wTopValue, wBottomValue, wTopSlope, wBottomSlope };
std::vector<double> boundaryWeights(int N) {
  std::vector<double> weights(4 * std::size_t(N)), unit(N, 0.0);
  for (int m = 0; m < N; ++m) {
    unit[m] = 1;
    const Integrated y{unit.data(), 0, 0, N};
    for (int n = 0; n < N; ++n) {
      const double sign = n % 2 ? -1.0 : 1.0;
      weights[4 * m + wTopValue] += y.y0(n);
      weights[4 * m + wBottomValue] += sign * y.y0(n);
      weights[4 * m + wTopSlope] += y.y1(n);
      weights[4 * m + wBottomSlope] += sign * y.y1(n);
    }
    unit[m] = 0;
  }
  return weights;
}

// Σ_n weight_n c_n of the four end functionals, split by the parity of n (the homogeneous
// responses are the even and the odd half of one vector).
template <class V>
struct BoundarySums {
  V topValue{}, bottomValue{}, topSlope{}, bottomSlope{};
};
template <class V>
struct ParitySums {
  BoundarySums<V> parity[2];
};

// a·y + b·∂z y at one end (top or bottom) of the truncated series; dz = 2/H.
struct Robin {
  bool top;
  double a, b;
};
template <class V>
SK_INLINE CD robinValue(Robin r, CD d0, CD d1, const BoundarySums<V>& s, double dz) {
  const CD y = r.top ? d0 + d1 + asCD(s.topValue) : d0 - d1 + asCD(s.bottomValue);
  const CD ys = d1 + asCD(r.top ? s.topSlope : s.bottomSlope);
  return r.a * y + (r.b * dz) * ys;
}

// In-place tridiagonal solve of both parity systems (rows n couple n − 2, n, n + 2), the
// right-hand side given as rhs(n) (read just before x[n] is written: it may read x[n] itself).
// The previous unknowns are carried in registers, so each entry is read and written once per sweep;
// the back substitution accumulates the boundary sums of the finished solution, per parity of n
// (Sums = ParitySums<V>, for the homogeneous responses) or in total (Sums = BoundarySums<V>: fewer
// live registers in the hot loop).
template <class V>
SK_INLINE BoundarySums<V>& sumsOf(ParitySums<V>& s, int n) { return s.parity[n % 2]; }
template <class V>
SK_INLINE BoundarySums<V>& sumsOf(BoundarySums<V>& s, int) { return s; }
template <class Sums, class V, class Rhs>
SK_INLINE Sums triSolve(Series<V> x, Series<double> up, Series<double> inv, int N, double k2,
                        const double* weights, Rhs rhs) {
  V previous2{}, previous1{};  // x'[n − 2], x'[n − 1] of the forward sweep
  for (int n = 0; n < N; ++n) {
    V v = rhs(n);
    if (n >= 2) v = v - lowerCoef(n, k2) * previous2;
    v = inv[n] * v;
    x[n] = v;
    previous2 = previous1;
    previous1 = v;
  }
  Sums sums;
  V next2{}, next1{};  // x[n + 2], x[n + 1]
  for (int n = N - 1; n >= 0; --n) {
    V v = x[n];
    if (n + 2 < N) {
      v = v - up[n] * next2;
      x[n] = v;
    }
    BoundarySums<V>& s = sumsOf(sums, n);
    const double* w = weights + 4 * n;
    s.topValue = s.topValue + w[wTopValue] * v;
    s.bottomValue = s.bottomValue + w[wBottomValue] * v;
    s.topSlope = s.topSlope + w[wTopSlope] * v;
    s.bottomSlope = s.bottomSlope + w[wBottomSlope] * v;
    next2 = next1;
    next1 = v;
  }
  return sums;
}

// The factored BVP operator of one mode: (∂s² − κ²), its elimination factors and the homogeneous
// responses h (even entries: d0 = 1, odd: d1 = 1) with their boundary sums.
struct ModeOperator {
  Series<double> up, inv, h;
  int N;
  double k2, dz;
  const double* weights;
  ParitySums<double> homogeneous;
};
SK_INLINE ModeOperator modeOperator(Series<double> up, Series<double> inv, Series<double> h, int N, double k2,
                                    double dz, const double* weights) {
  factor(up, inv, N, k2);
  const ParitySums<double> sums =
      triSolve<ParitySums<double>>(h, up, inv, N, k2, weights, [k2](int n) { return n < 2 ? k2 : 0.0; });
  return {up, inv, h, N, k2, dz, weights, sums};
}

// From the particular solution c (in x) and the constants d0, d1: writes the truncated y to out and,
// if slope.p, ∂z y = (2/H) y_s to slope, streaming the recurrences of Integrated over c + h d.
SK_INLINE void writeSolution(Series<CD> x, const ModeOperator& op, CD d0, CD d1, Series<C> out, Series<CD> slope) {
  const int N = op.N;
  const auto c = [&](int m) { return m < N ? x[m] + op.h[m] * (m % 2 ? d1 : d0) : CD{0, 0}; };
  CD cn = c(0), cn1 = c(1);  // c_n, c_{n+1}
  CD y1Previous{0, 0}, y1n = d1;  // Y1_{n−1}, Y1_n
  for (int n = 0; n < N; ++n) {
    const CD cn2 = c(n + 2);
    const CD y1Next = (1.0 / (2 * (n + 1))) * ((n == 0 ? 2.0 : 1.0) * cn - cn2);
    const CD y0 = n == 0 ? d0 : (1.0 / (2 * n)) * ((n == 1 ? 2.0 : 1.0) * y1Previous - y1Next);
    out[n] = toReal(y0);
    if (slope.p) slope[n] = op.dz * y1n;
    y1Previous = y1n;
    y1n = y1Next;
    cn = cn1;
    cn1 = cn2;
  }
}

// Solves (∂s² − κ²) y = r, r_n = rhs(n) (already (H/2)²-scaled), with r0: value g0 and r1: value g1,
// using x as scratch; writes y to out and, if slope.p, ∂z y to slope.
template <class Rhs>
SK_INLINE void solveBVP(const ModeOperator& op, Series<CD> x, Rhs rhs, Robin r0, CD g0, Robin r1, CD g1,
                        Series<C> out, Series<CD> slope) {
  const BoundarySums<CD> p = triSolve<BoundarySums<CD>>(x, op.up, op.inv, op.N, op.k2, op.weights, rhs);
  const BoundarySums<double>& e0 = op.homogeneous.parity[0];
  const BoundarySums<double>& e1 = op.homogeneous.parity[1];
  const CD zero{0, 0}, one{1, 0};
  const CD rhs0 = g0 - robinValue(r0, zero, zero, p, op.dz), rhs1 = g1 - robinValue(r1, zero, zero, p, op.dz);
  const CD a00 = robinValue(r0, one, zero, e0, op.dz), a01 = robinValue(r0, zero, one, e1, op.dz);
  const CD a10 = robinValue(r1, one, zero, e0, op.dz), a11 = robinValue(r1, zero, one, e1, op.dz);
  const CD det = a00 * a11 - a01 * a10;
  const CD d0 = (rhs0 * a11 - a01 * rhs1) / det, d1 = (a00 * rhs1 - a10 * rhs0) / det;
  writeSolution(x, op, d0, d1, out, slope);
}

// Gaussian elimination with partial pivoting, 8×8 complex double, in place (A x = b → b).
SK_INLINE void solve8(CD (&A)[8][8], CD (&b)[8]) {
  for (int col = 0; col < 8; ++col) {
    int piv = col;
    for (int r = col + 1; r < 8; ++r)
      if (norm2(A[r][col]) > norm2(A[piv][col])) piv = r;
    if (piv != col) {
      for (int c = 0; c < 8; ++c) {
        const CD t = A[col][c];
        A[col][c] = A[piv][c];
        A[piv][c] = t;
      }
      const CD t = b[col];
      b[col] = b[piv];
      b[piv] = t;
    }
    for (int r = col + 1; r < 8; ++r) {
      const CD m = A[r][col] / A[col][col];
      for (int c = col; c < 8; ++c) A[r][c] = A[r][c] - m * A[col][c];
      b[r] = b[r] - m * b[col];
    }
  }
  for (int r = 7; r >= 0; --r) {
    CD s = b[r];
    for (int c = r + 1; c < 8; ++c) s = s - A[r][c] * b[c];
    b[r] = s / A[r][r];
  }
}

// Correction unknowns, in this order: C0, D0, Cx, Cy, Cz, Dx, Dy, Dz (D rescaled: D ← D e^{kH}).
enum { iC0, iD0, iCx, iCy, iCz, iDx, iDy, iDz };

// Rows of u, v, w (value and ∂z) of the correction basis (A4)–(A6) at z; E = e^{−kH}.
struct CorrectionBasis {
  CD u[8], v[8], w[8], du[8], dv[8], dw[8];
};
SK_INLINE CorrectionBasis correctionBasis(double z, double kx, double ky, double k, double H, double eta) {
  const double eM = exp(-k * z), eP = exp(k * (z - H));
  const double zeM = z * eM, zeP = z * eP, dzeM = (1 - k * z) * eM, dzeP = (1 + k * z) * eP;
  const CD ax{0, -kx / (2 * eta * k)}, ay{0, -ky / (2 * eta * k)};  // −i k_{x,y} / 2ηk, (A5)
  CorrectionBasis B{};
  for (int q = 0; q < 8; ++q) B.u[q] = B.v[q] = B.w[q] = B.du[q] = B.dv[q] = B.dw[q] = CD{0, 0};
  B.u[iC0] = zeM * ax;   B.du[iC0] = dzeM * ax;
  B.u[iD0] = -zeP * ax;  B.du[iD0] = -dzeP * ax;
  B.v[iC0] = zeM * ay;   B.dv[iC0] = dzeM * ay;
  B.v[iD0] = -zeP * ay;  B.dv[iD0] = -dzeP * ay;
  B.w[iC0] = CD{zeM / (2 * eta), 0};  B.dw[iC0] = CD{dzeM / (2 * eta), 0};  // (A6)
  B.w[iD0] = CD{zeP / (2 * eta), 0};  B.dw[iD0] = CD{dzeP / (2 * eta), 0};
  B.u[iCx] = CD{eM, 0};  B.du[iCx] = CD{-k * eM, 0};
  B.v[iCy] = CD{eM, 0};  B.dv[iCy] = CD{-k * eM, 0};
  B.w[iCz] = CD{eM, 0};  B.dw[iCz] = CD{-k * eM, 0};
  B.u[iDx] = CD{eP, 0};  B.du[iDx] = CD{k * eP, 0};
  B.v[iDy] = CD{eP, 0};  B.dv[iDy] = CD{k * eP, 0};
  B.w[iDz] = CD{eP, 0};  B.dw[iDz] = CD{k * eP, 0};
  return B;
}

struct ModeGeometry {
  int nx, ny, nz, modes;
  double Lx, Ly, H, eta;
  DPGeometry geometry;
  double slip0, slipH;
  Real3 wall0, wallH;
  double norm;  // 1 / (nx ny)
  SK_HD bool nyquist(int b) const {
    const int hx = nx / 2 + 1, ix = b % hx, iy = b / hx;
    return (nx % 2 == 0 && ix == nx / 2) || (ny % 2 == 0 && iy == ny / 2);
  }
  SK_HD void wave(int b, double& kx, double& ky) const {
    const int hx = nx / 2 + 1, ix = b % hx, iy = b / hx;
    kx = 2 * pi * ix / Lx;
    ky = 2 * pi * (iy <= ny / 2 ? iy : iy - ny) / Ly;
  }
};

// Per Fourier mode: the DP subproblem (k ≠ 0) or the zero mode, plus the wall-correction constants.
// The BVP work (right-hand sides, factors, responses) is in double also in float builds: the
// integration formulation solves for y'' = κ²y + R, of size |R| while y ~ |R|/κ², so rounding
// errors in y'' reach y amplified by ~κ²/4 = (kH)²/16 (measured: 1e-3 relative at kH = 300 with
// float work arrays, 1e-12 in double). Inputs and outputs stay `real`.
struct SolveModes {
  // Latency bound (serial sweeps per thread): 162 registers uncapped fit one 256-thread block per
  // multiprocessor; capped at 128 for two (ptxas: 72 bytes of spills; a cap for three, 80
  // registers, spills 656 bytes of loads per thread).
  static constexpr int minBlocksPerMultiprocessor = 2;
  ModeGeometry g;
  const C* force;  // 3 blocks of coefficients
  C* solution;     // 4 blocks: u, v, w, p coefficients
  CD* rhs;
  CD* slope;
  double* upper;
  double* inverse;
  double* responses;
  const double* weights;  // boundaryWeights(nz)
  C* correction;          // 8 × modes

  // The modes k ≠ 0 (b = 0 is zero(), the wall constants walls(): separate kernels, so that this
  // one, the hot loop, is not sized for their registers and stack: 142 registers and a 1.2 kB stack
  // frame when they shared it).
  SK_HD void operator()(int b) const {
    if (b == 0) return;
    const int N = g.nz, M = g.modes;
    const std::size_t block = std::size_t(N) * M;
    const Series<C> fx{const_cast<C*>(force) + b, M}, fy{const_cast<C*>(force) + block + b, M},
        fz{const_cast<C*>(force) + 2 * block + b, M};
    const Series<C> u{solution + b, M}, v{solution + block + b, M}, w{solution + 2 * block + b, M},
        p{solution + 3 * block + b, M};
    const Series<CD> R{rhs + b, M}, S{slope + b, M}, none{nullptr, M};
    const Series<double> up{upper + b, M}, inv{inverse + b, M}, h{responses + b, M};
    if (g.nyquist(b)) {
      for (int n = 0; n < N; ++n) u[n] = v[n] = w[n] = p[n] = C{};
      return;
    }
    double kx, ky;
    g.wave(b, kx, ky);
    const double k = sqrt(kx * kx + ky * ky), eta = g.eta, norm = g.norm;
    const double dz = 2 / g.H, quarterH2 = g.H * g.H / 4, kappa2 = k * k * quarterH2;
    const ModeOperator op = modeOperator(up, inv, h, N, kappa2, dz, weights);
    // Pressure (15) with the DtN conditions (17), extended by the jumps of f̂_z at the slab faces:
    // (∂z − k) p(0) = f̂_z(0), (∂z + k) p(H) = f̂_z(H) (see the header; (17) when f̂_z vanishes there).
    const CD fz0 = norm * toDouble(chebyshevBottom(fz.p, M, N));
    const CD fzH = norm * toDouble(chebyshevTop(fz.p, M, N));
    // Step 2 of Sec. III D: ∂z f̂_z by Chebyshev differentiation (in double). (Carrying (H/2)f̂_z as a
    // known part of p_s instead, to avoid differentiating, was tried: it cancels in p at large κ
    // and made double results 10-1000x worse at kH = 300, with no gain in float.)
    for (int n = 0; n < N; ++n) R[n] = toDouble(fz[n]);
    chebyshevDerivative(R.p, M, N, R.p, M, dz);
    const Robin bottom{false, -k, 1}, top{true, k, 1};
    solveBVP(op, R, [&](int n) {
      return (norm * quarterH2) * (R[n] + timesI(kx, toDouble(fx[n])) + timesI(ky, toDouble(fy[n])));
    }, bottom, fz0, top, fzH, p, S);
    const CD p0 = toDouble(chebyshevBottom(p.p, M, N)), pH = toDouble(chebyshevTop(p.p, M, N));
    // Velocities (18) with (22), (24): (∂z ∓ k) û = ±(i k_x / 2kη) p̂, (∂z ∓ k) ŵ = p̂ / 2η.
    const double s = 1 / (2 * k * eta);
    const CD ix{0, kx * s}, iy{0, ky * s};
    solveBVP(op, R, [&](int n) { return (quarterH2 / eta) * (timesI(kx, toDouble(p[n])) - norm * toDouble(fx[n])); },
             bottom, ix * p0, top, -1.0 * (ix * pH), u, none);
    solveBVP(op, R, [&](int n) { return (quarterH2 / eta) * (timesI(ky, toDouble(p[n])) - norm * toDouble(fy[n])); },
             bottom, iy * p0, top, -1.0 * (iy * pH), v, none);
    solveBVP(op, R, [&](int n) { return (quarterH2 / eta) * (S[n] - norm * toDouble(fz[n])); }, bottom,
             (0.5 / eta) * p0, top, (0.5 / eta) * pH, w, none);
  }

  // Correction constants of mode b from the DP solution's wall data (zero for b = 0 and the Nyquist
  // modes; walls only).
  SK_HD void walls(int b) const {
    const int N = g.nz, M = g.modes;
    const double dz = 2 / g.H;
    for (int q = 0; q < 8; ++q) correction[q * M + b] = C{};
    if (b == 0 || g.nyquist(b)) return;
    double kxd, kyd;
    g.wave(b, kxd, kyd);
    const double kd = sqrt(kxd * kxd + kyd * kyd);
    const std::size_t block = std::size_t(N) * M;
    const Series<C> u{solution + b, M}, v{solution + block + b, M}, w{solution + 2 * block + b, M};
    // Wall data from the truncated DP series (36), (A3) (wall velocities enter k = 0 only).
    const CD u0 = toDouble(chebyshevBottom(u.p, M, N)), v0 = toDouble(chebyshevBottom(v.p, M, N)),
             w0 = toDouble(chebyshevBottom(w.p, M, N));
    CD x[8];
    for (int q = 0; q < 8; ++q) x[q] = CD{0, 0};
    if (g.geometry == DPGeometry::bottomWall) {
      // (37), (40): C_{x,y,z} = −u_DP(0), C0 = 2η(k ŵ₀ − i k_x û₀ − i k_y v̂₀).
      const CD uh = -1.0 * u0, vh = -1.0 * v0, wh = -1.0 * w0;
      x[iCx] = uh;
      x[iCy] = vh;
      x[iCz] = wh;
      x[iC0] = (2 * g.eta) * (kd * wh - CD{0, kxd} * uh - CD{0, kyd} * vh);
    } else {
      const CD uH = toDouble(chebyshevTop(u.p, M, N)), vH = toDouble(chebyshevTop(v.p, M, N)),
               wH = toDouble(chebyshevTop(w.p, M, N));
      const CD du0 = toDouble(chebyshevSlopeBottom(u.p, M, N, real(dz))),
               dv0 = toDouble(chebyshevSlopeBottom(v.p, M, N, real(dz))),
               duH = toDouble(chebyshevSlopeTop(u.p, M, N, real(dz))),
               dvH = toDouble(chebyshevSlopeTop(v.p, M, N, real(dz)));
      // (A3): boundary data of the correction; (A7)–(A10): the 8×8 system.
      x[0] = -1.0 * u0 + g.slip0 * du0;
      x[1] = -1.0 * v0 + g.slip0 * dv0;
      x[2] = -1.0 * w0;
      x[3] = -1.0 * uH - g.slipH * duH;
      x[4] = -1.0 * vH - g.slipH * dvH;
      x[5] = -1.0 * wH;
      const CorrectionBasis B0 = correctionBasis(0, kxd, kyd, kd, g.H, g.eta);
      const CorrectionBasis BH = correctionBasis(g.H, kxd, kyd, kd, g.H, g.eta);
      CD A[8][8];
      const CD ikx{0, kxd}, iky{0, kyd};
      for (int q = 0; q < 8; ++q) {
        A[0][q] = B0.u[q] - g.slip0 * B0.du[q];  // (A7a)
        A[1][q] = B0.v[q] - g.slip0 * B0.dv[q];
        A[2][q] = B0.w[q];                       // (A7b)
        A[3][q] = BH.u[q] + g.slipH * BH.du[q];  // (A7c)
        A[4][q] = BH.v[q] + g.slipH * BH.dv[q];
        A[5][q] = BH.w[q];                       // (A7d)
        A[6][q] = ikx * B0.u[q] + iky * B0.v[q] + B0.dw[q];  // (A10a): ∇·u = 0 at z = 0
        A[7][q] = ikx * BH.u[q] + iky * BH.v[q] + BH.dw[q];  // (A10b): at z = H
      }
      solve8(A, x);
    }
    for (int q = 0; q < 8; ++q) correction[q * M + b] = toReal(x[q]);
  }

  // k = 0 for the total solution, (45)–(52), (A11)–(A12).
  SK_HD void zero() const {
    const int N = g.nz, M = g.modes;
    const std::size_t block = std::size_t(N) * M;
    const Series<C> fx{const_cast<C*>(force), M}, fy{const_cast<C*>(force) + block, M},
        fz{const_cast<C*>(force) + 2 * block, M};
    const Series<C> u{solution, M}, v{solution + block, M}, w{solution + 2 * block, M}, p{solution + 3 * block, M};
    const Series<CD> R{rhs, M}, S{slope, M};
    const double halfH = g.H / 2, quarterH2 = g.H * g.H / 4, norm = g.norm;
    const ModeOperator op = modeOperator(Series<double>{upper, M}, Series<double>{inverse, M},
                                         Series<double>{responses, M}, N, 0.0, 2 / g.H, weights);
    for (int n = 0; n < N; ++n) {
      w[n] = C{};  // (47)
      R[n] = norm * toDouble(fz[n]);
    }
    chebyshevIntegral(R.p, M, N, R.p, M, halfH);  // (50), p̂(0, 0) = 0
    for (int n = 0; n < N; ++n) p[n] = toReal(R[n]);
    const Series<C> f[2] = {fx, fy}, out[2] = {u, v};
    const double wall0[2] = {g.wall0.x, g.wall0.y}, wallH[2] = {g.wallH.x, g.wallH.y};
    for (int c = 0; c < 2; ++c) {
      Robin r0{false, 1, 0}, r1{true, 0, 1};  // bottom wall (52): û(0) = U, ∂z û(H) = 0
      CD g0{wall0[c], 0}, g1{0, 0};
      if (g.geometry == DPGeometry::slit) {  // (A12)
        r0 = Robin{false, 1, -g.slip0};
        r1 = Robin{true, 1, g.slipH};
        g1 = CD{wallH[c], 0};
      } else if (g.geometry == DPGeometry::open) {
        // û(0) = −(1/2η) ∫ z' f dz', ∂z û(0) = (1/2η) ∫ f dz', with F1 = ∫₀^z f, F2 = ∫₀^z F1:
        // ∫₀^H f = F1(H), ∫₀^H z' f = H F1(H) − F2(H).
        for (int n = 0; n < N; ++n) S[n] = norm * toDouble(f[c][n]);
        chebyshevIntegral(S.p, M, N, S.p, M, halfH);
        const CD F1 = chebyshevTop(S.p, M, N);
        chebyshevIntegral(S.p, M, N, S.p, M, halfH);
        const CD F2 = chebyshevTop(S.p, M, N);
        r0 = Robin{false, 1, 0};
        r1 = Robin{false, 0, 1};
        g0 = (-0.5 / g.eta) * (g.H * F1 - F2);
        g1 = (0.5 / g.eta) * F1;
      }
      const Series<C> fc = f[c];
      solveBVP(op, R, [&](int n) { return (-quarterH2 * norm / g.eta) * toDouble(fc[n]); },  // (51)
               r0, g0, r1, g1, out[c], Series<CD>{nullptr, M});
    }
  }
};

struct SolveZeroMode {
  SolveModes modes;
  SK_HD void operator()(int) const { modes.zero(); }
};
struct WallConstants {
  SolveModes modes;
  SK_HD void operator()(int b) const { modes.walls(b); }
};

// After the inverse Chebyshev transform: adds the analytic corrections (41)–(44) / (A4)–(A6) at
// node z_j of every mode k ≠ 0.
// The combination Σ_q x_q (row q of correctionBasis) summed in closed form (most entries of the
// basis vanish): with A± = z e^{−kz} C0 ∓ z e^{k(z−H)} D0,
//   û = a_x A− + e^{−kz} C_x + e^{k(z−H)} D_x,  v̂ likewise with a_y, C_y, D_y,
//   ŵ = A+ / 2η + e^{−kz} C_z + e^{k(z−H)} D_z,  p̂ = e^{−kz} C0 + e^{k(z−H)} D0   ((A4)–(A6)).
// One thread per node and mode, the node heights from a table (a double cos per thread cost as much
// as the rest).
struct AddCorrection {
  ModeGeometry g;
  const double* nodeZ;
  const C* correction;
  C* solution;
  bool pressure;
  SK_HD void operator()(int i) const {
    const int M = g.modes, b = i % M, j = i / M;
    if (b == 0 || g.nyquist(b)) return;
    double kx, ky;
    g.wave(b, kx, ky);
    const double k = sqrt(kx * kx + ky * ky), z = nodeZ[j];
    const double eM = exp(-k * z), eP = exp(k * (z - g.H)), zeM = z * eM, zeP = z * eP;
    const auto x = [&](int q) { return toDouble(correction[q * M + b]); };
    const CD C0 = x(iC0), D0 = x(iD0);
    const CD minus = zeM * C0 - zeP * D0, plus = zeM * C0 + zeP * D0;
    const double s = 1 / (2 * g.eta * k);
    const CD du = CD{0, -kx * s} * minus + eM * x(iCx) + eP * x(iDx);
    const CD dv = CD{0, -ky * s} * minus + eM * x(iCy) + eP * x(iDy);
    const CD dw = (0.5 / g.eta) * plus + eM * x(iCz) + eP * x(iDz);
    const std::size_t block = std::size_t(g.nz) * M;
    solution[i] = solution[i] + toReal(du);
    solution[block + i] = solution[block + i] + toReal(dv);
    solution[2 * block + i] = solution[2 * block + i] + toReal(dw);
    if (pressure) solution[3 * block + i] = solution[3 * block + i] + toReal(eM * C0 + eP * D0);
  }
};

void validate(const DoublyPeriodicStokesSolver::Parameters& p) {
  const char* where = "DoublyPeriodicStokesSolver: ";
  require(p.nx >= 2, where, "nx must be at least 2, got ", p.nx);
  require(p.ny >= 2, where, "ny must be at least 2, got ", p.ny);
  require(p.nz >= 3, where, "nz (Chebyshev nodes) must be at least 3, got ", p.nz);
  require(std::isfinite(p.Lx) && p.Lx > 0, where, "Lx must be positive and finite, got ", p.Lx);
  require(std::isfinite(p.Ly) && p.Ly > 0, where, "Ly must be positive and finite, got ", p.Ly);
  require(std::isfinite(p.H) && p.H > 0, where, "H must be positive and finite, got ", p.H);
  require(std::isfinite(p.viscosity) && p.viscosity > 0, where, "viscosity must be positive and finite, got ",
          p.viscosity);
  require(p.geometry == DPGeometry::open || p.geometry == DPGeometry::bottomWall || p.geometry == DPGeometry::slit,
          where, "unknown geometry ", int(p.geometry));
  require(std::isfinite(p.slipBottom) && p.slipBottom >= 0, where, "slipBottom must be >= 0, got ", p.slipBottom);
  require(std::isfinite(p.slipTop) && p.slipTop >= 0, where, "slipTop must be >= 0, got ", p.slipTop);
  if (p.geometry != DPGeometry::slit)
    require(p.slipBottom == 0 && p.slipTop == 0, where, "slip lengths are supported for the slit only; geometry ",
            toString(p.geometry), " got slipBottom ", p.slipBottom, ", slipTop ", p.slipTop);
  require(p.bottomWallVelocity.z == 0 && p.topWallVelocity.z == 0, where,
          "wall velocities must be tangential, got z components ", p.bottomWallVelocity.z, ", ", p.topWallVelocity.z);
  const bool bottomMoves = p.bottomWallVelocity.x != 0 || p.bottomWallVelocity.y != 0;
  const bool topMoves = p.topWallVelocity.x != 0 || p.topWallVelocity.y != 0;
  require(p.geometry != DPGeometry::open || !bottomMoves, where,
          "the open geometry has no bottom wall, got bottomWallVelocity (", p.bottomWallVelocity.x, ", ",
          p.bottomWallVelocity.y, ")");
  require(p.geometry == DPGeometry::slit || !topMoves, where, "geometry ", toString(p.geometry),
          " has no top wall, got topWallVelocity (", p.topWallVelocity.x, ", ", p.topWallVelocity.y, ")");
}

}  // namespace

DoublyPeriodicStokesSolver::DoublyPeriodicStokesSolver(const Parameters& parameters, const Stream& stream)
    : parameters_(parameters), stream_(&stream) {
  validate(parameters);
  const int nx = parameters.nx, ny = parameters.ny, nz = parameters.nz;
  modes_ = (nx / 2 + 1) * ny;
  forward_ = std::make_unique<FFTPlan<real>>(FFTDescription{FFTKind::R2C, {nx, ny}, nz}, stream);
  inverse_ = std::make_unique<FFTPlan<real>>(FFTDescription{FFTKind::C2R, {nx, ny}, nz}, stream);
  chebyshev_ = std::make_unique<ChebyshevTransform>(nz, modes_, stream);
  const std::size_t block = std::size_t(nz) * modes_;
  force_.resize(3 * block);
  solution_.resize(4 * block);
  rhs_.resize(block);
  slope_.resize(block);
  correction_.resize(8 * std::size_t(modes_));
  upper_.resize(block);
  inverseDiagonal_.resize(block);
  responses_.resize(block);
  boundaryWeights_.copyFromHost(boundaryWeights(nz));
  std::vector<double> heights(nz);
  for (int j = 0; j < nz; ++j) heights[j] = chebyshevNode(j, nz, parameters.H);
  nodeHeights_.copyFromHost(heights);
}
DoublyPeriodicStokesSolver::~DoublyPeriodicStokesSolver() = default;
DoublyPeriodicStokesSolver::DoublyPeriodicStokesSolver(DoublyPeriodicStokesSolver&&) noexcept = default;
DoublyPeriodicStokesSolver& DoublyPeriodicStokesSolver::operator=(DoublyPeriodicStokesSolver&&) noexcept = default;

void DoublyPeriodicStokesSolver::solve(const real* force, real* velocity, real* pressure) {
  const Parameters& P = parameters_;
  const std::size_t n = points(), block = std::size_t(P.nz) * modes_;
  for (int c = 0; c < 3; ++c) forward_->forward(force + c * n, force_.data() + c * block);
  chebyshev_->forward(force_.data(), force_.data(), 3);

  const ModeGeometry g{P.nx, P.ny, P.nz, modes_, double(P.Lx), double(P.Ly), double(P.H), double(P.viscosity),
                       P.geometry, double(P.slipBottom), double(P.slipTop), P.bottomWallVelocity,
                       P.topWallVelocity, 1.0 / (double(P.nx) * P.ny)};
  const SolveModes modes{g, force_.data(), solution_.data(), rhs_.data(), slope_.data(), upper_.data(),
                         inverseDiagonal_.data(), responses_.data(), boundaryWeights_.data(), correction_.data()};
  parallelFor(modes_, modes, *stream_);
  parallelFor(1, SolveZeroMode{modes}, *stream_);
  if (P.geometry != DPGeometry::open) parallelFor(modes_, WallConstants{modes}, *stream_);
  const bool withPressure = pressure != nullptr;
  chebyshev_->inverse(solution_.data(), solution_.data(), withPressure ? 4 : 3);
  if (P.geometry != DPGeometry::open)
    parallelFor(int(block), AddCorrection{g, nodeHeights_.data(), correction_.data(), solution_.data(), withPressure},
                *stream_);
  for (int c = 0; c < 3; ++c) inverse_->inverse(solution_.data() + c * block, velocity + c * n);
  if (withPressure) inverse_->inverse(solution_.data() + 3 * block, pressure);
}

}  // namespace stokesian
