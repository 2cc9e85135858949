// The backend layer: parallelFor (utils/Launch.h), atomicAddTo (utils/Atomic.h), the parallel
// primitives (utils/Algorithms.h), DeviceBuffer (utils/Buffer.h), Stream and the error reporting
// (utils/Error.h). The same tests run the CUDA path on a GPU build and the OpenMP path on the CPU.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "utils/Algorithms.h"
#include "utils/Atomic.h"
#include "utils/Buffer.h"
#include "utils/Error.h"
#include "utils/Launch.h"
#include "utils/Stream.h"
#include "utils/Vector.h"

#if STOKESIAN_BACKEND_CUDA
#include "utils/CudaCheck.h"
#endif

using namespace stokesian;

namespace {

// Device work lives in free functions: nvcc's extended lambdas may not be defined in TEST bodies
// (private member functions).

// hits[i + guard] counts the calls body(i); `guard` cells either side catch writes out of range.
std::vector<int> countVisits(int n, int guard, const Stream& stream = {}) {
  DeviceBuffer<int> hits(std::size_t(n) + 2 * guard);
  hits.fillZero(stream);
  int* h = hits.data() + guard;
  parallelFor(n, SK_LAMBDA(int i) { atomicAddTo(h + i, 1); }, stream);
  stream.synchronize();
  return hits.toHost();
}

// Thread i adds value(i) to totals[i % slots].
template <class T>
std::vector<T> atomicTotals(int threads, int slots, T unit) {
  DeviceBuffer<T> totals(slots);
  totals.fillZero();
  T* t = totals.data();
  parallelFor(threads, SK_LAMBDA(int i) { atomicAddTo(t + i % slots, T((i % 13) - 6) * unit); });
  synchronizeDevice();
  return totals.toHost();
}

template <class T>
T minOnBackend(const DeviceBuffer<T>& values, const Stream& stream = {}) {
  const T* v = values.data();
  return algorithms::transformReduce(
      int(values.size()), SK_LAMBDA(int i) { return v[i]; }, T(1e30),
      SK_LAMBDA(T a, T b) { return a < b ? a : b; }, stream);
}

template <class T>
T maxOnBackend(const DeviceBuffer<T>& values, const Stream& stream = {}) {
  const T* v = values.data();
  return algorithms::transformReduce(
      int(values.size()), SK_LAMBDA(int i) { return v[i]; }, T(-1e30),
      SK_LAMBDA(T a, T b) { return a > b ? a : b; }, stream);
}

// The sum of squares of i over [0, n) as a transform-reduce (op sees only the index).
long long sumOfSquares(int n) {
  return algorithms::transformReduce(
      n, SK_LAMBDA(int i) { return (long long)i * i; }, 0LL, SK_LAMBDA(long long a, long long b) { return a + b; });
}

// a[i] = i, then b[i] = 2 a[i] + 1, both queued on `stream`.
void twoDependentKernels(DeviceBuffer<int>& a, DeviceBuffer<int>& b, const Stream& stream) {
  int* pa = a.data();
  int* pb = b.data();
  parallelFor(int(a.size()), SK_LAMBDA(int i) { pa[i] = i; }, stream);
  parallelFor(int(b.size()), SK_LAMBDA(int i) { pb[i] = 2 * pa[i] + 1; }, stream);
}

void fillWith(DeviceBuffer<int>& a, int value, const Stream& stream = {}) {
  int* p = a.data();
  parallelFor(int(a.size()), SK_LAMBDA(int i) { p[i] = value; }, stream);
}

std::vector<float> randomFloats(int n, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> u(-100, 100);
  std::vector<float> v(n);
  for (float& x : v) x = u(gen);
  return v;
}

std::string messageOf(const std::exception& e) { return e.what(); }

// A launch, a copy and a Thrust/CUB algorithm, none of which may throw.
void expectBackendStillUsable() {
  try {
    const std::vector<int> hits = countVisits(1000, 1);
    EXPECT_EQ(std::count(hits.begin() + 1, hits.end() - 1, 1), 1000);
    const DeviceBuffer<int> ones(std::vector<int>(5000, 1));
    EXPECT_EQ(algorithms::sum(ones.data(), 5000), 5000);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "work after a caught backend error failed: " << e.what();
  }
}

bool contains(const std::string& text, const std::string& piece) { return text.find(piece) != std::string::npos; }

}  // namespace

