#pragma once
// Chebyshev series in the aperiodic direction z ∈ [0, H] of the doubly periodic (DP) solvers
// (Hashemi et al., J. Chem. Phys. 158, 154101 (2023), Sec. III D; shared/papers/notes/
// dp-stokes-reading-guide.md §2.5).
//
// Grid. The type-2 Chebyshev (extrema, Gauss–Lobatto) grid with both endpoints, nz ≥ 2 nodes:
//     s_j = cos(π j / (nz − 1)),   z_j = (H/2)(1 + s_j),   j = 0 .. nz − 1,
// so node 0 is the top z = H and node nz − 1 the bottom z = 0 (z decreases with j; the ordering of
// UAMMD's DPStokes and of the fast cosine transform). A function is represented by the coefficients
// a_n of f(z) = Σ_{n<nz} a_n T_n(s), s = 2z/H − 1, the interpolant through the nodal values.
//
// Batched layout. A block holds `count` series of nz values each, value j of series b at
// j * count + b (series index fastest: one thread per series reads consecutive addresses for each j,
// the layout of a stack of nz xy planes after a 2D FFT). Several blocks lie one after the other,
// block q starting at q * nz * count.
//
// Transform (ChebyshevTransform). Nodal values → coefficients is a DCT-I: with M = nz − 1 and the
// even extension g_m = f_m (m ≤ M), g_m = f_{2M−m} (M < m < 2M) of length 2M, its DFT is
// G_n = f_0 + (−1)^n f_M + 2 Σ_{0<j<M} f_j cos(π n j / M), and
//     a_0 = G_0 / 2M,   a_n = G_n / M (0 < n < M),   a_M = G_M / 2M.
// The inverse builds the even spectrum E_0 = a_0, E_M = a_M, E_n = E_{2M−n} = a_n / 2 and takes an
// unnormalised inverse DFT: f_m = Σ_n E_n e^{iπnm/M}, i.e. f_m = Σ_n a_n cos(π n m / M).
// Two algorithms (ChebyshevAlgorithm), the same maps up to rounding:
//  * fft: the library FFT layer (utils/FFT.h: a batched C2C FFT of length 2(nz − 1), `count`
//    transforms, per block) plus a gather and a scatter pass: O(nz log nz) work per series and
//    2(nz − 1) complex values of scratch per series. The paper's footnote 41 choice (an FFT of
//    2nz − 2 points; Makhoul's no-upsampling DCT is not in cuFFT).
//  * direct: the cosine sums as an nz × nz matrix (double, also summed in double), one pass per block
//    that reads each series once and writes it once: O(nz²) flops but no scratch and a third of the
//    memory traffic. The DP solver's transforms are memory bound: on an H200 with nz = 15 and 5.6e6
//    series, the FFT route took 3.3 ms per block (gather 0.8, FFT 0.7, scatter 1.7), about a
//    quarter of a whole DP solve.
//  automatic takes direct for nz ≤ maxDirectChebyshevNodes (64, where the flops are still cheaper
//  than the FFT route's three passes over 2nz values) and fft above.
// Either is done along z alone so that the DP solver can work between the xy FFT and the z
// transform (it adds the analytic wall corrections on the nodes).
//
// Series operations (SK_HD, one series at a time, strided; usable inside parallelFor bodies):
// derivative and antiderivative of a coefficient vector, endpoint values and slopes, Clenshaw
// evaluation. d/dz = (2/H) d/ds: pass scale = 2/H to the derivatives, H/2 to the integral.
// V is a value type (real, Complex<real>, double, ...) and T its scalar.
#include <memory>

#include "utils/Backend.h"
#include "utils/Buffer.h"
#include "utils/FFT.h"
#include "utils/Stream.h"

