// FFT plans: every kind (C2C, R2C, C2R), rank 1, 2 and 3, batched, float and double, odd and even,
// non-cubic sizes, against a naive O(N^2) DFT evaluated in long double from the definition in
// utils/FFT.h; round trips, preserved inputs, streams and misuse.
#include <gtest/gtest.h>

#include <algorithm>

#include <array>
#include <cmath>
#include <complex>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "utils/Buffer.h"
#include "utils/Error.h"
#include "utils/FFT.h"
#include "utils/Stream.h"

using namespace stokesian;

namespace {

using Exact = std::complex<long double>;

struct Shape {
  std::vector<int> sizes;  // {nx[, ny[, nz]]}, x fastest
  int batch;
};

// Odd and even lengths along every axis (x matters most: it is the halved axis of R2C/C2R).
const std::vector<Shape>& shapes() {
  static const std::vector<Shape> all = {
      {{9}, 4},    {{8}, 1},    {{16}, 3},      {{7}, 1},       {{8, 3}, 1},    {{8, 3}, 2},
      {{5, 7}, 3}, {{6, 4}, 1}, {{6, 5, 7}, 1}, {{4, 4, 4}, 1}, {{5, 3, 8}, 2}, {{7, 6, 5}, 1},
  };
  return all;
}

std::string describe(const Shape& s) {
  std::string text;
  for (std::size_t a = 0; a < s.sizes.size(); ++a) text += (a ? "x" : "") + std::to_string(s.sizes[a]);
  return text + " batch " + std::to_string(s.batch);
}

std::array<int, 3> extents(const Shape& s) {
  std::array<int, 3> n{1, 1, 1};
  for (std::size_t a = 0; a < s.sizes.size(); ++a) n[a] = s.sizes[a];
  return n;
}

int points(const Shape& s) {
  const auto n = extents(s);
  return n[0] * n[1] * n[2];
}

int halfPoints(const Shape& s) {
  const auto n = extents(s);
  return (n[0] / 2 + 1) * n[1] * n[2];
}

// The definition: out(k) = sum_x in(x) exp(sign 2 pi i sum_a k_a x_a / n_a), per batch, on the
// full grid. The phase is reduced modulo n_a first so that it stays exact in long double.
std::vector<Exact> naiveDFT(const std::vector<Exact>& in, const Shape& s, int sign) {
  const auto n = extents(s);
  const int np = points(s);
  const long double twoPi = 2 * std::acos(-1.0L);
  std::vector<Exact> out(in.size());
  for (int b = 0; b < s.batch; ++b)
    for (int kz = 0; kz < n[2]; ++kz)
      for (int ky = 0; ky < n[1]; ++ky)
        for (int kx = 0; kx < n[0]; ++kx) {
          Exact sum = 0;
          for (int z = 0; z < n[2]; ++z)
            for (int y = 0; y < n[1]; ++y)
              for (int x = 0; x < n[0]; ++x) {
                const long double turns = static_cast<long double>(kx * x % n[0]) / n[0] +
                                          static_cast<long double>(ky * y % n[1]) / n[1] +
                                          static_cast<long double>(kz * z % n[2]) / n[2];
                sum += in[b * np + x + n[0] * (y + n[1] * z)] * std::polar(1.0L, sign * twoPi * turns);
              }
          out[b * np + kx + n[0] * (ky + n[1] * kz)] = sum;
        }
  return out;
}

// The kx <= nx/2 half of a full spectrum, in the R2C layout.
std::vector<Exact> fullToHalf(const std::vector<Exact>& full, const Shape& s) {
  const auto n = extents(s);
  const int hx = n[0] / 2 + 1;
  std::vector<Exact> half(static_cast<std::size_t>(halfPoints(s)) * s.batch);
  for (int b = 0; b < s.batch; ++b)
    for (int kz = 0; kz < n[2]; ++kz)
      for (int ky = 0; ky < n[1]; ++ky)
        for (int kx = 0; kx < hx; ++kx)
          half[b * halfPoints(s) + kx + hx * (ky + n[1] * kz)] = full[b * points(s) + kx + n[0] * (ky + n[1] * kz)];
  return half;
}

// The full spectrum of a real field from its half: F(k) = conj(F(-k)) for kx > nx/2.
std::vector<Exact> halfToFull(const std::vector<Exact>& half, const Shape& s) {
  const auto n = extents(s);
  const int hx = n[0] / 2 + 1;
  std::vector<Exact> full(static_cast<std::size_t>(points(s)) * s.batch);
  for (int b = 0; b < s.batch; ++b)
    for (int kz = 0; kz < n[2]; ++kz)
      for (int ky = 0; ky < n[1]; ++ky)
        for (int kx = 0; kx < n[0]; ++kx) {
          const Exact value = kx < hx ? half[b * halfPoints(s) + kx + hx * (ky + n[1] * kz)]
                                      : std::conj(half[b * halfPoints(s) + (n[0] - kx) +
                                                       hx * ((n[1] - ky) % n[1] + n[1] * ((n[2] - kz) % n[2]))]);
          full[b * points(s) + kx + n[0] * (ky + n[1] * kz)] = value;
        }
  return full;
}

template <class T>
std::vector<Complex<T>> randomComplex(std::size_t count, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<T> u(-1, 1);
  std::vector<Complex<T>> v(count);
  for (auto& c : v) c = {u(gen), u(gen)};
  return v;
}

template <class T>
std::vector<T> randomReal(std::size_t count, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<T> u(-1, 1);
  std::vector<T> v(count);
  for (auto& x : v) x = u(gen);
  return v;
}

template <class T>
std::vector<Exact> exact(const std::vector<Complex<T>>& v) {
  std::vector<Exact> e(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) e[i] = {v[i].re, v[i].im};
  return e;
}
template <class T>
std::vector<Exact> exact(const std::vector<T>& v) {
  return std::vector<Exact>(v.begin(), v.end());
}

template <class T>
std::vector<Complex<T>> rounded(const std::vector<Exact>& e) {
  std::vector<Complex<T>> v(e.size());
  for (std::size_t i = 0; i < e.size(); ++i) v[i] = {static_cast<T>(e[i].real()), static_cast<T>(e[i].imag())};
  return v;
}

// |got - expected| / |expected| in the 2-norm over the whole (batched) array.
double relativeError(const std::vector<Exact>& got, const std::vector<Exact>& expected) {
  EXPECT_EQ(got.size(), expected.size());
  long double difference = 0, reference = 0;
  for (std::size_t i = 0; i < got.size() && i < expected.size(); ++i) {
    difference += std::norm(got[i] - expected[i]);
    reference += std::norm(expected[i]);
  }
  return static_cast<double>(std::sqrt(difference / reference));
}

std::vector<Exact> scaled(std::vector<Exact> v, long double factor) {
  for (auto& x : v) x *= factor;
  return v;
}

template <class T>
bool sameBits(const std::vector<Complex<T>>& a, const std::vector<Complex<T>>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].re != b[i].re || a[i].im != b[i].im) return false;
  return true;
}