// ------------------------------------------------------------------------------------------------
// parallelFor

TEST(ParallelFor, CallsTheBodyExactlyOnceForEveryIndex) {
  constexpr int guard = 64;
  for (int n : {0, 1, 255, 256, 257, 1000, 1000000 + 7}) {
    const std::vector<int> hits = countVisits(n, guard);
    int wrong = 0;
    for (int i = 0; i < n; ++i) wrong += hits[i + guard] != 1;
    EXPECT_EQ(wrong, 0) << "n = " << n << ": indices not visited exactly once";
    for (int g = 0; g < guard; ++g) {
      EXPECT_EQ(hits[g], 0) << "n = " << n << ": write below index 0";
      EXPECT_EQ(hits[guard + n + g], 0) << "n = " << n << ": write at or beyond n";
    }
  }
}

TEST(ParallelFor, RunsOnAnOwnedStream) {
  const Stream stream = Stream::create();
  const std::vector<int> hits = countVisits(100003, 1, stream);
  EXPECT_EQ(std::count(hits.begin() + 1, hits.end() - 1, 1), 100003);
}

// ------------------------------------------------------------------------------------------------
// atomicAddTo: 2^20 threads onto 7 addresses. The addends are small integer multiples of a power of
// two, so every partial sum is exactly representable (|sum| < 2^20 * 6 units, well inside 2^24 units
// for float) and the total is the same in any order: it must equal the host's exactly.

TEST(AtomicAddTo, ManyThreadsOnFewAddressesGiveTheExactSumInFloatAndDouble) {
  const int threads = 1 << 20, slots = 7;
  const float unitF = 0.25f;
  const double unitD = std::ldexp(1.0, -20);
  std::vector<long long> exact(slots, 0);
  for (int i = 0; i < threads; ++i) exact[i % slots] += (i % 13) - 6;
  const std::vector<float> f = atomicTotals(threads, slots, unitF);
  const std::vector<double> d = atomicTotals(threads, slots, unitD);
  for (int s = 0; s < slots; ++s) {
    EXPECT_EQ(f[s], float(exact[s]) * unitF) << "float slot " << s;
    EXPECT_EQ(d[s], double(exact[s]) * unitD) << "double slot " << s;
    EXPECT_NE(exact[s], 0);  // the check is not vacuous
  }
}

// ------------------------------------------------------------------------------------------------
// Algorithms against std:: references.

TEST(Algorithms, SumMatchesTheHost) {
  // Integers (exact) and floats holding integers (exact, any order, sums < 2^24).
  std::vector<long long> big(300001);
  std::iota(big.begin(), big.end(), -150000LL);
  for (long long& v : big) v *= 977;
  const DeviceBuffer<long long> bigD(big);
  EXPECT_EQ(algorithms::sum(bigD.data(), int(big.size())), std::accumulate(big.begin(), big.end(), 0LL));

  std::vector<float> small(100000);
  for (int i = 0; i < int(small.size()); ++i) small[i] = float(i % 17) - 8;
  const DeviceBuffer<float> smallD(small);
  EXPECT_EQ(algorithms::sum(smallD.data(), int(small.size())), std::accumulate(small.begin(), small.end(), 0.0f));

  // Random doubles: only rounding differs with the order, by at most ~ n eps |sum| = 3e-11 |sum|.
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> r(123457);
  for (double& x : r) x = u(gen);
  const DeviceBuffer<double> rD(r);
  const double want = std::accumulate(r.begin(), r.end(), 0.0);
  EXPECT_NEAR(algorithms::sum(rD.data(), int(r.size())), want, 1e-10 * want);

  const DeviceBuffer<double> empty;
  EXPECT_EQ(algorithms::sum(empty.data(), 0), 0.0);
}

