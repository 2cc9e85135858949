// Backend memory and streams (see Buffer.h, Stream.h).
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <utility>

#include <unistd.h>  // sysconf (the CPU backend's bytesAvailable)

#include "utils/Backend.h"  // STOKESIAN_BACKEND_CUDA: which half of this file is compiled
#include "utils/Buffer.h"
#include "utils/Error.h"
#include "utils/Stream.h"

#if STOKESIAN_BACKEND_CUDA
#include "utils/CudaCheck.h"
#endif

namespace stokesian {

#if STOKESIAN_BACKEND_CUDA
namespace {
cudaStream_t nativeStream(const Stream& s) { return static_cast<cudaStream_t>(s.native()); }
}  // namespace

namespace memory {
void* allocate(std::size_t bytes) {
  void* p = nullptr;
  const cudaError_t status = cudaMalloc(&p, bytes);
  if (status != cudaSuccess) {
    cudaGetLastError();  // clear the sticky error (see CudaCheck.h)
    std::size_t freeBytes = 0, totalBytes = 0;
    cudaMemGetInfo(&freeBytes, &totalBytes);
    detail::throwBackendError("CUDA", "cudaMalloc",
                              detail::concat(cudaGetErrorString(status), " asking for ", bytes,
                                             " bytes with ", freeBytes, " of ", totalBytes, " free"),
                              __FILE__, __LINE__);
  }
  return p;
}
void release(void* pointer) noexcept {
  if (pointer) cudaFree(pointer);
}
// Host copies go through the legacy null stream, with which the library's streams synchronize
// (they are created blocking): a copy waits for queued kernels and kernels wait for the copy.
// From pageable memory cudaMemcpy may return before the DMA lands; the sync makes it synchronous.
void copyToDevice(void* device, const void* host, std::size_t bytes) {
  SK_CUDA_CHECK(cudaMemcpy(device, host, bytes, cudaMemcpyHostToDevice));
  SK_CUDA_CHECK(cudaStreamSynchronize(0));
}
void copyToHost(void* host, const void* device, std::size_t bytes) {
  SK_CUDA_CHECK(cudaMemcpy(host, device, bytes, cudaMemcpyDeviceToHost));
}
void copyOnDevice(void* destination, const void* source, std::size_t bytes, const Stream& stream) {
  SK_CUDA_CHECK(cudaMemcpyAsync(destination, source, bytes, cudaMemcpyDeviceToDevice, nativeStream(stream)));
}
void fillZero(void* device, std::size_t bytes, const Stream& stream) {
  SK_CUDA_CHECK(cudaMemsetAsync(device, 0, bytes, nativeStream(stream)));
}
std::size_t bytesInUse() {
  std::size_t freeBytes = 0, totalBytes = 0;
  SK_CUDA_CHECK(cudaMemGetInfo(&freeBytes, &totalBytes));
  return totalBytes - freeBytes;
}
std::size_t bytesAvailable() {
  std::size_t freeBytes = 0, totalBytes = 0;
  SK_CUDA_CHECK(cudaMemGetInfo(&freeBytes, &totalBytes));
  return freeBytes;
}
}  // namespace memory

Stream Stream::create() {
  Stream s;
  cudaStream_t h;
  SK_CUDA_CHECK(cudaStreamCreate(&h));  // blocking: ordered with the null stream's host copies
  s.handle_ = h;
  s.owned_ = true;
  return s;
}
Stream::~Stream() {
  if (owned_) cudaStreamDestroy(nativeStream(*this));
}
void Stream::synchronize() const { SK_CUDA_CHECK(cudaStreamSynchronize(nativeStream(*this))); }
void synchronizeDevice() { SK_CUDA_CHECK(cudaDeviceSynchronize()); }

#else  // CPU backend: device memory is host memory, work is synchronous.

namespace memory {
// Each block is preceded by one alignment-sized header holding its size (for bytesInUse).
constexpr std::size_t alignment = 64;
std::atomic<std::size_t> liveBytes{0};
void* allocate(std::size_t bytes) {
  const std::size_t rounded = (bytes + alignment - 1) / alignment * alignment;
  char* p = static_cast<char*>(std::aligned_alloc(alignment, rounded + alignment));
  if (!p) throw BackendError(detail::concat("aligned_alloc failed asking for ", bytes, " bytes"));
  std::memcpy(p, &rounded, sizeof rounded);
  liveBytes += rounded;
  return p + alignment;
}
void release(void* pointer) noexcept {
  if (!pointer) return;
  char* p = static_cast<char*>(pointer) - alignment;
  std::size_t rounded = 0;
  std::memcpy(&rounded, p, sizeof rounded);
  liveBytes -= rounded;
  std::free(p);
}
std::size_t bytesInUse() { return liveBytes.load(); }
std::size_t bytesAvailable() {
  // Linux's MemAvailable (free memory plus what the page cache would give back); MemFree alone
  // (sysconf _SC_AVPHYS_PAGES, the fallback elsewhere) can be small on a machine with a full cache.
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  std::size_t kilobytes = 0;
  while (meminfo >> key >> kilobytes) {
    if (key == "MemAvailable:") return kilobytes * 1024;
    meminfo.ignore(64, '\n');
  }
  const long pages = sysconf(_SC_AVPHYS_PAGES), pageSize = sysconf(_SC_PAGESIZE);
  return pages > 0 && pageSize > 0 ? std::size_t(pages) * std::size_t(pageSize) : 0;
}
void copyToDevice(void* device, const void* host, std::size_t bytes) { std::memcpy(device, host, bytes); }
void copyToHost(void* host, const void* device, std::size_t bytes) { std::memcpy(host, device, bytes); }
void copyOnDevice(void* destination, const void* source, std::size_t bytes, const Stream&) {
  std::memcpy(destination, source, bytes);
}
void fillZero(void* device, std::size_t bytes, const Stream&) { std::memset(device, 0, bytes); }
}  // namespace memory

Stream Stream::create() { return Stream{}; }
Stream::~Stream() = default;
void Stream::synchronize() const {}
void synchronizeDevice() {}

#endif

const Stream& Stream::null() {
  static const Stream nullStream;  // owns nothing, so a static is harmless
  return nullStream;
}

Stream::Stream(Stream&& other) noexcept
    : handle_(std::exchange(other.handle_, nullptr)), owned_(std::exchange(other.owned_, false)) {}
Stream& Stream::operator=(Stream&& other) noexcept {
  std::swap(handle_, other.handle_);
  std::swap(owned_, other.owned_);
  return *this;
}

}  // namespace stokesian