template <class T>
constexpr double tolerance = std::is_same_v<T, float> ? 1e-5 : 1e-12;

}  // namespace

template <class T>
class FFT : public ::testing::Test {};
using Precisions = ::testing::Types<float, double>;
TYPED_TEST_SUITE(FFT, Precisions);

TYPED_TEST(FFT, C2CForwardAndInverseMatchTheNaiveDFTAndKeepTheirInput) {
  using T = TypeParam;
  unsigned seed = 1;
  for (const Shape& s : shapes()) {
    SCOPED_TRACE(describe(s));
    FFTPlan<T> plan({FFTKind::C2C, s.sizes, s.batch});
    const auto input = randomComplex<T>(plan.realSpaceSize(), seed++);
    DeviceBuffer<Complex<T>> in(input), out(plan.fourierSpaceSize());
    for (int sign : {-1, +1}) {
      SCOPED_TRACE(sign < 0 ? "forward" : "inverse");
      if (sign < 0)
        plan.forward(in.data(), out.data());
      else
        plan.inverse(in.data(), out.data());
      EXPECT_LT(relativeError(exact(out.toHost()), naiveDFT(exact(input), s, sign)), tolerance<T>);
      EXPECT_TRUE(sameBits(in.toHost(), input));
    }
  }
}

TYPED_TEST(FFT, C2CInPlaceMatchesTheNaiveDFT) {
  using T = TypeParam;
  unsigned seed = 100;
  for (const Shape& s : shapes()) {
    SCOPED_TRACE(describe(s));
    FFTPlan<T> plan({FFTKind::C2C, s.sizes, s.batch});
    for (int sign : {-1, +1}) {
      SCOPED_TRACE(sign < 0 ? "forward" : "inverse");
      const auto input = randomComplex<T>(plan.realSpaceSize(), seed++);
      DeviceBuffer<Complex<T>> data(input);
      if (sign < 0)
        plan.forward(data.data(), data.data());
      else
        plan.inverse(data.data(), data.data());
      EXPECT_LT(relativeError(exact(data.toHost()), naiveDFT(exact(input), s, sign)), tolerance<T>);
    }
  }
}

