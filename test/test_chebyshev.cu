// Chebyshev grid and series (utils/Chebyshev.h): nodes; the batched FFT-based transform against the
// DCT-I evaluated from its definition in long double, round trips, several blocks, in place;
// derivative, antiderivative, endpoint values and slopes, Clenshaw evaluation against analytic
// functions; bad sizes.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "utils/Buffer.h"
#include "utils/Chebyshev.h"
#include "utils/Error.h"

using namespace stokesian;

namespace {

constexpr bool inDouble = std::is_same_v<real, double>;
constexpr double roundoff = inDouble ? 1e-13 : 2e-6;
using C = Complex<real>;

// a_n = (2/M) Σ'' f_j cos(π n j / M), halved for n = 0, M (Σ'': first and last terms halved).
std::vector<std::complex<long double>> naiveCoefficients(const std::vector<std::complex<long double>>& f) {
  const int N = int(f.size()), M = N - 1;
  const long double PI = std::acos(-1.0L);
  std::vector<std::complex<long double>> a(N);
  for (int n = 0; n < N; ++n) {
    std::complex<long double> s = 0;
    for (int j = 0; j < N; ++j) s += ((j == 0 || j == M) ? 0.5L : 1.0L) * f[j] * std::cos(PI * ((n * j) % (2 * M)) / M);
    a[n] = s * (2.0L / M) * ((n == 0 || n == M) ? 0.5L : 1.0L);
  }
  return a;
}

TEST(Chebyshev, NodesIncludeBothEndsTopFirst) {
  EXPECT_DOUBLE_EQ(chebyshevNode(0, 9, 2.5), 2.5);
  EXPECT_DOUBLE_EQ(chebyshevNode(8, 9, 2.5), 0.0);
  EXPECT_NEAR(chebyshevNode(4, 9, 2.5), 1.25, 1e-15);
  for (int j = 1; j < 9; ++j) EXPECT_LT(chebyshevNode(j, 9, 2.5), chebyshevNode(j - 1, 9, 2.5));
}

// Both algorithms (and the automatic choice, which takes each on one side of the threshold).
TEST(Chebyshev, TransformMatchesDefinitionRoundTripsAndWorksInPlace) {
  for (ChebyshevAlgorithm algorithm : {ChebyshevAlgorithm::fft, ChebyshevAlgorithm::direct, ChebyshevAlgorithm::automatic})
  for (int nz : {2, 3, 8, 19, 26, 33, 64, 70}) {
    if (algorithm == ChebyshevAlgorithm::direct && nz > maxDirectChebyshevNodes) continue;
    SCOPED_TRACE(algorithm == ChebyshevAlgorithm::fft ? "fft" : algorithm == ChebyshevAlgorithm::direct ? "direct" : "automatic");
    const int count = 7, blocks = 2;
    std::mt19937 gen(nz);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<C> values(std::size_t(blocks) * nz * count);
    for (auto& v : values) v = {real(u(gen)), real(u(gen))};
    DeviceBuffer<C> in(values), out(values.size());
    ChebyshevTransform t(nz, count, Stream::null(), algorithm);
    if (algorithm == ChebyshevAlgorithm::automatic)
      EXPECT_EQ(t.algorithm(), nz <= maxDirectChebyshevNodes ? ChebyshevAlgorithm::direct : ChebyshevAlgorithm::fft);
    t.forward(in.data(), out.data(), blocks);
    const auto coefficients = out.toHost();
    double worst = 0;
    for (int q = 0; q < blocks; ++q)
      for (int b = 0; b < count; ++b) {
        std::vector<std::complex<long double>> f(nz);
        for (int j = 0; j < nz; ++j) {
          const C v = values[(q * nz + j) * count + b];
          f[j] = {v.re, v.im};
        }
        const auto a = naiveCoefficients(f);
        for (int n = 0; n < nz; ++n) {
          const C got = coefficients[(q * nz + n) * count + b];
          worst = std::max(worst, double(std::abs(std::complex<long double>(got.re, got.im) - a[n])));
        }
      }
    EXPECT_LT(worst, 20 * roundoff) << "nz " << nz;
    // inverse of the forward, in place
    t.inverse(out.data(), out.data(), blocks);
    const auto back = out.toHost();
    double err = 0;
    for (std::size_t i = 0; i < values.size(); ++i)
      err = std::max(err, std::hypot(double(back[i].re - values[i].re), double(back[i].im - values[i].im)));
    EXPECT_LT(err, 20 * roundoff) << "nz " << nz;
  }
}

// f(z) = e^{z} (cos 3z + i sin z) on [0, H]: its series, derivative, integral, ends.
std::complex<double> f(double z) { return std::exp(z) * std::complex<double>(std::cos(3 * z), std::sin(z)); }
std::complex<double> df(double z) {
  return std::exp(z) * std::complex<double>(std::cos(3 * z) - 3 * std::sin(3 * z), std::sin(z) + std::cos(z));
}
// ∫₀^z: ∫ e^z cos 3z = e^z (cos 3z + 3 sin 3z)/10, ∫ e^z sin z = e^z (sin z − cos z)/2.
std::complex<double> F(double z) {
  const auto prim = [](double t) {
    return std::complex<double>(std::exp(t) * (std::cos(3 * t) + 3 * std::sin(3 * t)) / 10,
                                std::exp(t) * (std::sin(t) - std::cos(t)) / 2);
  };
  return prim(z) - prim(0);
}

TEST(Chebyshev, SeriesOperationsAreSpectrallyAccurate) {
  const double H = 2.0;
  const int nz = 40;
  std::vector<C> values(nz);
  for (int j = 0; j < nz; ++j) {
    const auto v = f(chebyshevNode(j, nz, H));
    values[j] = {real(v.real()), real(v.imag())};
  }
  DeviceBuffer<C> buffer(values);
  ChebyshevTransform t(nz, 1);
  t.forward(buffer.data(), buffer.data());
  const auto a = buffer.toHost();
  std::vector<C> d(nz), I(nz);
  chebyshevDerivative(a.data(), 1, nz, d.data(), 1, real(2 / H));
  chebyshevIntegral(a.data(), 1, nz, I.data(), 1, real(H / 2));
  const double tol = inDouble ? 1e-11 : 2e-4;  // relative to |f| ~ e^2 (float: the derivative loses digits)
  const auto close = [&](C got, std::complex<double> want, double scale) {
    return std::abs(std::complex<double>(got.re, got.im) - want) / scale;
  };
  double worst = 0;
  for (double z : {0.0, 0.3, 1.1, 1.7, 2.0}) {
    const real s = real(2 * z / H - 1);
    worst = std::max(worst, close(chebyshevEvaluate(a.data(), 1, nz, s), f(z), 8));
    worst = std::max(worst, close(chebyshevEvaluate(d.data(), 1, nz, s), df(z), 30));
    worst = std::max(worst, close(chebyshevEvaluate(I.data(), 1, nz, s), F(z), 8));
  }
  worst = std::max(worst, close(chebyshevTop(a.data(), 1, nz), f(H), 8));
  worst = std::max(worst, close(chebyshevBottom(a.data(), 1, nz), f(0), 8));
  worst = std::max(worst, close(chebyshevSlopeTop(a.data(), 1, nz, real(2 / H)), df(H), 30));
  worst = std::max(worst, close(chebyshevSlopeBottom(a.data(), 1, nz, real(2 / H)), df(0), 30));
  worst = std::max(worst, close(chebyshevBottom(I.data(), 1, nz), 0, 8));
  EXPECT_LT(worst, tol);
  // strided and in place give the same as out of place
  std::vector<C> strided(2 * nz);
  for (int n = 0; n < nz; ++n) strided[2 * n] = a[n];
  chebyshevDerivative(strided.data(), 2, nz, strided.data(), 2, real(2 / H));
  for (int n = 0; n < nz; ++n) EXPECT_NEAR(strided[2 * n].re, d[n].re, 1e-6 * (1 + std::abs(d[n].re)));
  for (int n = 0; n < nz; ++n) strided[2 * n] = a[n];
  chebyshevIntegral(strided.data(), 2, nz, strided.data(), 2, real(H / 2));
  for (int n = 0; n < nz; ++n) EXPECT_NEAR(strided[2 * n].im, I[n].im, 1e-6 * (1 + std::abs(I[n].im)));
}

TEST(Chebyshev, BadSizesNameTheValue) {
  try {
    ChebyshevTransform t(1, 4);
    FAIL() << "nz = 1 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("got 1"), std::string::npos) << e.what();
  }
  try {
    ChebyshevTransform t(5, 0);
    FAIL() << "count = 0 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("count"), std::string::npos) << e.what();
  }
  try {
    ChebyshevTransform t(maxDirectChebyshevNodes + 1, 4, Stream::null(), ChebyshevAlgorithm::direct);
    FAIL() << "direct with nz = " << maxDirectChebyshevNodes + 1 << " accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("got nz = 65"), std::string::npos) << e.what();
  }
}

}  // namespace
