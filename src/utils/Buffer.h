#pragma once
// DeviceBuffer<T>: RAII storage for n objects of a trivially copyable T in the backend's memory
// (cudaMalloc on CUDA, aligned host memory on the CPU; never managed memory). Copies to and from
// the host are explicit (copyFromHost / toHost) and synchronous: they are for set-up and output,
// never for the inside of a time step. Resizing discards contents.
#include <cstddef>
#include <type_traits>
#include <utility>
#include <vector>

#include "utils/Stream.h"

namespace stokesian {

namespace memory {
void* allocate(std::size_t bytes);
void release(void* pointer) noexcept;
void copyToDevice(void* device, const void* host, std::size_t bytes);
void copyToHost(void* host, const void* device, std::size_t bytes);
void copyOnDevice(void* destination, const void* source, std::size_t bytes, const Stream& stream);
void fillZero(void* device, std::size_t bytes, const Stream& stream);
// Backend memory in use now, for benchmarks: on CUDA the device's total minus free memory
// (cudaMemGetInfo: everything on the GPU, this process's context, FFT work areas and other
// processes included); on the CPU the bytes of the library's live allocations.
std::size_t bytesInUse();
// Memory free for new allocations now: on CUDA the device's free memory (cudaMemGetInfo), on the
// CPU the available physical memory (Linux MemAvailable, else sysconf _SC_AVPHYS_PAGES). For
// choosing sizes that must fit.
std::size_t bytesAvailable();
}  // namespace memory

template <class T>
class DeviceBuffer {
  static_assert(std::is_trivially_copyable_v<T>, "DeviceBuffer holds trivially copyable types");

 public:
  DeviceBuffer() = default;
  explicit DeviceBuffer(std::size_t n) { resize(n); }
  explicit DeviceBuffer(const std::vector<T>& host) { copyFromHost(host); }
  ~DeviceBuffer() { memory::release(data_); }
  DeviceBuffer(DeviceBuffer&& o) noexcept : data_(std::exchange(o.data_, nullptr)), size_(std::exchange(o.size_, 0)) {}
  DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(size_, o.size_);
    return *this;
  }
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;

  void resize(std::size_t n) {
    if (n == size_) return;
    memory::release(data_);
    data_ = nullptr;
    size_ = 0;
    if (n > 0) data_ = static_cast<T*>(memory::allocate(n * sizeof(T)));
    size_ = n;
  }
  void copyFromHost(const std::vector<T>& host) {
    resize(host.size());
    if (size_ > 0) memory::copyToDevice(data_, host.data(), size_ * sizeof(T));
  }
  std::vector<T> toHost() const {
    std::vector<T> host(size_);
    if (size_ > 0) memory::copyToHost(host.data(), data_, size_ * sizeof(T));
    return host;
  }
  void copyFrom(const DeviceBuffer& other, const Stream& stream = {}) {
    resize(other.size());
    if (size_ > 0) memory::copyOnDevice(data_, other.data_, size_ * sizeof(T), stream);
  }
  void fillZero(const Stream& stream = {}) {
    if (size_ > 0) memory::fillZero(data_, size_ * sizeof(T), stream);
  }

  T* data() { return data_; }
  const T* data() const { return data_; }
  std::size_t size() const { return size_; }
  std::size_t bytes() const { return size_ * sizeof(T); }
  bool empty() const { return size_ == 0; }

 private:
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace stokesian