TYPED_TEST(FFT, R2CForwardMatchesTheNaiveDFTAndKeepsItsInput) {
  using T = TypeParam;
  unsigned seed = 200;
  for (const Shape& s : shapes()) {
    SCOPED_TRACE(describe(s));
    FFTPlan<T> plan({FFTKind::R2C, s.sizes, s.batch});
    const auto input = randomReal<T>(plan.realSpaceSize(), seed++);
    DeviceBuffer<T> in(input);
    DeviceBuffer<Complex<T>> out(plan.fourierSpaceSize());
    plan.forward(in.data(), out.data());
    EXPECT_LT(relativeError(exact(out.toHost()), fullToHalf(naiveDFT(exact(input), s, -1), s)), tolerance<T>);
    EXPECT_EQ(in.toHost(), input);
  }
}

TYPED_TEST(FFT, C2RInverseMatchesTheNaiveDFTAndKeepsItsInput) {
  using T = TypeParam;
  unsigned seed = 300;
  for (const Shape& s : shapes()) {
    SCOPED_TRACE(describe(s));
    FFTPlan<T> plan({FFTKind::C2R, s.sizes, s.batch});
    // A Hermitian half spectrum: that of a random real field.
    const auto field = randomReal<T>(plan.realSpaceSize(), seed++);
    const auto spectrum = rounded<T>(fullToHalf(naiveDFT(exact(field), s, -1), s));
    DeviceBuffer<Complex<T>> in(spectrum);
    DeviceBuffer<T> out(plan.realSpaceSize());
    plan.inverse(in.data(), out.data());
    std::vector<Exact> expected = naiveDFT(halfToFull(exact(spectrum), s), s, +1);
    for (auto& e : expected) e = e.real();
    EXPECT_LT(relativeError(exact(out.toHost()), expected), tolerance<T>);
    EXPECT_TRUE(sameBits(in.toHost(), spectrum));
  }
}

TYPED_TEST(FFT, ForwardThenInverseMultipliesByTheNumberOfPoints) {
  using T = TypeParam;
  unsigned seed = 400;
  for (const Shape& s : shapes()) {
    SCOPED_TRACE(describe(s));
    {
      FFTPlan<T> plan({FFTKind::C2C, s.sizes, s.batch});
      const auto input = randomComplex<T>(plan.realSpaceSize(), seed++);
      DeviceBuffer<Complex<T>> data(input), spectrum(plan.fourierSpaceSize());
      plan.forward(data.data(), spectrum.data());
      plan.inverse(spectrum.data(), data.data());
      EXPECT_LT(relativeError(exact(data.toHost()), scaled(exact(input), plan.points())), tolerance<T>);
    }
    {
      FFTPlan<T> forward({FFTKind::R2C, s.sizes, s.batch});
      FFTPlan<T> inverse({FFTKind::C2R, s.sizes, s.batch});
      EXPECT_EQ(forward.points(), static_cast<std::size_t>(points(s)));
      const auto input = randomReal<T>(forward.realSpaceSize(), seed++);
      DeviceBuffer<T> data(input);
      DeviceBuffer<Complex<T>> spectrum(forward.fourierSpaceSize());
      forward.forward(data.data(), spectrum.data());
      inverse.inverse(spectrum.data(), data.data());
      EXPECT_LT(relativeError(exact(data.toHost()), scaled(exact(input), forward.points())), tolerance<T>);
    }
  }
}

// Real arrays one element off their complex alignment (component c of an odd-sized grid at
// base + c·n, as the DP-Stokes solver passes them): R2C reads and C2R writes them as it does
// aligned ones (cuFFT alone rejects them with CUFFT_INVALID_VALUE).
TYPED_TEST(FFT, RealArraysOffTheComplexAlignmentTransformAsAlignedOnes) {
  using T = TypeParam;
  const std::vector<int> sizes{5, 7, 3};
  FFTPlan<T> forward({FFTKind::R2C, sizes, 1}), inverse({FFTKind::C2R, sizes, 1});
  const std::size_t n = forward.realSpaceSize();
  const auto input = randomReal<T>(n, 900);
  std::vector<T> shifted(n + 1, T(0));
  std::copy(input.begin(), input.end(), shifted.begin() + 1);
  DeviceBuffer<T> aligned(input), offset(shifted);
  DeviceBuffer<Complex<T>> spectrum(forward.fourierSpaceSize()), spectrumOfOffset(forward.fourierSpaceSize());
  forward.forward(aligned.data(), spectrum.data());
  forward.forward(offset.data() + 1, spectrumOfOffset.data());
  EXPECT_LT(relativeError(exact(spectrumOfOffset.toHost()), exact(spectrum.toHost())), tolerance<T>);
  inverse.inverse(spectrum.data(), offset.data() + 1);
  const std::vector<T> back = offset.toHost();
  EXPECT_EQ(back[0], T(0));  // the element before the array is untouched
  EXPECT_LT(relativeError(exact(std::vector<T>(back.begin() + 1, back.end())), scaled(exact(input), forward.points())),
            tolerance<T>);
}