namespace stokesian {

// z of node j (see above), in double for the host and device.
SK_INLINE double chebyshevNode(int j, int nz, double H) {
  return 0.5 * H * (1.0 + cos(pi * double(j) / double(nz - 1)));
}

// out = scale · d/ds of the series a (n coefficients; out gets n, the last one 0). Backward
// recurrence b_{n−1} = 0, b_k = b_{k+2} + 2(k+1) a_{k+1}, b_0 halved (Trefethen, Spectral Methods
// in MATLAB, ch. 8). out may be a (in place).
template <class T, class V>
SK_INLINE void chebyshevDerivative(const V* a, int stride, int n, V* out, int outStride, T scale) {
  V bk2{}, bk1{};          // b_{k+2}, b_{k+1}
  V ak1 = a[(n - 1) * stride];  // a_{k+1}
  out[(n - 1) * outStride] = V{};
  for (int k = n - 2; k >= 0; --k) {
    const V ak = a[k * stride];  // read before out[k] may overwrite it
    const V bk = bk2 + T(2 * (k + 1)) * ak1;
    out[k * outStride] = (k == 0 ? T(0.5) : T(1)) * scale * bk;
    bk2 = bk1;
    bk1 = bk;
    ak1 = ak;
  }
}

// out = scale · the antiderivative of the series a that vanishes at s = −1 (z = 0), truncated to n
// coefficients: B_m = (σ_{m−1} a_{m−1} − a_{m+1}) / 2m for 1 ≤ m < n (σ_0 = 2, else 1; a_n = 0),
// B_0 such that Σ (−1)^m B_m = 0 (Greengard, SIAM J. Numer. Anal. 28, 1071 (1991), Eq. (2.6)).
// The dropped term a_{n−1} T_n / 2n is below the series' own truncation error for resolved data.
// out may be a (in place).
template <class T, class V>
SK_INLINE void chebyshevIntegral(const V* a, int stride, int n, V* out, int outStride, T scale) {
  V am1 = a[0];  // a_{m−1}
  V b0{};        // −Σ_{m≥1} (−1)^m B_m
  for (int m = 1; m < n; ++m) {
    const V am = a[m * stride];
    const V ap1 = m + 1 < n ? a[(m + 1) * stride] : V{};
    const V bm = (T(m == 1 ? 2 : 1) * am1 - ap1);
    const V Bm = (scale / T(2 * m)) * bm;
    out[m * outStride] = Bm;
    b0 = (m % 2 ? b0 + Bm : b0 - Bm);
    am1 = am;
  }
  out[0] = b0;
}

// Σ a_m T_m(±1): the value at the top (s = 1, z = H) and at the bottom (s = −1, z = 0).
template <class V>
SK_INLINE V chebyshevTop(const V* a, int stride, int n) {
  V s{};
  for (int m = 0; m < n; ++m) s = s + a[m * stride];
  return s;
}
template <class V>
SK_INLINE V chebyshevBottom(const V* a, int stride, int n) {
  V s{};
  for (int m = 0; m < n; ++m) s = m % 2 ? s - a[m * stride] : s + a[m * stride];
  return s;
}
// scale · d/ds at the ends: T_m'(1) = m², T_m'(−1) = (−1)^{m+1} m².
template <class T, class V>
SK_INLINE V chebyshevSlopeTop(const V* a, int stride, int n, T scale) {
  V s{};
  for (int m = 1; m < n; ++m) s = s + T(m * m) * a[m * stride];
  return scale * s;
}
template <class T, class V>
SK_INLINE V chebyshevSlopeBottom(const V* a, int stride, int n, T scale) {
  V s{};
  for (int m = 1; m < n; ++m) s = m % 2 ? s + T(m * m) * a[m * stride] : s - T(m * m) * a[m * stride];
  return scale * s;
}
// Σ a_m T_m(s) by Clenshaw's recurrence, s ∈ [−1, 1].
template <class T, class V>
SK_INLINE V chebyshevEvaluate(const V* a, int stride, int n, T s) {
  V b1{}, b2{};
  for (int m = n - 1; m >= 1; --m) {
    const V b = a[m * stride] + T(2) * s * b1 - b2;
    b2 = b1;
    b1 = b;
  }
  return a[0] + s * b1 - b2;
}

// Batched nodal ↔ coefficient transforms of complex series (layout above) on the backend.
// forward: nodal values → coefficients; inverse: coefficients → nodal values. `in` may equal
// `out`. Work is queued on the stream given at construction (which must outlive this object).
enum class ChebyshevAlgorithm { automatic, fft, direct };
constexpr int maxDirectChebyshevNodes = 64;  // the direct algorithm keeps one series in a local array

class ChebyshevTransform {
 public:
  // nz ≥ 2, count ≥ 1; direct requires nz ≤ maxDirectChebyshevNodes.
  ChebyshevTransform(int nz, int count, const Stream& stream = Stream::null(),
                     ChebyshevAlgorithm algorithm = ChebyshevAlgorithm::automatic);
  ChebyshevTransform(ChebyshevTransform&&) noexcept;
  ChebyshevTransform& operator=(ChebyshevTransform&&) noexcept;
  ~ChebyshevTransform();

  void forward(const Complex<real>* in, Complex<real>* out, int blocks = 1);
  void inverse(const Complex<real>* in, Complex<real>* out, int blocks = 1);

  int nz() const { return nz_; }
  int count() const { return count_; }
  ChebyshevAlgorithm algorithm() const { return algorithm_; }  // fft or direct (automatic resolved)

 private:
  int nz_ = 0, count_ = 0;
  const Stream* stream_ = nullptr;
  ChebyshevAlgorithm algorithm_ = ChebyshevAlgorithm::fft;
  std::unique_ptr<FFTPlan<real>> plan_;   // fft
  DeviceBuffer<Complex<real>> extended_;  // fft: count series of 2(nz − 1), series-major
  DeviceBuffer<double> forwardMatrix_, inverseMatrix_;  // direct: nz × nz, row n (output) major
};

}  // namespace stokesian
