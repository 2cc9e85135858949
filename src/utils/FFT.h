#pragma once
// Fast Fourier transforms on the backend: cuFFT on CUDA, FFTW (OpenMP-threaded) on the CPU.
// This header is plain C++; the backend handles live in FFT.cu.
//
// Layout. A grid is given as sizes {nx}, {nx, ny} or {nx, ny, nz} in Stokesian's grid order:
// x is the fastest-varying index, element (i, j, k) lies at i + nx * (j + ny * k). Batches are
// contiguous: transform b starts at b times the size of one transform, on each side. For the
// real transforms (R2C, C2R) the complex side keeps only kx = 0 .. nx/2 along x (the rest follow
// from Hermitian symmetry), so it holds (nx/2 + 1) * ny * nz values, mode (kx, ky, kz) at
// kx + (nx/2 + 1) * (ky + ny * kz); the real side is unpadded.
//
// Convention (the same as cuFFT's and FFTW's, for every kind, rank and precision):
//   forward:  F(k) = sum_x f(x) exp(-2 pi i k.x / N)   (sign -1)
//   inverse:  f(x) = sum_k F(k) exp(+2 pi i k.x / N)   (sign +1)
// where k.x / N = kx x / nx + ky y / ny + kz z / nz. Neither direction is normalized: forward
// then inverse multiplies the data by points() = nx * ny * nz. Mode index kx stands for the
// frequency kx for kx <= nx/2 and kx - nx above (likewise along y and z).
//
// Execution. forward and inverse take device pointers (DeviceBuffer::data()). On CUDA they are
// queued on the plan's stream and return at once; on the CPU they return when done. The stream
// handed to the constructor must outlive the plan. A plan may be used by one host thread at a
// time (the C2R scratch buffer is shared between calls).
#include <cstddef>
#include <memory>
#include <type_traits>
#include <vector>

#include "utils/Backend.h"
#include "utils/Stream.h"

namespace stokesian {

// An interleaved complex number, layout-compatible with cufftComplex / cufftDoubleComplex and
// fftwf_complex / fftw_complex (the alignment matches float2 / double2).
template <class T>
struct alignas(2 * sizeof(T)) Complex {
  T re, im;
};

template <class T>
SK_INLINE Complex<T> operator+(Complex<T> a, Complex<T> b) { return {a.re + b.re, a.im + b.im}; }
template <class T>
SK_INLINE Complex<T> operator-(Complex<T> a, Complex<T> b) { return {a.re - b.re, a.im - b.im}; }
template <class T>
SK_INLINE Complex<T> operator*(Complex<T> a, Complex<T> b) {
  return {a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re};
}
template <class T>
SK_INLINE Complex<T> operator*(T s, Complex<T> a) { return {s * a.re, s * a.im}; }
template <class T>
SK_INLINE Complex<T> conj(Complex<T> a) { return {a.re, -a.im}; }

enum class FFTKind {
  C2C,  // complex <-> complex: forward and inverse, out of place or in place
  R2C,  // real -> half complex: forward only, out of place
  C2R   // half complex -> real: inverse only, out of place
};

struct FFTDescription {
  FFTKind kind = FFTKind::C2C;
  std::vector<int> sizes;  // {nx}, {nx, ny} or {nx, ny, nz}, x fastest (see above)
  int batch = 1;           // number of transforms of this shape stored one after the other
  // At most this many transforms of the batch per backend execution (0: as many as fit the int
  // index range of cuFFT's and FFTW's plan interfaces, 2^31 - 1 values on either side). Batches
  // beyond that range run as several executions of a divisor of the batch; a smaller cap also
  // bounds cuFFT's work area, which grows with the planned batch.
  int maxBatchPerExecution = 0;
};

// A plan for T = float or double (both instantiated in FFT.cu). Construction validates the
// description (InvalidArgument) and creates the backend plan (BackendError); it allocates memory,
// so create plans at set-up, not inside a time step. Movable, not copyable.
template <class T>
class FFTPlan {
  static_assert(std::is_same_v<T, float> || std::is_same_v<T, double>, "FFTPlan<T>: T is float or double");

 public:
  FFTPlan(const FFTDescription& description, const Stream& stream = {});
  ~FFTPlan();
  FFTPlan(FFTPlan&&) noexcept;
  FFTPlan& operator=(FFTPlan&&) noexcept;
  FFTPlan(const FFTPlan&) = delete;
  FFTPlan& operator=(const FFTPlan&) = delete;

  // C2C. in == out transforms in place; otherwise the arrays must not overlap and `in` is kept.
  void forward(const Complex<T>* in, Complex<T>* out);
  void inverse(const Complex<T>* in, Complex<T>* out);
  // R2C: in holds realSpaceSize() values, out fourierSpaceSize(); `in` is kept.
  void forward(const T* in, Complex<T>* out);
  // C2R: in holds fourierSpaceSize() values of a Hermitian spectrum (that of a real field; for
  // others, e.g. a nonzero imaginary part at k = 0, the result depends on the backend), out
  // realSpaceSize().
  // `in` is kept: cuFFT and FFTW overwrite the input of a C2R transform, so the plan copies it,
  // one execution's part at a time (see maxBatchPerExecution), into a scratch buffer of its own.
  void inverse(const Complex<T>* in, T* out);

  FFTKind kind() const;
  int rank() const;
  const std::vector<int>& sizes() const;
  int batch() const;
  // Grid points of one transform, nx * ny * nz: the factor of a forward-inverse round trip.
  std::size_t points() const;
  // Elements of the whole (batched) array on each side: real values for R2C/C2R, complex for
  // C2C on the real-space side; complex values on the Fourier side.
  std::size_t realSpaceSize() const;
  std::size_t fourierSpaceSize() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace stokesian
