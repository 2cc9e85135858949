#pragma once
// parallelFor(n, body, stream): calls body(i) for every i in [0, n).
//  * CUDA: a grid-stride kernel on `stream` (asynchronous, like any kernel launch);
//  * CPU:  an OpenMP `parallel for` (returns when done; serial below serialLoopBelow).
// `body` is an SK_LAMBDA or a functor with an SK_HD operator()(int). This is the only way
// Stokesian's portable code launches work; include this header only from .cu files.
// A functor may declare `static constexpr int minBlocksPerMultiprocessor = k;` (CUDA: the kernel
// gets __launch_bounds__(launchBlockSize, k), capping its registers so that k blocks fit on a
// multiprocessor): for register-heavy bodies whose occupancy, not their spills, limits them.
#include "utils/Backend.h"
#include "utils/Error.h"
#include "utils/Stream.h"

#if STOKESIAN_BACKEND_CUDA
#include "utils/CudaCheck.h"
#endif

namespace stokesian {

#if STOKESIAN_BACKEND_CUDA
namespace detail {
constexpr int launchBlockSize = 256;

template <class Body>
__global__ void parallelForKernel(int n, Body body) {
  for (int i = blockIdx.x * blockDim.x + threadIdx.x; i < n; i += blockDim.x * gridDim.x) body(i);
}
template <class Body, int MinBlocks>
__global__ void __launch_bounds__(launchBlockSize, MinBlocks) parallelForKernelBounded(int n, Body body) {
  for (int i = blockIdx.x * blockDim.x + threadIdx.x; i < n; i += blockDim.x * gridDim.x) body(i);
}
template <class Body, class = void>
struct MinBlocksOf {
  static constexpr int value = 0;
};
template <class Body>
struct MinBlocksOf<Body, decltype(void(Body::minBlocksPerMultiprocessor))> {
  static constexpr int value = Body::minBlocksPerMultiprocessor;
};
}  // namespace detail
using detail::launchBlockSize;

template <class Body>
void parallelFor(int n, const Body& body, const Stream& stream = {}) {
  if (n <= 0) return;
  const int blocks = (n + launchBlockSize - 1) / launchBlockSize;
  const auto native = static_cast<cudaStream_t>(stream.native());
  constexpr int minBlocks = detail::MinBlocksOf<Body>::value;
  if constexpr (minBlocks > 0) {
    detail::parallelForKernelBounded<Body, minBlocks><<<blocks, launchBlockSize, 0, native>>>(n, body);
    SK_CUDA_CHECK_LAUNCH(parallelForKernelBounded);
  } else {
    detail::parallelForKernel<<<blocks, launchBlockSize, 0, native>>>(n, body);
    SK_CUDA_CHECK_LAUNCH(parallelForKernel);
  }
}
#else
// Loops shorter than this run on the calling thread: waking the team costs more than such a
// loop (and far more when the cores are shared, e.g. by tests running side by side).
constexpr int serialLoopBelow = 4096;
template <class Body>
void parallelFor(int n, const Body& body, const Stream& = {}) {
#pragma omp parallel for schedule(static) if (n >= serialLoopBelow)
  for (int i = 0; i < n; ++i) body(i);
}
#endif

}  // namespace stokesian
