// One dispatch for both backends: parallel_for(exec, name, n, lambda) runs the same lambda
// as a CUDA kernel (when this translation unit is compiled by nvcc and the backend is CUDA)
// or as an OpenMP loop. The lambda must be written `[=] FERRO_HD (int i) { ... }` and capture
// only plain views (raw pointers) and parameter structs by value.
// Pattern after pbrt-v4's ParallelFor / GPUParallelFor.
#pragma once
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "kernels/hd.h"

namespace ferro {

enum class Backend { Cpu, Cuda };

inline const char* backend_name(Backend b) { return b == Backend::Cuda ? "cuda" : "cpu"; }

// The machine ran out of something a run needs: a resource failure, not bad input (the CLI
// exits 4, engine/cli/run.h). Out of host or device memory; out of disk (or a file-size limit).
struct ResourceExhausted : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct OutOfMemory : ResourceExhausted {
  using ResourceExhausted::ResourceExhausted;
};
struct DiskFull : ResourceExhausted {
  using ResourceExhausted::ResourceExhausted;
};
// errno values that mean "no room to write": no space, over quota, over the file-size limit.
inline bool errno_is_disk_full(int e) {
  return e == 28 /* ENOSPC */ || e == 122 /* EDQUOT */ || e == 27 /* EFBIG */;
}

struct Exec {
  Backend backend = Backend::Cpu;
  bool cuda() const { return backend == Backend::Cuda; }
};

namespace detail {
[[noreturn]] void cuda_not_compiled(const char* name);  // TU built without nvcc asked for CUDA
void check_cuda_launch(const char* name);               // throws on a launch/runtime error
// Threads per block of parallel_for on CUDA: 256, or FERRO_CUDA_BLOCK (for benchmarking).
int cuda_block_size();
// FERRO_KERNEL_TIMES=1 (kernels/backend.cpp): per-name wall time of every parallel_for.
bool kernel_timing();
double kernel_clock();
void kernel_time_add(Backend b, const char* name, double t0);  // waits for b's work first
}  // namespace detail

#if defined(__CUDACC__)
template <class F>
__global__ void ferro_parallel_for_kernel(int n, F f) {
  const int i =
      static_cast<int>(blockIdx.x) * static_cast<int>(blockDim.x) + static_cast<int>(threadIdx.x);
  if (i < n) f(i);
}
#endif

template <class F>
void parallel_for(const Exec& ex, const char* name, int n, F f) {
  if (n <= 0) return;
  const bool timed = detail::kernel_timing();
  const double t0 = timed ? detail::kernel_clock() : 0.0;
  if (ex.backend == Backend::Cuda) {
#if defined(__CUDACC__)
    const int block = detail::cuda_block_size();
    ferro_parallel_for_kernel<<<(n + block - 1) / block, block>>>(n, f);
    detail::check_cuda_launch(name);
#else
    detail::cuda_not_compiled(name);
#endif
  } else {
#pragma omp parallel for schedule(static)
    for (int i = 0; i < n; ++i) f(i);
  }
  if (timed) detail::kernel_time_add(ex.backend, name, t0);
}

// Whether a CUDA device can be used by this build (compiled with CUDA and a device present).
bool cuda_available();
int cuda_device_count();      // 0 without CUDA
void cuda_use_device(int d);  // this process's GPU (one a rank across MPI ranks)
// Name of the device that runs a backend ("cpu: N threads" or the GPU's name).
std::string device_name(Backend b);
// Waits for the backend's queued work (no-op on the CPU).
void synchronize(Backend b);

// ---- Deterministic primitives (fixed reduction order on the CPU for any thread count) ----
float reduce_max(const Exec& ex, const float* data, int n);
// Sum in double over fixed chunks, partials added in order: the same bits for 1 or N threads.
double reduce_sum(const Exec& ex, const float* data, int n);
// out[i] = sum_{k<i} in[k]; out has n+1 entries (out[n] = total).
void exclusive_scan(const Exec& ex, const uint32_t* in, uint32_t* out, int n);
// Stable sort of (key, value) pairs by the low `bits` bits of the keys (LSD radix sort; CUB's
// on CUDA): keys_out/vals_out get the sorted pairs. Inputs are left unchanged.
void sort_pairs_u32(const Exec& ex, const uint32_t* keys_in, const uint32_t* vals_in,
                    uint32_t* keys_out, uint32_t* vals_out, int n, int bits);

// ---- Memory in the backend's space ----
namespace mem {
void* alloc(Backend b, size_t bytes);
void release(Backend b, void* p, size_t bytes);
void to_host(void* dst_host, const void* src, size_t bytes, Backend src_space);
void from_host(void* dst, const void* src_host, size_t bytes, Backend dst_space);
void copy(void* dst, const void* src, size_t bytes, Backend space);
void zero(void* p, size_t bytes, Backend space);
// Bytes currently allocated through mem::alloc in a space (for bytes-per-particle reports).
size_t bytes_in_use(Backend b);
// The most bytes allocated at once since the last reset_peak_bytes (or the start).
size_t peak_bytes(Backend b);
void reset_peak_bytes(Backend b);
// Bytes a new allocation could still get in a space: CUDA, the device's free memory
// (cudaMemGetInfo); CPU, the host's available memory (/proc/meminfo MemAvailable, else the
// physical memory). FERRO_MEMORY_LIMIT (bytes), where set, caps either. total: the space's size.
size_t available(Backend b, size_t* total = nullptr);
}  // namespace mem

}  // namespace ferro