TEST(Algorithms, TransformReduceFindsMinimumAndMaximum) {
  for (int n : {1, 2, 1000, 654321}) {
    const std::vector<float> v = randomFloats(n, unsigned(n));
    const DeviceBuffer<float> d(v);
    EXPECT_EQ(minOnBackend(d), *std::min_element(v.begin(), v.end())) << "n = " << n;
    EXPECT_EQ(maxOnBackend(d), *std::max_element(v.begin(), v.end())) << "n = " << n;
  }
  const DeviceBuffer<float> empty;
  EXPECT_EQ(minOnBackend(empty), 1e30f) << "an empty range reduces to the initial value";
  long long exact = 0;
  for (long long i = 0; i < 100000; ++i) exact += i * i;
  EXPECT_EQ(sumOfSquares(100000), exact);
}

TEST(Algorithms, ExclusiveScanMatchesTheHost) {
  for (int n : {0, 1, 2, 1000, 500001}) {
    std::vector<int> in(n);
    std::mt19937 gen(n);
    for (int& x : in) x = int(gen() % 100) - 20;
    std::vector<int> want(n);
    std::exclusive_scan(in.begin(), in.end(), want.begin(), 0);
    const DeviceBuffer<int> inD(in);
    DeviceBuffer<int> outD(n);
    algorithms::exclusiveScan(inD.data(), outD.data(), n);
    EXPECT_EQ(outD.toHost(), want) << "n = " << n;
  }
}

TEST(Algorithms, SortMatchesStdSort) {
  for (int n : {0, 1, 2, 1000, 300007}) {
    std::vector<std::uint32_t> keys(n);
    std::mt19937 gen(n + 1);
    for (auto& k : keys) k = std::uint32_t(gen());
    DeviceBuffer<std::uint32_t> d(keys);
    algorithms::sort(d.data(), n);
    std::sort(keys.begin(), keys.end());
    EXPECT_EQ(d.toHost(), keys) << "n = " << n;
  }
  std::vector<float> f = randomFloats(100000, 9);
  DeviceBuffer<float> fd(f);
  algorithms::sort(fd.data(), int(f.size()));
  std::sort(f.begin(), f.end());
  EXPECT_EQ(fd.toHost(), f);
}

TEST(Algorithms, SortByKeyIsStable) {
  // Few distinct keys, values = original position: a stable sort keeps equal keys in input order.
  for (int n : {1, 1000, 400003}) {
    std::vector<std::uint32_t> keys(n);
    std::vector<int> values(n);
    std::mt19937 gen(n + 2);
    for (int i = 0; i < n; ++i) {
      keys[i] = std::uint32_t(gen() % 10) * 0x1000u;
      values[i] = i;
    }
    DeviceBuffer<std::uint32_t> kd(keys);
    DeviceBuffer<int> vd(values);
    algorithms::sortByKey(kd.data(), vd.data(), n);
    std::stable_sort(values.begin(), values.end(), [&](int a, int b) { return keys[a] < keys[b]; });
    std::vector<std::uint32_t> sortedKeys(n);
    for (int i = 0; i < n; ++i) sortedKeys[i] = keys[values[i]];
    EXPECT_EQ(kd.toHost(), sortedKeys) << "n = " << n;
    EXPECT_EQ(vd.toHost(), values) << "n = " << n << ": not stable";
  }
}

