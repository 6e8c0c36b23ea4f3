// Memory, device query and deterministic primitives for both backends.
// Compiled by nvcc when FERRO_HAVE_CUDA is defined (CUB supplies the GPU scan and reductions).
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "kernels/all_pairs.h"
#include "kernels/exec.h"
#include "kernels/host_memory.h"

#if defined(FERRO_HAVE_CUDA)
#include <cuda_runtime.h>

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_reduce.cuh>
#include <cub/device/device_scan.cuh>
#endif

namespace ferro {

namespace {
std::atomic<size_t> g_bytes[2];
std::atomic<size_t> g_peak[2];

#if defined(FERRO_HAVE_CUDA)
void cuda_check(cudaError_t e, const char* what) {
  if (e != cudaSuccess)
    throw std::runtime_error(std::string("CUDA error in ") + what + ": " + cudaGetErrorString(e));
}

// CUB temporary storage and a small result slot, kept between calls: a cudaMalloc per
// reduction would cost more than the reduction itself.
struct DeviceScratch {
  void* tmp = nullptr;
  size_t tmp_bytes = 0;
  void* out = nullptr;
  void* reserve(size_t bytes) {
    if (bytes > tmp_bytes) {
      if (tmp) cudaFree(tmp);
      tmp_bytes = bytes * 2;
      cuda_check(cudaMalloc(&tmp, tmp_bytes), "cudaMalloc scratch");
    }
    return tmp;
  }
  void* result() {
    if (!out) cuda_check(cudaMalloc(&out, 16), "cudaMalloc result");
    return out;
  }
};
DeviceScratch& scratch() {
  static DeviceScratch s;
  return s;
}
DeviceScratch& pair_scratch() {  // partial sums of split all-pairs sweeps
  static DeviceScratch s;
  return s;
}
#endif
}  // namespace

namespace detail {
// FERRO_KERNEL_TIMES=1: every parallel_for waits for its work and adds its wall time to its
// name's total; the table goes to stderr at exit (a profile without a profiler; the waits
// themselves cost a launch latency per kernel, so totals are for finding the big shares).
namespace {
struct KernelTimes {
  std::vector<std::pair<std::string, std::pair<double, long long>>> rows;  // name: s, calls
  std::atomic_flag lock = ATOMIC_FLAG_INIT;
  ~KernelTimes() {
    if (rows.empty()) return;
    std::sort(rows.begin(), rows.end(),
              [](const auto& a, const auto& b) { return a.second.first > b.second.first; });
    double total = 0;
    for (const auto& r : rows) total += r.second.first;
    std::fprintf(stderr, "FERRO_KERNEL_TIMES: %-34s %10s %9s %10s %6s\n", "kernel", "total ms",
                 "calls", "ms/call", "share");
    for (const auto& r : rows)
      std::fprintf(stderr, "FERRO_KERNEL_TIMES: %-34.34s %10.2f %9lld %10.4f %5.1f%%\n",
                   r.first.c_str(), 1e3 * r.second.first, r.second.second,
                   1e3 * r.second.first / double(r.second.second), 100 * r.second.first / total);
  }
};
KernelTimes& kernel_times() {
  static KernelTimes t;
  return t;
}
}  // namespace

bool kernel_timing() {
  static const bool on = [] {
    const char* e = std::getenv("FERRO_KERNEL_TIMES");
    return e && *e && std::strcmp(e, "0") != 0;
  }();
  return on;
}
double kernel_clock() { return omp_get_wtime(); }
void kernel_time_add(Backend b, const char* name, double t0) {
  synchronize(b);
  const double dt = omp_get_wtime() - t0;
  KernelTimes& k = kernel_times();
  while (k.lock.test_and_set()) {
  }
  auto it =
      std::find_if(k.rows.begin(), k.rows.end(), [&](const auto& r) { return r.first == name; });
  if (it == k.rows.end())
    k.rows.push_back({name, {dt, 1}});
  else
    it->second.first += dt, ++it->second.second;
  k.lock.clear();
}

void cuda_not_compiled(const char* name) {
  throw std::logic_error(std::string("parallel_for '") + name +
                         "': CUDA backend requested in a translation unit not built by nvcc");
}
int cuda_block_size() {
  static const int b = [] {
    const char* e = std::getenv("FERRO_CUDA_BLOCK");
    const int v = e ? std::atoi(e) : 256;
    return (v >= 32 && v <= 1024 && v % 32 == 0) ? v : 256;
  }();
  return b;
}

void all_pairs_shape(int& block, int& targets_per_thread) {
  static const std::pair<int, int> shape = [] {
    std::pair<int, int> d{128, 2};  // fastest field sweep on an H100 (docs/benchmarks.md)
    if (const char* e = std::getenv("FERRO_ALLPAIRS")) {
      int b = 0, t = 0;
      if (std::sscanf(e, "%dx%d", &b, &t) == 2) d = {b, t};
    }
    return d;
  }();
  block = shape.first;
  targets_per_thread = shape.second;
}

void* all_pairs_scratch(size_t bytes) {
#if defined(FERRO_HAVE_CUDA)
  return pair_scratch().reserve(bytes);
#else
  (void)bytes;
  return nullptr;
#endif
}

int cuda_sm_count() {
#if defined(FERRO_HAVE_CUDA)
  static const int n = [] {
    int dev = 0, v = 0;
    if (cudaGetDevice(&dev) != cudaSuccess ||
        cudaDeviceGetAttribute(&v, cudaDevAttrMultiProcessorCount, dev) != cudaSuccess)
      return 1;
    return v;
  }();
  return n;
#else
  return 1;
#endif
}

void check_cuda_launch(const char* name) {
#if defined(FERRO_HAVE_CUDA)
  cudaError_t e = cudaGetLastError();
  if (e != cudaSuccess)
    throw std::runtime_error(std::string("CUDA kernel '") + name + "': " + cudaGetErrorString(e));
#else
  (void)name;
#endif
}
}  // namespace detail

bool cuda_available() {
#if defined(FERRO_HAVE_CUDA)
  int n = 0;
  if (cudaGetDeviceCount(&n) != cudaSuccess) {
    cudaGetLastError();
    return false;
  }
  return n > 0;
#else
  return false;
#endif
}

int cuda_device_count() {
#if defined(FERRO_HAVE_CUDA)
  int n = 0;
  if (cudaGetDeviceCount(&n) != cudaSuccess) {
    cudaGetLastError();
    return 0;
  }
  return n;
#else
  return 0;
#endif
}

void cuda_use_device(int d) {
#if defined(FERRO_HAVE_CUDA)
  cuda_check(cudaSetDevice(d), "cudaSetDevice");
#else
  (void)d;
#endif
}

std::string device_name(Backend b) {
  if (b == Backend::Cpu) return "cpu: " + std::to_string(omp_get_max_threads()) + " OpenMP threads";
#if defined(FERRO_HAVE_CUDA)
  cudaDeviceProp p{};
  int dev = 0;
  cuda_check(cudaGetDevice(&dev), "cudaGetDevice");
  cuda_check(cudaGetDeviceProperties(&p, dev), "cudaGetDeviceProperties");
  return p.name;
#else
  return "cuda: not compiled";
#endif
}

void synchronize(Backend b) {
#if defined(FERRO_HAVE_CUDA)
  if (b == Backend::Cuda) cuda_check(cudaDeviceSynchronize(), "cudaDeviceSynchronize");
#else
  (void)b;
#endif
}

namespace mem {
void* alloc(Backend b, size_t bytes) {
  void* p = nullptr;
  const auto mib = [](size_t n) { return std::to_string((n + (1 << 20) - 1) >> 20) + " MiB"; };
  if (b == Backend::Cuda) {
#if defined(FERRO_HAVE_CUDA)
    const cudaError_t e = cudaMalloc(&p, bytes);
    if (e == cudaErrorMemoryAllocation) {
      (void)cudaGetLastError();  // clear it: the device stays usable
      size_t free_b = 0, total_b = 0;
      cudaMemGetInfo(&free_b, &total_b);
      throw OutOfMemory("GPU out of memory: cannot allocate " + mib(bytes) + " (" + mib(free_b) +
                        " free of " + mib(total_b) + "; " + mib(g_bytes[1].load()) +
                        " held by ferro)");
    }
    cuda_check(e, "cudaMalloc");
#else
    detail::cuda_not_compiled("mem::alloc");
#endif
  } else {
    p = std::aligned_alloc(64, (bytes + 63) / 64 * 64);
    if (!p)
      throw OutOfMemory("out of host memory: cannot allocate " + mib(bytes) + " (" +
                        mib(g_bytes[0].load()) + " held by ferro)");
  }
  const size_t now = g_bytes[static_cast<int>(b)] += bytes;
  size_t peak = g_peak[static_cast<int>(b)];
  while (now > peak && !g_peak[static_cast<int>(b)].compare_exchange_weak(peak, now)) {
  }
  return p;
}

void release(Backend b, void* p, size_t bytes) {
  g_bytes[static_cast<int>(b)] -= bytes;
  if (b == Backend::Cuda) {
#if defined(FERRO_HAVE_CUDA)
    cudaFree(p);
#endif
  } else {
    std::free(p);
  }
}

void to_host(void* dst_host, const void* src, size_t bytes, Backend src_space) {
#if defined(FERRO_HAVE_CUDA)
  if (src_space == Backend::Cuda) {
    cuda_check(cudaMemcpy(dst_host, src, bytes, cudaMemcpyDeviceToHost), "cudaMemcpy D2H");
    return;
  }
#endif
  (void)src_space;
  std::memcpy(dst_host, src, bytes);
}

void from_host(void* dst, const void* src_host, size_t bytes, Backend dst_space) {
#if defined(FERRO_HAVE_CUDA)
  if (dst_space == Backend::Cuda) {
    cuda_check(cudaMemcpy(dst, src_host, bytes, cudaMemcpyHostToDevice), "cudaMemcpy H2D");
    return;
  }
#endif
  (void)dst_space;
  std::memcpy(dst, src_host, bytes);
}

void copy(void* dst, const void* src, size_t bytes, Backend space) {
#if defined(FERRO_HAVE_CUDA)
  if (space == Backend::Cuda) {
    cuda_check(cudaMemcpy(dst, src, bytes, cudaMemcpyDeviceToDevice), "cudaMemcpy D2D");
    return;
  }
#endif
  (void)space;
  std::memcpy(dst, src, bytes);
}

void zero(void* p, size_t bytes, Backend space) {
#if defined(FERRO_HAVE_CUDA)
  if (space == Backend::Cuda) {
    cuda_check(cudaMemset(p, 0, bytes), "cudaMemset");
    return;
  }
#endif
  (void)space;
  std::memset(p, 0, bytes);
}

size_t available(Backend b, size_t* total) {
  size_t free_b = 0, total_b = 0;
  if (b == Backend::Cuda) {
#if defined(FERRO_HAVE_CUDA)
    cuda_check(cudaMemGetInfo(&free_b, &total_b), "cudaMemGetInfo");
#else
    detail::cuda_not_compiled("mem::available");
#endif
    const double limit = memory_limit_bytes();  // caps the device too
    if (limit > 0 && limit < double(total_b)) {
      total_b = size_t(limit);
      free_b = std::min(free_b, total_b);
    }
  } else {
    const HostMemory h = host_memory();
    total_b = h.total;
    free_b = h.available;
  }
  if (total) *total = total_b;
  return free_b;
}

size_t bytes_in_use(Backend b) { return g_bytes[static_cast<int>(b)]; }
size_t peak_bytes(Backend b) { return g_peak[static_cast<int>(b)]; }
void reset_peak_bytes(Backend b) {
  g_peak[static_cast<int>(b)] = g_bytes[static_cast<int>(b)].load();
}
}  // namespace mem

namespace {
constexpr int kChunk = 4096;  // fixed chunking: reduction order does not depend on thread count
}

float reduce_max(const Exec& ex, const float* data, int n) {
  if (n <= 0) return -std::numeric_limits<float>::infinity();
#if defined(FERRO_HAVE_CUDA)
  if (ex.cuda()) {
    float* d_out = static_cast<float*>(scratch().result());
    size_t bytes = 0;
    cub::DeviceReduce::Max(nullptr, bytes, data, d_out, n);
    cub::DeviceReduce::Max(scratch().reserve(bytes), bytes, data, d_out, n);
    float h = 0;
    cuda_check(cudaMemcpy(&h, d_out, sizeof(float), cudaMemcpyDeviceToHost), "reduce_max");
    return h;
  }
#endif
  (void)ex;
  float m = -std::numeric_limits<float>::infinity();
#pragma omp parallel for reduction(max : m) schedule(static)
  for (int i = 0; i < n; ++i) m = std::max(m, data[i]);  // max is exact: order-free
  return m;
}

double reduce_sum(const Exec& ex, const float* data, int n) {
  if (n <= 0) return 0.0;
#if defined(FERRO_HAVE_CUDA)
  if (ex.cuda()) {
    double* d_out = static_cast<double*>(scratch().result());
    size_t bytes = 0;
    cub::DeviceReduce::Sum(nullptr, bytes, data, d_out, n);
    cub::DeviceReduce::Sum(scratch().reserve(bytes), bytes, data, d_out, n);
    double h = 0;
    cuda_check(cudaMemcpy(&h, d_out, sizeof(double), cudaMemcpyDeviceToHost), "reduce_sum");
    return h;
  }
#endif
  (void)ex;
  const int chunks = (n + kChunk - 1) / kChunk;
  std::vector<double> part(chunks, 0.0);
#pragma omp parallel for schedule(static)
  for (int c = 0; c < chunks; ++c) {
    double s = 0.0;
    const int end = std::min(n, (c + 1) * kChunk);
    for (int i = c * kChunk; i < end; ++i) s += data[i];
    part[c] = s;
  }
  double s = 0.0;
  for (double p : part) s += p;
  return s;
}

void exclusive_scan(const Exec& ex, const uint32_t* in, uint32_t* out, int n) {
#if defined(FERRO_HAVE_CUDA)
  if (ex.cuda()) {
    // Scan n values, then write the total (last input + last output) into out[n].
    size_t bytes = 0;
    cub::DeviceScan::ExclusiveSum(nullptr, bytes, in, out, n);
    cub::DeviceScan::ExclusiveSum(scratch().reserve(bytes), bytes, in, out, n);
    if (n > 0) {
      parallel_for(ex, "scan_total", 1, [=] FERRO_HD(int) { out[n] = out[n - 1] + in[n - 1]; });
    } else {
      mem::zero(out, sizeof(uint32_t), Backend::Cuda);
    }
    return;
  }
#endif
  (void)ex;
  uint32_t s = 0;
  for (int i = 0; i < n; ++i) {
    out[i] = s;
    s += in[i];
  }
  out[n] = s;
}

void sort_pairs_u32(const Exec& ex, const uint32_t* keys_in, const uint32_t* vals_in,
                    uint32_t* keys_out, uint32_t* vals_out, int n, int bits) {
  if (n <= 0) return;
  bits = std::max(1, std::min(bits, 32));
#if defined(FERRO_HAVE_CUDA)
  if (ex.cuda()) {
    size_t bytes = 0;
    cub::DeviceRadixSort::SortPairs(nullptr, bytes, keys_in, keys_out, vals_in, vals_out, n, 0,
                                    bits);
    cub::DeviceRadixSort::SortPairs(scratch().reserve(bytes), bytes, keys_in, keys_out, vals_in,
                                    vals_out, n, 0, bits);
    cuda_check(cudaGetLastError(), "sort_pairs_u32");
    return;
  }
#endif
  (void)ex;
  // 8-bit digits, ping-pong between the outputs and a host scratch copy.
  std::vector<uint32_t> k2(n), v2(n);
  std::memcpy(keys_out, keys_in, sizeof(uint32_t) * n);
  std::memcpy(vals_out, vals_in, sizeof(uint32_t) * n);
  uint32_t *ka = keys_out, *va = vals_out, *kb = k2.data(), *vb = v2.data();
  int passes = 0;
  for (int shift = 0; shift < bits; shift += 8, ++passes) {
    uint32_t count[257] = {0};
    for (int i = 0; i < n; ++i) ++count[((ka[i] >> shift) & 0xffu) + 1];
    for (int d = 0; d < 256; ++d) count[d + 1] += count[d];
    for (int i = 0; i < n; ++i) {
      const uint32_t slot = count[(ka[i] >> shift) & 0xffu]++;
      kb[slot] = ka[i];
      vb[slot] = va[i];
    }
    std::swap(ka, kb);
    std::swap(va, vb);
  }
  if (passes % 2 == 1) {  // the result lies in the scratch copy
    std::memcpy(keys_out, ka, sizeof(uint32_t) * n);
    std::memcpy(vals_out, va, sizeof(uint32_t) * n);
  }
}

}  // namespace ferro
