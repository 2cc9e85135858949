#pragma once
// Parallel primitives over device arrays: reduce, min/max, exclusive scan, sort, sort-by-key,
// gather, y += c x. Thrust on the CUDA system (on the given stream) or on the OpenMP system (CPU backend).
// Include only from .cu files.
#include <thrust/execution_policy.h>
#include <thrust/extrema.h>
#include <thrust/gather.h>
#include <thrust/reduce.h>
#include <thrust/scan.h>
#include <thrust/sequence.h>
#include <thrust/sort.h>
#include <thrust/transform.h>
#include <thrust/transform_reduce.h>

#include "utils/Backend.h"
#include "utils/Stream.h"

#if STOKESIAN_BACKEND_CUDA
#include <cstddef>
#include <map>
#include <mutex>

#include <thrust/system/cuda/execution_policy.h>

#include "utils/Buffer.h"
#else
#include <thrust/system/omp/execution_policy.h>
#endif

namespace stokesian::algorithms {

#if STOKESIAN_BACKEND_CUDA
// Thrust's temporary storage (every reduction, scan and sort asks for some) from blocks kept for
// reuse, so that the per-step reductions of a time loop allocate nothing once warm (Thrust's
// default would cudaMalloc and cudaFree on every call). Blocks are never returned to CUDA: the
// cache lives for the program (deliberately leaked, so no cudaFree runs after the CUDA runtime
// has shut down at exit).
class TemporaryStorageCache {
 public:
  using value_type = char;
  char* allocate(std::ptrdiff_t bytes) {
    std::lock_guard<std::mutex> lock(state().mutex);
    auto& free = state().free;
    const auto it = free.lower_bound(std::size_t(bytes));
    if (it != free.end()) {
      char* p = it->second;
      state().used[p] = it->first;
      free.erase(it);
      return p;
    }
    char* p = static_cast<char*>(memory::allocate(std::size_t(bytes)));
    state().used[p] = std::size_t(bytes);
    return p;
  }
  void deallocate(char* p, std::size_t) {
    std::lock_guard<std::mutex> lock(state().mutex);
    const auto it = state().used.find(p);
    state().free.emplace(it->second, p);
    state().used.erase(it);
  }

 private:
  struct State {
    std::mutex mutex;
    std::multimap<std::size_t, char*> free;
    std::map<char*, std::size_t> used;
  };
  static State& state() {
    static State* s = new State;
    return *s;
  }
};

inline auto policy(const Stream& stream) {
  static TemporaryStorageCache cache;
  return thrust::cuda::par(cache).on(static_cast<cudaStream_t>(stream.native()));
}
#else
inline auto policy(const Stream& stream) {
  (void)stream;
  return thrust::omp::par;
}
#endif

// Sum of values[0, n) (returned to the host: synchronizes the stream).
template <class T>
T sum(const T* values, int n, const Stream& stream = {}) {
  return thrust::reduce(policy(stream), values, values + n, T(0));
}
// Reduction of op(i) over i in [0, n) with the associative `combine` (returned to the host).
template <class T, class Op, class Combine>
T transformReduce(int n, Op op, T init, Combine combine, const Stream& stream = {}) {
  return thrust::transform_reduce(policy(stream), thrust::counting_iterator<int>(0),
                                  thrust::counting_iterator<int>(n), op, init, combine);
}
// Sorts values[0, count) ascending in place by insertion, inside one thread: for the short rows
// (tens of entries) of a block-sparse pattern built from a neighbour list.
SK_INLINE void sortShortRow(int* values, int count) {
  for (int p = 1; p < count; ++p) {
    const int v = values[p];
    int q = p - 1;
    while (q >= 0 && values[q] > v) {
      values[q + 1] = values[q];
      --q;
    }
    values[q + 1] = v;
  }
}

// The `combine` of a smallest / largest value or a sum reduction.
struct Minimum {
  template <class T>
  SK_HD T operator()(T x, T y) const { return x < y ? x : y; }
};
struct Maximum {
  template <class T>
  SK_HD T operator()(T x, T y) const { return x > y ? x : y; }
};
struct Plus {
  template <class T>
  SK_HD T operator()(T x, T y) const { return x + y; }
};
template <class T>
void exclusiveScan(const T* in, T* out, int n, const Stream& stream = {}) {
  thrust::exclusive_scan(policy(stream), in, in + n, out);
}
template <class Key>
void sort(Key* keys, int n, const Stream& stream = {}) {
  thrust::sort(policy(stream), keys, keys + n);
}
// Sorts keys ascending and applies the same permutation to values (stable).
template <class Key, class Value>
void sortByKey(Key* keys, Value* values, int n, const Stream& stream = {}) {
  thrust::stable_sort_by_key(policy(stream), keys, keys + n, values);
}
// out[i] = in[map[i]]
template <class T>
void gather(const int* map, int n, const T* in, T* out, const Stream& stream = {}) {
  thrust::gather(policy(stream), map, map + n, in, out);
}
template <class T, class Scalar>
struct ScaledSum {  // y + c x
  Scalar c;
  SK_HD T operator()(const T& y, const T& x) const { return y + c * x; }
};
// y[i] += c x[i]
template <class T, class Scalar>
void addScaled(T* y, const T* x, Scalar c, int n, const Stream& stream = {}) {
  thrust::transform(policy(stream), y, y + n, x, y, ScaledSum<T, Scalar>{c});
}
// out[i] = i
inline void iota(int* out, int n, const Stream& stream = {}) {
  thrust::sequence(policy(stream), out, out + n);
}

}  // namespace stokesian::algorithms