TEST(Algorithms, GatherAndIotaMatchTheHost) {
  const int n = 200001, m = 150000;
  const std::vector<float> in = randomFloats(n, 11);
  std::vector<int> map(m);
  std::mt19937 gen(12);
  for (int& k : map) k = int(gen() % n);  // with repeats
  const DeviceBuffer<float> inD(in);
  const DeviceBuffer<int> mapD(map);
  DeviceBuffer<float> outD(m);
  algorithms::gather(mapD.data(), m, inD.data(), outD.data());
  std::vector<float> want(m);
  for (int i = 0; i < m; ++i) want[i] = in[map[i]];
  EXPECT_EQ(outD.toHost(), want);

  DeviceBuffer<int> seq(n);
  algorithms::iota(seq.data(), n);
  std::vector<int> iota(n);
  std::iota(iota.begin(), iota.end(), 0);
  EXPECT_EQ(seq.toHost(), iota);
}

TEST(Algorithms, RunInOrderOnAnOwnedStream) {
  const Stream stream = Stream::create();
  const int n = 40000;  // n^2 fits an int
  DeviceBuffer<int> a(n), b(n);
  twoDependentKernels(a, b, stream);
  DeviceBuffer<int> scanned(n);
  algorithms::exclusiveScan(b.data(), scanned.data(), n, stream);
  const int total = algorithms::sum(b.data(), n, stream);  // returns to the host: synchronizes
  EXPECT_EQ(total, n * n);                                  // sum of 2i + 1 over [0, n)
  stream.synchronize();
  const std::vector<int> s = scanned.toHost();
  for (int i : {0, 1, 2, 999, n - 1}) EXPECT_EQ(s[i], i * i);  // sum of 2k + 1 over [0, i)
}

// ------------------------------------------------------------------------------------------------
// DeviceBuffer

TEST(DeviceBuffer, RoundTripsThroughTheBackendBitForBit) {
  std::vector<Real3> host(100003);
  std::mt19937 gen(3);
  std::uniform_real_distribution<real> u(-1e3, 1e3);
  for (Real3& r : host) r = {u(gen), u(gen), u(gen)};
  host[7] = {real(-0.0), std::numeric_limits<real>::denorm_min(), std::numeric_limits<real>::infinity()};
  const DeviceBuffer<Real3> d(host);
  EXPECT_EQ(d.size(), host.size());
  EXPECT_EQ(d.bytes(), host.size() * sizeof(Real3));
  EXPECT_FALSE(d.empty());
  const std::vector<Real3> back = d.toHost();
  ASSERT_EQ(back.size(), host.size());
  EXPECT_EQ(std::memcmp(back.data(), host.data(), d.bytes()), 0);

  // copyFromHost resizes; copyFrom copies on the device.
  DeviceBuffer<Real3> e(5);
  e.copyFromHost(host);
  DeviceBuffer<Real3> f;
  f.copyFrom(e);
  const std::vector<Real3> viaCopy = f.toHost();
  EXPECT_EQ(std::memcmp(viaCopy.data(), host.data(), d.bytes()), 0);

  std::vector<int> ints{1, -2, 3};
  EXPECT_EQ(DeviceBuffer<int>(ints).toHost(), ints);
}

TEST(DeviceBuffer, EmptyBuffersAreValid) {
  DeviceBuffer<int> a;
  EXPECT_TRUE(a.empty());
  EXPECT_EQ(a.size(), 0u);
  EXPECT_EQ(a.data(), nullptr);
  EXPECT_TRUE(a.toHost().empty());
  a.fillZero();
  a.copyFromHost({});
  EXPECT_TRUE(a.empty());
  DeviceBuffer<int> b(0);
  EXPECT_TRUE(b.empty());
  b.copyFrom(a);
  EXPECT_TRUE(b.empty());
}

