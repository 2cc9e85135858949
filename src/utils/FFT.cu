// FFT plans (see FFT.h): cuFFT on the CUDA backend, OpenMP-threaded FFTW on the CPU backend.
#include "utils/FFT.h"

#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>

#include "utils/Buffer.h"
#include "utils/Error.h"

#if STOKESIAN_BACKEND_CUDA
#include <cufft.h>

#include "utils/CudaCheck.h"
#else
#include <fftw3.h>
#include <omp.h>

#include <mutex>
#endif

namespace stokesian {

namespace {

const char* kindName(FFTKind kind) {
  switch (kind) {
    case FFTKind::C2C: return "C2C";
    case FFTKind::R2C: return "R2C";
    case FFTKind::C2R: return "C2R";
  }
  return "unknown";
}

// The shape as cuFFT and FFTW take it: slowest dimension first (the reverse of Stokesian's
// {nx, ny, nz}), with the embedding of each side and the distance between batches. Both sides
// are dense, except that the Fourier side of R2C/C2R has nx/2 + 1 along x; for C2C they agree.
struct Layout {
  int rank = 0;
  int n[3] = {};
  int realSpaceEmbed[3] = {};
  int fourierSpaceEmbed[3] = {};
  int realSpaceDistance = 0;
  int fourierSpaceDistance = 0;
};

std::string shapeText(FFTKind kind, const std::vector<int>& sizes, int batch) {
  std::string s = std::string(kindName(kind)) + " ";
  for (std::size_t a = 0; a < sizes.size(); ++a) s += (a ? "x" : "") + std::to_string(sizes[a]);
  return s + " (batch " + std::to_string(batch) + ")";
}

}  // namespace

template <class T>
struct FFTPlan<T>::Impl {
  FFTKind kind;
  std::vector<int> sizes;
  int batch;
  // The backend plans transform `chunk` of the batch per execution (chunk divides batch); a call
  // runs batch / chunk executions, each `chunk` transforms further on (see chooseChunk).
  int chunk;
  std::size_t points;
  std::size_t fourierPoints;
  std::size_t realSize;
  std::size_t fourierSize;
  Layout layout;
  DeviceBuffer<Complex<T>> scratch;  // C2R only: a copy of one execution's input, which C2R overwrites
  // CUDA, R2C/C2R: cuFFT rejects (CUFFT_INVALID_VALUE) a real array not aligned to its complex
  // type, e.g. component c of a grid of odd size n at base + c n; such arrays go through this
  // aligned copy (allocated on first need).
  DeviceBuffer<T> alignedReal;

