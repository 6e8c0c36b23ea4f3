// Host/device annotation shared by every physics function.
// Under nvcc FERRO_HD marks a function callable from CUDA kernels and host code;
// under a plain C++ compiler it expands to nothing, so the same source is the OpenMP twin.
#pragma once

#if defined(__CUDACC__)
#define FERRO_HD __host__ __device__
#define FERRO_INLINE __forceinline__
#define FERRO_NOINLINE __noinline__
#else
#define FERRO_HD
#define FERRO_INLINE inline
#define FERRO_NOINLINE __attribute__((noinline))
#endif

#if defined(__CUDA_ARCH__)
#define FERRO_ON_DEVICE 1
#else
#define FERRO_ON_DEVICE 0
#endif

#include <cmath>
#include <cstdint>

namespace ferro {

// Atomic add that works in both backends (used by the counting sort's histogram).
FERRO_HD inline uint32_t atomic_add_u32(uint32_t* p, uint32_t v) {
#if FERRO_ON_DEVICE
  return atomicAdd(p, v);
#else
  return __atomic_fetch_add(p, v, __ATOMIC_RELAXED);
#endif
}

FERRO_HD inline bool is_finite(float v) {
#if FERRO_ON_DEVICE
  return isfinite(v);
#else
  return std::isfinite(v);
#endif
}

}  // namespace ferro