TEST(DeviceBuffer, MoveTransfersOwnership) {
  const std::vector<int> values{4, 5, 6, 7};
  DeviceBuffer<int> a(values);
  const int* storage = a.data();
  DeviceBuffer<int> b(std::move(a));
  EXPECT_EQ(b.data(), storage);
  EXPECT_EQ(b.toHost(), values);
  EXPECT_TRUE(a.empty());  // NOLINT(bugprone-use-after-move): a moved-from buffer is empty
  EXPECT_EQ(a.data(), nullptr);

  DeviceBuffer<int> c(std::vector<int>{1, 2});
  c = std::move(b);
  EXPECT_EQ(c.data(), storage);
  EXPECT_EQ(c.toHost(), values);
  // The moved-from buffer stays usable (and destructible without a double free).
  b.copyFromHost({9, 9, 9});
  EXPECT_EQ(b.toHost(), (std::vector<int>{9, 9, 9}));
  c = std::move(c);  // self-move leaves the contents alone
  EXPECT_EQ(c.toHost(), values);
}

TEST(DeviceBuffer, ResizeAndFillZero) {
  DeviceBuffer<double> a(10);
  EXPECT_EQ(a.size(), 10u);
  a.resize(1000);
  EXPECT_EQ(a.size(), 1000u);
  EXPECT_EQ(a.bytes(), 1000 * sizeof(double));
  EXPECT_NE(a.data(), nullptr);
  a.copyFromHost(std::vector<double>(1000, 3.5));
  a.fillZero();
  const std::vector<double> z = a.toHost();
  EXPECT_EQ(std::count(z.begin(), z.end(), 0.0), 1000);
  a.resize(0);
  EXPECT_TRUE(a.empty());
  EXPECT_EQ(a.data(), nullptr);

  // fillZero on a stream, after a kernel on the same stream.
  const Stream stream = Stream::create();
  DeviceBuffer<int> b(50000);
  fillWith(b, 7, stream);
  b.fillZero(stream);
  stream.synchronize();
  const std::vector<int> bz = b.toHost();
  EXPECT_EQ(std::count(bz.begin(), bz.end(), 0), 50000);
}

// ------------------------------------------------------------------------------------------------
// Stream

TEST(Stream, CreateSynchronizeAndMove) {
  Stream s = Stream::create();
  EXPECT_EQ(s.native() != nullptr, backendIsCuda) << "an owned CUDA stream has a handle; the CPU carries none";
  DeviceBuffer<int> a(200000), b(200000);
  twoDependentKernels(a, b, s);
  s.synchronize();
  const std::vector<int> hb = b.toHost();
  EXPECT_EQ(hb[0], 1);
  EXPECT_EQ(hb[199999], 2 * 199999 + 1);

  void* handle = s.native();
  Stream t(std::move(s));
  EXPECT_EQ(t.native(), handle);
  EXPECT_EQ(s.native(), nullptr);  // NOLINT(bugprone-use-after-move): moved-from is the null stream
  s.synchronize();                 // the null stream can still be waited on
  Stream u;
  u = std::move(t);
  EXPECT_EQ(u.native(), handle);
  fillWith(a, 3, u);
  u.synchronize();
  EXPECT_EQ(a.toHost()[12345], 3);

  // Two streams in flight at once, each with its own buffer.
  Stream p = Stream::create(), q = Stream::create();
  DeviceBuffer<int> x(300000), y(300000);
  fillWith(x, 1, p);
  fillWith(y, 2, q);
  synchronizeDevice();
  const std::vector<int> hx = x.toHost(), hy = y.toHost();
  EXPECT_EQ(std::count(hx.begin(), hx.end(), 1), 300000);
  EXPECT_EQ(std::count(hy.begin(), hy.end(), 2), 300000);
  Stream{}.synchronize();  // the default stream
}

// ------------------------------------------------------------------------------------------------
// Errors

