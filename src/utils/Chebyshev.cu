// Batched Chebyshev transforms, through an FFT of the even extension or as direct cosine sums
// (see utils/Chebyshev.h).
#include "utils/Chebyshev.h"

#include <cmath>
#include <vector>

#include "utils/Error.h"
#include "utils/Launch.h"

namespace stokesian {

namespace {

using C = Complex<real>;

// ext[b, m] = f_{j(m)} of series b, j(m) = m (m ≤ M) or 2M − m: the even extension, series-major.
struct ExtendValues {
  const C* in;
  C* ext;
  int count, M;
  SK_HD void operator()(int i) const {
    const int b = i / (2 * M), m = i % (2 * M);
    const int j = m <= M ? m : 2 * M - m;
    ext[i] = in[j * count + b];
  }
};
// out[n, b] = G_n / M, halved for n = 0 and n = M.
struct ScatterCoefficients {
  const C* ext;
  C* out;
  int count, M;
  SK_HD void operator()(int i) const {
    const int n = i / count, b = i % count;
    const real scale = (n == 0 || n == M) ? real(0.5) / real(M) : real(1) / real(M);
    out[i] = scale * ext[b * 2 * M + n];
  }
};
// ext[b, m] = E_m: the even spectrum a_0, a_n / 2 (0 < n < M), a_M, mirrored.
struct ExtendCoefficients {
  const C* in;
  C* ext;
  int count, M;
  SK_HD void operator()(int i) const {
    const int b = i / (2 * M), m = i % (2 * M);
    const int n = m <= M ? m : 2 * M - m;
    const real w = (n == 0 || n == M) ? real(1) : real(0.5);
    ext[i] = w * in[n * count + b];
  }
};
struct ScatterValues {
  const C* ext;
  C* out;
  int count, M;
  SK_HD void operator()(int i) const {
    const int j = i / count, b = i % count;
    out[i] = ext[b * 2 * M + j];
  }
};

// Direct: out_n = Σ_j A_nj in_j for one series per work item. All nz values are read before any
// is written, so in may equal out. The sums run in double also in float builds: float sums of nz
// terms doubled the rounding of the FFT route at nz = 40 (seen in the divergence of DP solutions,
// whose z derivative weighs coefficient n by n²), and the pass is memory bound, so the double flops
// cost nothing measurable.
struct DirectTransform {
  const C* in;
  C* out;
  const double* matrix;  // nz × nz, row n major
  int count, nz;
  SK_HD void operator()(int b) const {
    C f[maxDirectChebyshevNodes];
    for (int j = 0; j < nz; ++j) f[j] = in[j * count + b];
    for (int n = 0; n < nz; ++n) {
      const double* row = matrix + n * nz;
      double re = 0, im = 0;
      for (int j = 0; j < nz; ++j) {
        re += row[j] * double(f[j].re);
        im += row[j] * double(f[j].im);
      }
      out[n * count + b] = C{real(re), real(im)};
    }
  }
};

// The cosine sums of the header as matrices: forward a_n = Σ_j (2/M) ε_n ε_j cos(π n j/M) f_j and
// inverse f_m = Σ_n cos(π n m/M) a_n, ε = 1/2 at the ends (index 0 and M), 1 inside.
std::vector<double> cosineMatrix(int nz, bool forward) {
  const int M = nz - 1;
  std::vector<double> A(std::size_t(nz) * nz);
  for (int n = 0; n < nz; ++n)
    for (int j = 0; j < nz; ++j) {
      const double c = std::cos(pi * double((n * j) % (2 * M)) / M);
      const double end = ((n == 0 || n == M) ? 0.5 : 1.0) * ((j == 0 || j == M) ? 0.5 : 1.0);
      A[std::size_t(n) * nz + j] = forward ? 2.0 / M * end * c : c;
    }
  return A;
}

}  // namespace

ChebyshevTransform::ChebyshevTransform(int nz, int count, const Stream& stream, ChebyshevAlgorithm algorithm)
    : nz_(nz), count_(count), stream_(&stream) {
  require(nz >= 2, "ChebyshevTransform: nz (Chebyshev nodes) must be at least 2, got ", nz);
  require(count >= 1, "ChebyshevTransform: count (series per block) must be at least 1, got ", count);
  require(algorithm != ChebyshevAlgorithm::direct || nz <= maxDirectChebyshevNodes,
          "ChebyshevTransform: the direct algorithm takes nz <= ", maxDirectChebyshevNodes, ", got nz = ", nz);
  algorithm_ = algorithm == ChebyshevAlgorithm::automatic
                   ? (nz <= maxDirectChebyshevNodes ? ChebyshevAlgorithm::direct : ChebyshevAlgorithm::fft)
                   : algorithm;
  if (algorithm_ == ChebyshevAlgorithm::direct) {
    forwardMatrix_.copyFromHost(cosineMatrix(nz, true));
    inverseMatrix_.copyFromHost(cosineMatrix(nz, false));
    return;
  }
  const int length = 2 * (nz - 1);
  plan_ = std::make_unique<FFTPlan<real>>(FFTDescription{FFTKind::C2C, {length}, count}, stream);
  extended_.resize(std::size_t(count) * length);
}
ChebyshevTransform::ChebyshevTransform(ChebyshevTransform&&) noexcept = default;
ChebyshevTransform& ChebyshevTransform::operator=(ChebyshevTransform&&) noexcept = default;
ChebyshevTransform::~ChebyshevTransform() = default;

void ChebyshevTransform::forward(const Complex<real>* in, Complex<real>* out, int blocks) {
  const int M = nz_ - 1;
  for (int q = 0; q < blocks; ++q) {
    const std::size_t offset = std::size_t(q) * nz_ * count_;
    if (algorithm_ == ChebyshevAlgorithm::direct) {
      parallelFor(count_, DirectTransform{in + offset, out + offset, forwardMatrix_.data(), count_, nz_}, *stream_);
      continue;
    }
    parallelFor(count_ * 2 * M, ExtendValues{in + offset, extended_.data(), count_, M}, *stream_);
    plan_->forward(extended_.data(), extended_.data());
    parallelFor(count_ * nz_, ScatterCoefficients{extended_.data(), out + offset, count_, M}, *stream_);
  }
}

void ChebyshevTransform::inverse(const Complex<real>* in, Complex<real>* out, int blocks) {
  const int M = nz_ - 1;
  for (int q = 0; q < blocks; ++q) {
    const std::size_t offset = std::size_t(q) * nz_ * count_;
    if (algorithm_ == ChebyshevAlgorithm::direct) {
      parallelFor(count_, DirectTransform{in + offset, out + offset, inverseMatrix_.data(), count_, nz_}, *stream_);
      continue;
    }
    parallelFor(count_ * 2 * M, ExtendCoefficients{in + offset, extended_.data(), count_, M}, *stream_);
    plan_->inverse(extended_.data(), extended_.data());
    parallelFor(count_ * nz_, ScatterValues{extended_.data(), out + offset, count_, M}, *stream_);
  }
}

}  // namespace stokesian