  explicit Impl(const FFTDescription& d);
  ~Impl();
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void createBackendPlans(const Stream& stream);
  void c2c(const Complex<T>* in, Complex<T>* out, int sign);
  void r2c(const T* in, Complex<T>* out);
  void c2r(const Complex<T>* in, T* out);

#if STOKESIAN_BACKEND_CUDA
  cufftHandle handle = 0;
  bool hasHandle = false;
  cudaStream_t stream = nullptr;
#else
  using FftwPlan = std::conditional_t<std::is_same_v<T, float>, fftwf_plan, fftw_plan>;
  // FFTW executes a plan on new arrays only if they are in place exactly when the planning
  // arrays were, and the sign is part of a complex plan: C2C keeps four plans.
  FftwPlan forwardOutOfPlace = nullptr, forwardInPlace = nullptr;
  FftwPlan inverseOutOfPlace = nullptr, inverseInPlace = nullptr;
#endif
};

template <class T>
FFTPlan<T>::Impl::Impl(const FFTDescription& d) : kind(d.kind), sizes(d.sizes), batch(d.batch) {
  const int rank = static_cast<int>(sizes.size());
  require(rank >= 1 && rank <= 3, "FFTPlan: sizes must hold 1, 2 or 3 dimensions {nx[, ny[, nz]]}, got ", rank);
  for (int a = 0; a < rank; ++a)
    require(sizes[a] >= 1, "FFTPlan: sizes[", a, "] = ", sizes[a], " must be at least 1");
  require(batch >= 1, "FFTPlan: batch = ", batch, " must be at least 1");
  require(kind == FFTKind::C2C || kind == FFTKind::R2C || kind == FFTKind::C2R, "FFTPlan: unknown kind ",
          static_cast<int>(kind));

  const bool real = kind != FFTKind::C2C;
  const std::size_t fourierX = real ? static_cast<std::size_t>(sizes[0]) / 2 + 1 : sizes[0];
  // cuFFT's and FFTW's plan interfaces take int sizes and distances, as Stokesian's indices are.
  // Checking after each factor keeps the products far from overflowing size_t.
  const auto requireIntRange = [&](std::size_t elements) {
    require(elements <= INT_MAX, "FFTPlan: ", shapeText(kind, sizes, batch),
            " has more than 2^31 - 1 elements on one side");
  };
  points = 1;
  for (int s : sizes) requireIntRange(points *= static_cast<std::size_t>(s));
  fourierPoints = points / sizes[0] * fourierX;
  realSize = points * batch;
  fourierSize = fourierPoints * batch;
  // The largest divisor of the batch whose elements fit the int range (the backends' plan
  // interfaces, above) and the caller's cap: larger batches run as several executions, e.g. the
  // 6 × 810³ C2R of a Spectral Ewald grid for 10⁶ particles (3.9e9 values) as six.
  require(d.maxBatchPerExecution >= 0, "FFTPlan: maxBatchPerExecution = ", d.maxBatchPerExecution,
          " must not be negative");
  const int cap = d.maxBatchPerExecution > 0 ? d.maxBatchPerExecution : batch;
  chunk = 0;
  for (int c = std::min(batch, cap); c >= 1 && chunk == 0; --c)
    if (batch % c == 0 && points * c <= INT_MAX) chunk = c;

  layout.rank = rank;
  layout.realSpaceDistance = static_cast<int>(points);
  layout.fourierSpaceDistance = static_cast<int>(fourierPoints);
  for (int a = 0; a < rank; ++a)
    layout.n[a] = layout.realSpaceEmbed[a] = layout.fourierSpaceEmbed[a] = sizes[rank - 1 - a];
  layout.fourierSpaceEmbed[rank - 1] = static_cast<int>(fourierX);

  if (kind == FFTKind::C2R) scratch.resize(fourierPoints * chunk);  // one execution's input
}

#if STOKESIAN_BACKEND_CUDA

namespace {

const char* cufftResultName(cufftResult r) {
  // Only the codes present in every cuFFT since CUDA 11; others are reported by number.
  switch (r) {
    case CUFFT_SUCCESS: return "CUFFT_SUCCESS";
    case CUFFT_INVALID_PLAN: return "CUFFT_INVALID_PLAN";
    case CUFFT_ALLOC_FAILED: return "CUFFT_ALLOC_FAILED";
    case CUFFT_INVALID_TYPE: return "CUFFT_INVALID_TYPE";
    case CUFFT_INVALID_VALUE: return "CUFFT_INVALID_VALUE";
    case CUFFT_INTERNAL_ERROR: return "CUFFT_INTERNAL_ERROR";
    case CUFFT_EXEC_FAILED: return "CUFFT_EXEC_FAILED";
    case CUFFT_SETUP_FAILED: return "CUFFT_SETUP_FAILED";
    case CUFFT_INVALID_SIZE: return "CUFFT_INVALID_SIZE";
    case CUFFT_UNALIGNED_DATA: return "CUFFT_UNALIGNED_DATA";
    case CUFFT_INVALID_DEVICE: return "CUFFT_INVALID_DEVICE";
    case CUFFT_NO_WORKSPACE: return "CUFFT_NO_WORKSPACE";
    case CUFFT_NOT_IMPLEMENTED: return "CUFFT_NOT_IMPLEMENTED";
    case CUFFT_NOT_SUPPORTED: return "CUFFT_NOT_SUPPORTED";
    default: return nullptr;
  }
}

std::string cufftResultText(cufftResult r) {
  const char* name = cufftResultName(r);
  return name ? std::string(name) : "cufftResult " + std::to_string(static_cast<int>(r));
}

}  // namespace

#define SK_CUFFT_CHECK(call)                                                                         \
  do {                                                                                               \
    const cufftResult sk_result_ = (call);                                                           \
    if (sk_result_ != CUFFT_SUCCESS)                                                                 \
      ::stokesian::detail::throwBackendError("cuFFT", #call, cufftResultText(sk_result_), __FILE__, \
                                             __LINE__);                                              \
  } while (0)

namespace {
// cuFFT's execute functions take non-const input pointers; they write to the input only for C2R
// (which gets the plan's scratch copy) and for in-place C2C.
cufftComplex* asCufft(const Complex<float>* p) {
  return reinterpret_cast<cufftComplex*>(const_cast<Complex<float>*>(p));
}
cufftDoubleComplex* asCufft(const Complex<double>* p) {
  return reinterpret_cast<cufftDoubleComplex*>(const_cast<Complex<double>*>(p));
}
cufftReal* asCufft(const float* p) { return const_cast<float*>(p); }
cufftDoubleReal* asCufft(const double* p) { return const_cast<double*>(p); }
static_assert(sizeof(Complex<float>) == sizeof(cufftComplex) && alignof(Complex<float>) == alignof(cufftComplex));
static_assert(sizeof(Complex<double>) == sizeof(cufftDoubleComplex) &&
              alignof(Complex<double>) == alignof(cufftDoubleComplex));
}  // namespace

template <class T>
void FFTPlan<T>::Impl::createBackendPlans(const Stream& s) {
  constexpr bool isFloat = std::is_same_v<T, float>;
  Layout& l = layout;
  // C2C (one plan for both directions: its two sides agree) and R2C go from real space to
  // Fourier space, C2R the other way.
  int *inEmbed = l.realSpaceEmbed, *outEmbed = l.fourierSpaceEmbed;
  int inDistance = l.realSpaceDistance, outDistance = l.fourierSpaceDistance;
  cufftType type = isFloat ? CUFFT_C2C : CUFFT_Z2Z;
  if (kind == FFTKind::R2C) {
    type = isFloat ? CUFFT_R2C : CUFFT_D2Z;
  } else if (kind == FFTKind::C2R) {
    std::swap(inEmbed, outEmbed);
    std::swap(inDistance, outDistance);
    type = isFloat ? CUFFT_C2R : CUFFT_Z2D;
  }
  SK_CUFFT_CHECK(cufftPlanMany(&handle, l.rank, l.n, inEmbed, 1, inDistance, outEmbed, 1, outDistance, type, chunk));
  hasHandle = true;
  stream = static_cast<cudaStream_t>(s.native());
  SK_CUFFT_CHECK(cufftSetStream(handle, stream));
}

template <class T>
FFTPlan<T>::Impl::~Impl() {
  if (hasHandle) cufftDestroy(handle);  // no throwing from a destructor; a failure here is moot
}

template <class T>
void FFTPlan<T>::Impl::c2c(const Complex<T>* in, Complex<T>* out, int sign) {
  const int direction = sign < 0 ? CUFFT_FORWARD : CUFFT_INVERSE;
  const std::size_t step = chunk * points;
  for (int e = 0; e < batch / chunk; ++e) {
    if constexpr (std::is_same_v<T, float>)
      SK_CUFFT_CHECK(cufftExecC2C(handle, asCufft(in + e * step), asCufft(out + e * step), direction));
    else
      SK_CUFFT_CHECK(cufftExecZ2Z(handle, asCufft(in + e * step), asCufft(out + e * step), direction));
  }
}

namespace {
template <class T>
bool alignedToComplex(const T* p) { return reinterpret_cast<std::uintptr_t>(p) % alignof(Complex<T>) == 0; }
}  // namespace

template <class T>
void FFTPlan<T>::Impl::r2c(const T* in, Complex<T>* out) {
  if (!alignedToComplex(in)) {
    alignedReal.resize(realSize);
    SK_CUDA_CHECK(cudaMemcpyAsync(alignedReal.data(), in, alignedReal.bytes(), cudaMemcpyDeviceToDevice, stream));
    in = alignedReal.data();
  }
  for (int e = 0; e < batch / chunk; ++e) {
    const T* from = in + e * chunk * points;
    Complex<T>* to = out + e * chunk * fourierPoints;
    if constexpr (std::is_same_v<T, float>)
      SK_CUFFT_CHECK(cufftExecR2C(handle, asCufft(from), asCufft(to)));
    else
      SK_CUFFT_CHECK(cufftExecD2Z(handle, asCufft(from), asCufft(to)));
  }
}

template <class T>
void FFTPlan<T>::Impl::c2r(const Complex<T>* in, T* out) {
  T* target = out;
  if (!alignedToComplex(out)) {
    alignedReal.resize(realSize);
    target = alignedReal.data();
  }
  for (int e = 0; e < batch / chunk; ++e) {
    SK_CUDA_CHECK(cudaMemcpyAsync(scratch.data(), in + e * chunk * fourierPoints, scratch.bytes(),
                                  cudaMemcpyDeviceToDevice, stream));
    Complex<T>* from = scratch.data();
    T* to = target + e * chunk * points;
    if constexpr (std::is_same_v<T, float>)
      SK_CUFFT_CHECK(cufftExecC2R(handle, asCufft(from), asCufft(to)));
    else
      SK_CUFFT_CHECK(cufftExecZ2D(handle, asCufft(from), asCufft(to)));
  }
  if (target != out)
    SK_CUDA_CHECK(cudaMemcpyAsync(out, target, alignedReal.bytes(), cudaMemcpyDeviceToDevice, stream));
}

#else  // CPU backend: FFTW

namespace {

// The float (fftwf_) and double (fftw_) interfaces of FFTW under one name each.
template <class T>
struct Fftw;
template <>
struct Fftw<float> {
  using NativeComplex = fftwf_complex;
  static constexpr const char* prefix = "fftwf";
  static constexpr auto planDft = fftwf_plan_many_dft;
  static constexpr auto planR2C = fftwf_plan_many_dft_r2c;
  static constexpr auto planC2R = fftwf_plan_many_dft_c2r;
  static constexpr auto executeDft = fftwf_execute_dft;
  static constexpr auto executeR2C = fftwf_execute_dft_r2c;
  static constexpr auto executeC2R = fftwf_execute_dft_c2r;
  static constexpr auto destroyPlan = fftwf_destroy_plan;
  static constexpr auto planWithThreads = fftwf_plan_with_nthreads;
};
template <>
struct Fftw<double> {
  using NativeComplex = fftw_complex;
  static constexpr const char* prefix = "fftw";
  static constexpr auto planDft = fftw_plan_many_dft;
  static constexpr auto planR2C = fftw_plan_many_dft_r2c;
  static constexpr auto planC2R = fftw_plan_many_dft_c2r;
  static constexpr auto executeDft = fftw_execute_dft;
  static constexpr auto executeR2C = fftw_execute_dft_r2c;
  static constexpr auto executeC2R = fftw_execute_dft_c2r;
  static constexpr auto destroyPlan = fftw_destroy_plan;
  static constexpr auto planWithThreads = fftw_plan_with_nthreads;
};
static_assert(sizeof(Complex<float>) == sizeof(fftwf_complex) && sizeof(Complex<double>) == sizeof(fftw_complex));

// FFTW's execute functions take non-const input pointers; with FFTW_PRESERVE_INPUT (C2C out of
// place, R2C) they do not write to it, and C2R gets the plan's scratch copy.
template <class T>
typename Fftw<T>::NativeComplex* asFftw(const Complex<T>* p) {
  return reinterpret_cast<typename Fftw<T>::NativeComplex*>(const_cast<Complex<T>*>(p));
}
template <class T>
T* asFftw(const T* p) {
  return const_cast<T*>(p);
}

// Only fftw_execute* is thread-safe: the planner and fftw_destroy_plan share global state, so
// every call of theirs (either precision) holds this lock.
std::mutex& plannerMutex() {
  static std::mutex m;
  return m;
}

// Called with the planner lock held: threads are initialized once per process, for both
// precisions (a failed attempt is retried by the next plan).
void initializeThreadsOnce() {
  static bool initialized = false;
  if (initialized) return;
  if (!fftwf_init_threads())
    detail::throwBackendError("FFTW", "fftwf_init_threads()", "returned 0", __FILE__, __LINE__);
  if (!fftw_init_threads())
    detail::throwBackendError("FFTW", "fftw_init_threads()", "returned 0", __FILE__, __LINE__);
  initialized = true;
}

// FFTW's planners report failure by returning NULL, with no code to pass on.
#define SK_FFTW_CHECK_PLAN(plan, function, shape)                                        \
  do {                                                                                   \
    if (!(plan))                                                                         \
      ::stokesian::detail::throwBackendError(                                            \
          "FFTW", function, "the planner returned no plan for " + (shape), __FILE__, __LINE__); \
  } while (0)

// Any pointers do for execution (FFTW_UNALIGNED); FFTW_ESTIMATE plans without touching the
// planning arrays, so they need not be initialized.
constexpr unsigned planFlags = FFTW_ESTIMATE | FFTW_UNALIGNED;

}  // namespace

template <class T>
void FFTPlan<T>::Impl::createBackendPlans(const Stream&) {
  using Api = Fftw<T>;
  const Layout& l = layout;
  const std::string shape = shapeText(kind, sizes, batch);
  const std::string prefix = Api::prefix;
  // FFTW plans on arrays that it is given; these serve planning only and are freed after.
  DeviceBuffer<Complex<T>> fourierArray(fourierPoints * chunk);
  std::lock_guard<std::mutex> lock(plannerMutex());
  initializeThreadsOnce();
  // Read at each planning so that plans follow omp_set_num_threads.
  Api::planWithThreads(omp_get_max_threads());
  if (kind == FFTKind::C2C) {
    DeviceBuffer<Complex<T>> otherArray(fourierPoints * chunk);
    auto* a = asFftw<T>(fourierArray.data());
    auto* b = asFftw<T>(otherArray.data());
    // From a to out: out == a plans in place.
    auto plan = [&](auto* out, int sign, unsigned flags) {
      auto p = Api::planDft(l.rank, l.n, chunk, a, l.realSpaceEmbed, 1, l.realSpaceDistance, out,
                            l.fourierSpaceEmbed, 1, l.fourierSpaceDistance, sign, planFlags | flags);
      SK_FFTW_CHECK_PLAN(p, (prefix + "_plan_many_dft").c_str(), shape);
      return p;
    };
    forwardOutOfPlace = plan(b, FFTW_FORWARD, FFTW_PRESERVE_INPUT);
    forwardInPlace = plan(a, FFTW_FORWARD, 0);
    inverseOutOfPlace = plan(b, FFTW_BACKWARD, FFTW_PRESERVE_INPUT);
    inverseInPlace = plan(a, FFTW_BACKWARD, 0);
  } else if (kind == FFTKind::R2C) {
    DeviceBuffer<T> realArray(points * chunk);
    forwardOutOfPlace = Api::planR2C(l.rank, l.n, chunk, realArray.data(), l.realSpaceEmbed, 1, l.realSpaceDistance,
                                     asFftw<T>(fourierArray.data()), l.fourierSpaceEmbed, 1,
                                     l.fourierSpaceDistance, planFlags | FFTW_PRESERVE_INPUT);
    SK_FFTW_CHECK_PLAN(forwardOutOfPlace, (prefix + "_plan_many_dft_r2c").c_str(), shape);
  } else {
    DeviceBuffer<T> realArray(points * chunk);
    inverseOutOfPlace = Api::planC2R(l.rank, l.n, chunk, asFftw<T>(fourierArray.data()), l.fourierSpaceEmbed, 1,
                                     l.fourierSpaceDistance, realArray.data(), l.realSpaceEmbed, 1,
                                     l.realSpaceDistance, planFlags | FFTW_DESTROY_INPUT);
    SK_FFTW_CHECK_PLAN(inverseOutOfPlace, (prefix + "_plan_many_dft_c2r").c_str(), shape);
  }
}

template <class T>
FFTPlan<T>::Impl::~Impl() {
  std::lock_guard<std::mutex> lock(plannerMutex());
  for (FftwPlan p : {forwardOutOfPlace, forwardInPlace, inverseOutOfPlace, inverseInPlace})
    if (p) Fftw<T>::destroyPlan(p);
}

template <class T>
void FFTPlan<T>::Impl::c2c(const Complex<T>* in, Complex<T>* out, int sign) {
  const bool inPlace = static_cast<const void*>(in) == static_cast<const void*>(out);
  FftwPlan plan = sign < 0 ? (inPlace ? forwardInPlace : forwardOutOfPlace)
                           : (inPlace ? inverseInPlace : inverseOutOfPlace);
  const std::size_t step = chunk * points;
  for (int e = 0; e < batch / chunk; ++e) Fftw<T>::executeDft(plan, asFftw<T>(in + e * step), asFftw<T>(out + e * step));
}

template <class T>
void FFTPlan<T>::Impl::r2c(const T* in, Complex<T>* out) {
  for (int e = 0; e < batch / chunk; ++e)
    Fftw<T>::executeR2C(forwardOutOfPlace, asFftw<T>(in + e * chunk * points), asFftw<T>(out + e * chunk * fourierPoints));
}

template <class T>
void FFTPlan<T>::Impl::c2r(const Complex<T>* in, T* out) {
  for (int e = 0; e < batch / chunk; ++e) {
    std::memcpy(scratch.data(), in + e * chunk * fourierPoints, scratch.bytes());
    Fftw<T>::executeC2R(inverseOutOfPlace, asFftw<T>(scratch.data()), out + e * chunk * points);
  }
}

#endif

template <class T>
FFTPlan<T>::FFTPlan(const FFTDescription& description, const Stream& stream)
    : impl_(std::make_unique<Impl>(description)) {
  impl_->createBackendPlans(stream);
}

template <class T>
FFTPlan<T>::~FFTPlan() = default;
template <class T>
FFTPlan<T>::FFTPlan(FFTPlan&&) noexcept = default;
template <class T>
FFTPlan<T>& FFTPlan<T>::operator=(FFTPlan&&) noexcept = default;

namespace {
void requireKind(FFTKind actual, FFTKind wanted, const char* call) {
  require(actual == wanted, "FFTPlan::", call, " needs a ", kindName(wanted), " plan; this one is ",
          kindName(actual));
}
}  // namespace

template <class T>
void FFTPlan<T>::forward(const Complex<T>* in, Complex<T>* out) {
  requireKind(impl_->kind, FFTKind::C2C, "forward(const Complex*, Complex*)");
  impl_->c2c(in, out, -1);
}

template <class T>
void FFTPlan<T>::inverse(const Complex<T>* in, Complex<T>* out) {
  requireKind(impl_->kind, FFTKind::C2C, "inverse(const Complex*, Complex*)");
  impl_->c2c(in, out, +1);
}

template <class T>
void FFTPlan<T>::forward(const T* in, Complex<T>* out) {
  requireKind(impl_->kind, FFTKind::R2C, "forward(const real*, Complex*)");
  require(static_cast<const void*>(in) != static_cast<const void*>(out),
          "FFTPlan::forward: R2C transforms run out of place only");
  impl_->r2c(in, out);
}

template <class T>
void FFTPlan<T>::inverse(const Complex<T>* in, T* out) {
  requireKind(impl_->kind, FFTKind::C2R, "inverse(const Complex*, real*)");
  require(static_cast<const void*>(in) != static_cast<const void*>(out),
          "FFTPlan::inverse: C2R transforms run out of place only");
  impl_->c2r(in, out);
}

template <class T>
FFTKind FFTPlan<T>::kind() const { return impl_->kind; }
template <class T>
int FFTPlan<T>::rank() const { return impl_->layout.rank; }
template <class T>
const std::vector<int>& FFTPlan<T>::sizes() const { return impl_->sizes; }
template <class T>
int FFTPlan<T>::batch() const { return impl_->batch; }
template <class T>
std::size_t FFTPlan<T>::points() const { return impl_->points; }
template <class T>
std::size_t FFTPlan<T>::realSpaceSize() const { return impl_->realSize; }
template <class T>
std::size_t FFTPlan<T>::fourierSpaceSize() const { return impl_->fourierSize; }

template class FFTPlan<float>;
template class FFTPlan<double>;

}  // namespace stokesian