// A batch run as several executions (maxBatchPerExecution: 4 runs 6 as two of 3, 2 as three of 2, 1 as
// six of 1; the int-range split of large batches takes the same path) matches the naive DFT, and a
// negative cap is rejected by name.
TYPED_TEST(FFT, BatchesSplitIntoSeveralExecutionsMatchTheNaiveDFT) {
  using T = TypeParam;
  const Shape s{{6, 5, 3}, 6};
  unsigned seed = 700;
  for (int cap : {4, 2, 1}) {
    SCOPED_TRACE("maxBatchPerExecution " + std::to_string(cap));
    FFTDescription c2c{FFTKind::C2C, s.sizes, s.batch}, r2c{FFTKind::R2C, s.sizes, s.batch},
        c2r{FFTKind::C2R, s.sizes, s.batch};
    c2c.maxBatchPerExecution = r2c.maxBatchPerExecution = c2r.maxBatchPerExecution = cap;
    {
      FFTPlan<T> plan(c2c);
      const auto input = randomComplex<T>(plan.realSpaceSize(), seed++);
      DeviceBuffer<Complex<T>> in(input), out(plan.fourierSpaceSize());
      plan.forward(in.data(), out.data());
      EXPECT_LT(relativeError(exact(out.toHost()), naiveDFT(exact(input), s, -1)), tolerance<T>);
      plan.inverse(in.data(), in.data());  // in place
      EXPECT_LT(relativeError(exact(in.toHost()), naiveDFT(exact(input), s, +1)), tolerance<T>);
    }
    FFTPlan<T> forward(r2c), inverse(c2r);
    const auto field = randomReal<T>(forward.realSpaceSize(), seed++);
    DeviceBuffer<T> in(field), back(forward.realSpaceSize());
    DeviceBuffer<Complex<T>> spectrum(forward.fourierSpaceSize());
    forward.forward(in.data(), spectrum.data());
    EXPECT_LT(relativeError(exact(spectrum.toHost()), fullToHalf(naiveDFT(exact(field), s, -1), s)), tolerance<T>);
    inverse.inverse(spectrum.data(), back.data());
    EXPECT_LT(relativeError(exact(back.toHost()), scaled(exact(field), forward.points())), tolerance<T>);
  }
  FFTDescription bad{FFTKind::C2C, s.sizes, s.batch};
  bad.maxBatchPerExecution = -1;
  try {
    FFTPlan<T> plan(bad);
    FAIL() << "maxBatchPerExecution = -1 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("maxBatchPerExecution = -1"), std::string::npos) << e.what();
  }
}

TYPED_TEST(FFT, RunsOnTheStreamItWasGivenAndSurvivesAMove) {
  using T = TypeParam;
  const Shape s{{6, 5, 7}, 2};
  Stream stream = Stream::create();
  FFTPlan<T> created({FFTKind::R2C, s.sizes, s.batch}, stream);
  FFTPlan<T> plan = std::move(created);
  const auto input = randomReal<T>(plan.realSpaceSize(), 500);
  DeviceBuffer<T> in(input);
  DeviceBuffer<Complex<T>> out(plan.fourierSpaceSize());
  plan.forward(in.data(), out.data());
  stream.synchronize();
  EXPECT_LT(relativeError(exact(out.toHost()), fullToHalf(naiveDFT(exact(input), s, -1), s)), tolerance<T>);
}

