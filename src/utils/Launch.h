#pragma once
// parallelFor(n, body, stream): calls body(i) for every i in [0, n).
//  * CUDA: a grid-stride kernel on `stream` (asynchronous, like any kernel launch);
//  * CPU:  an OpenMP `parallel for` (returns when done; serial below serialLoopBelow).
// `body` is an SK_LAMBDA or a functor with an SK_HD operator()(int). This is the only way
// Stokesian's portable code launches work; include this header only from .cu files.
#include "utils/Backend.h"
#include "utils/Error.h"
#include "utils/Stream.h"

#if STOKESIAN_BACKEND_CUDA
#include "utils/CudaCheck.h"
#endif

namespace stokesian {

#if STOKESIAN_BACKEND_CUDA
namespace detail {
template <class Body>
__global__ void parallelForKernel(int n, Body body) {
  for (int i = blockIdx.x * blockDim.x + threadIdx.x; i < n; i += blockDim.x * gridDim.x) body(i);
}
}  // namespace detail

constexpr int launchBlockSize = 256;

template <class Body>
void parallelFor(int n, const Body& body, const Stream& stream = {}) {
  if (n <= 0) return;
  const int blocks = (n + launchBlockSize - 1) / launchBlockSize;
  detail::parallelForKernel<<<blocks, launchBlockSize, 0, static_cast<cudaStream_t>(stream.native())>>>(n, body);
  SK_CUDA_CHECK_LAUNCH(parallelForKernel);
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