TEST(Errors, BackendErrorNamesTheCallItsFileAndLine) {
  try {
    detail::throwBackendError("cuFFT", "cufftExecC2C(plan, in, out, CUFFT_FORWARD)", "CUFFT_INVALID_PLAN",
                              "src/utils/FFT.cu", 123);
    FAIL() << "throwBackendError returned";
  } catch (const BackendError& e) {
    EXPECT_EQ(messageOf(e),
              "cuFFT call `cufftExecC2C(plan, in, out, CUFFT_FORWARD)` failed: CUFFT_INVALID_PLAN "
              "(src/utils/FFT.cu:123)");
  }
  // BackendError is a std::runtime_error, InvalidArgument a std::invalid_argument.
  EXPECT_THROW(detail::throwBackendError("CUDA", "x", "y", "f", 1), std::runtime_error);
  EXPECT_THROW(require(false, "x"), std::invalid_argument);
}

TEST(Errors, RequireThrowsInvalidArgumentWithTheConcatenatedMessage) {
  EXPECT_NO_THROW(require(true, "never built ", 1));
  try {
    require(1 > 2, "Thing::set: particle ", 17, " has radius ", -0.5, "; radii must be positive (", 2.5f, ")");
    FAIL() << "require(false) returned";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(messageOf(e), "Thing::set: particle 17 has radius -0.5; radii must be positive (2.5)");
  }
  // Values print with 10 significant digits, enough to tell float inputs apart.
  try {
    require(false, "value ", 0.1234567890123);
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(messageOf(e), "value 0.123456789");
  }
}

TEST(Errors, AFailedAllocationReportsTheRequestedSize) {
  // 2^60 bytes exceeds any device's memory and any host's address space.
  const std::size_t bytes = std::size_t(1) << 60;
  try {
    DeviceBuffer<char> huge(bytes);
    FAIL() << "allocating 2^60 bytes succeeded";
  } catch (const BackendError& e) {
    const std::string m = e.what();
    EXPECT_TRUE(contains(m, std::to_string(bytes))) << m;
    if (backendIsCuda) {
      EXPECT_TRUE(contains(m, "cudaMalloc")) << m;
      EXPECT_TRUE(contains(m, "Memory.cu:")) << m;
    }
  }
  // A caught failure leaves the backend usable: the next launch, copy and library call work and
  // are not blamed for the old error (on CUDA the runtime keeps a failed call's status as its
  // "last error" until someone reads it; a launch check or CUB would otherwise report it again).
  expectBackendStillUsable();
}

#if STOKESIAN_BACKEND_CUDA
namespace {
int lineOfFailingCall = 0;
void failingCudaCall() {
  lineOfFailingCall = __LINE__ + 1;
  SK_CUDA_CHECK(cudaSetDevice(-1));
}
}  // namespace

TEST(Errors, AFailingCudaCallReportsItsTextFileAndLine) {
  try {
    failingCudaCall();
    FAIL() << "cudaSetDevice(-1) succeeded";
  } catch (const BackendError& e) {
    const std::string m = e.what();
    EXPECT_TRUE(contains(m, "CUDA call `cudaSetDevice(-1)` failed: ")) << m;
    EXPECT_TRUE(contains(m, std::string("test_backend.cu:") + std::to_string(lineOfFailingCall) + ")")) << m;
  }
  // The failure was reported once; later launches are not blamed for it.
  expectBackendStillUsable();
}
#endif

// bytesInUse sees a 64 MiB buffer come and go (CUDA: the device's used memory, allocated in 2 MiB
// pages, so within a few MiB; CPU: the library's live allocations, exactly up to the header).
TEST(Memory, BytesInUseFollowsAllocations) {
  const std::size_t bytes = std::size_t(64) << 20, slack = std::size_t(8) << 20;
  const std::size_t before = memory::bytesInUse();
  std::size_t during = 0;
  {
    DeviceBuffer<char> block(bytes);
    block.fillZero(Stream{});
    during = memory::bytesInUse();
  }
  const std::size_t after = memory::bytesInUse();
  EXPECT_GE(during, before + bytes);
  EXPECT_LE(during, before + bytes + slack);
  EXPECT_LE(after, before + slack);
  EXPECT_GE(after + slack, before);
}