TYPED_TEST(FFT, PlansCanBeCreatedAndUsedFromSeveralThreadsAtOnce) {
  using T = TypeParam;
  const Shape s{{6, 5, 7}, 1};
  const auto input = randomReal<T>(points(s), 600);
  const auto expected = fullToHalf(naiveDFT(exact(input), s, -1), s);
  std::vector<double> errors(8);
  std::vector<std::thread> threads;
  for (std::size_t t = 0; t < errors.size(); ++t)
    threads.emplace_back([&, t] {
      FFTPlan<T> plan({FFTKind::R2C, s.sizes, s.batch});
      DeviceBuffer<T> in(input);
      DeviceBuffer<Complex<T>> out(plan.fourierSpaceSize());
      plan.forward(in.data(), out.data());
      errors[t] = relativeError(exact(out.toHost()), expected);
    });
  for (auto& thread : threads) thread.join();
  for (double e : errors) EXPECT_LT(e, tolerance<T>);
}

TYPED_TEST(FFT, ReportsItsShapeAndArraySizes) {
  using T = TypeParam;
  const FFTPlan<T> r2c({FFTKind::R2C, {6, 5, 7}, 2});
  EXPECT_EQ(r2c.kind(), FFTKind::R2C);
  EXPECT_EQ(r2c.rank(), 3);
  EXPECT_EQ(r2c.sizes(), (std::vector<int>{6, 5, 7}));
  EXPECT_EQ(r2c.batch(), 2);
  EXPECT_EQ(r2c.points(), 210u);
  EXPECT_EQ(r2c.realSpaceSize(), 420u);
  EXPECT_EQ(r2c.fourierSpaceSize(), 4u * 5 * 7 * 2);
  const FFTPlan<T> c2r({FFTKind::C2R, {9}, 4});
  EXPECT_EQ(c2r.realSpaceSize(), 36u);
  EXPECT_EQ(c2r.fourierSpaceSize(), 5u * 4);
  const FFTPlan<T> c2c({FFTKind::C2C, {8, 3}, 3});
  EXPECT_EQ(c2c.realSpaceSize(), 72u);
  EXPECT_EQ(c2c.fourierSpaceSize(), 72u);
}

TYPED_TEST(FFT, RejectsBadDescriptionsAndCallsOfTheWrongKind) {
  using T = TypeParam;
  EXPECT_THROW(FFTPlan<T>({FFTKind::C2C, {}, 1}), InvalidArgument);
  EXPECT_THROW(FFTPlan<T>({FFTKind::C2C, {2, 2, 2, 2}, 1}), InvalidArgument);
  EXPECT_THROW(FFTPlan<T>({FFTKind::R2C, {8, 0}, 1}), InvalidArgument);
  EXPECT_THROW(FFTPlan<T>({FFTKind::C2R, {8}, 0}), InvalidArgument);
  EXPECT_THROW(FFTPlan<T>({FFTKind::C2C, {1 << 12, 1 << 12, 1 << 8}, 1}), InvalidArgument);

  FFTPlan<T> r2c({FFTKind::R2C, {8}, 1});
  FFTPlan<T> c2c({FFTKind::C2C, {8}, 1});
  DeviceBuffer<T> real(8);
  DeviceBuffer<Complex<T>> complex(8);
  EXPECT_THROW(r2c.forward(complex.data(), complex.data()), InvalidArgument);
  EXPECT_THROW(r2c.inverse(complex.data(), real.data()), InvalidArgument);
  EXPECT_THROW(c2c.forward(real.data(), complex.data()), InvalidArgument);
  EXPECT_THROW(r2c.forward(real.data(), reinterpret_cast<Complex<T>*>(real.data())), InvalidArgument);
  try {
    c2c.inverse(complex.data(), real.data());
    FAIL() << "C2R call accepted by a C2C plan";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("needs a C2R plan; this one is C2C"), std::string::npos) << e.what();
  }
}

TEST(Complex, ArithmeticFollowsTheComplexNumbers) {
  const Complex<double> a{1, 2}, b{-3, 0.5};
  const Complex<double> sum = a + b, difference = a - b, product = a * b, scaled = 2.0 * a, conjugate = conj(a);
  EXPECT_DOUBLE_EQ(sum.re, -2);
  EXPECT_DOUBLE_EQ(sum.im, 2.5);
  EXPECT_DOUBLE_EQ(difference.re, 4);
  EXPECT_DOUBLE_EQ(difference.im, 1.5);
  EXPECT_DOUBLE_EQ(product.re, -4);  // (1 + 2i)(-3 + i/2) = -3 - 1 + (1/2 - 6) i
  EXPECT_DOUBLE_EQ(product.im, -5.5);
  EXPECT_DOUBLE_EQ(scaled.re, 2);
  EXPECT_DOUBLE_EQ(scaled.im, 4);
  EXPECT_DOUBLE_EQ(conjugate.im, -2);
}
