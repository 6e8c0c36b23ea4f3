// One dispatch for O(N^2) sweeps (every target against every source), both backends, the
// same per-pair function. On CUDA: the classic tiled N-body kernel (Nyland, Harris & Prins,
// GPU Gems 3 ch. 31): a block stages B sources in shared memory and each thread accumulates
// T targets against them, so one shared-memory load serves T pairs. On the CPU: an OpenMP
// loop over targets. The per-pair physics stays in the Op (kernels/dipole_interaction.h).
//
// An Op provides (all FERRO_HD, const):
//   using Target, Source, Acc;   Source is a plain struct of floats (shared-memory tile)
//   Target target(int i);  Source source(int j);  static Source null_source();  (adds nothing)
//   template <bool Safe> void pair(const Target&, const Source&, Acc&);
//       Safe: the source may coincide with the target (the self pair must add nothing)
//   void finish(int i, const Acc&);
// Targets and sources are the same n particles.
#pragma once
#include <cstdlib>
#include <cstring>

#include "kernels/exec.h"

namespace ferro {

namespace detail {
// Tile shape of the CUDA sweep, "BxT" from FERRO_ALLPAIRS (benchmarking), else 128x4.
void all_pairs_shape(int& block, int& targets_per_thread);
}  // namespace detail

#if defined(__CUDACC__)
template <class Op, int B, int T>
__global__ void __launch_bounds__(B) ferro_all_pairs_kernel(int n, Op op) {
  using Source = typename Op::Source;
  __shared__ Source tile[B];
  const int base = static_cast<int>(blockIdx.x) * B * T + static_cast<int>(threadIdx.x);
  typename Op::Target tg[T];
  typename Op::Acc acc[T];
#pragma unroll
  for (int t = 0; t < T; ++t) {
    const int i = base + t * B;
    tg[t] = op.target(i < n ? i : n - 1);  // clamped targets lie in this block's own tiles
    acc[t] = typename Op::Acc{};
  }
  const int ntiles = (n + B - 1) / B;
  const int own0 = static_cast<int>(blockIdx.x) * T;  // tiles holding this block's targets
  for (int k = 0; k < ntiles; ++k) {
    const int j = k * B + static_cast<int>(threadIdx.x);
    tile[threadIdx.x] = j < n ? op.source(j) : Op::null_source();
    __syncthreads();
    if (k >= own0 && k < own0 + T) {
      for (int s = 0; s < B; ++s) {
        const Source src = tile[s];
#pragma unroll
        for (int t = 0; t < T; ++t) op.template pair<true>(tg[t], src, acc[t]);
      }
    } else {
#pragma unroll 8
      for (int s = 0; s < B; ++s) {
        const Source src = tile[s];
#pragma unroll
        for (int t = 0; t < T; ++t) op.template pair<false>(tg[t], src, acc[t]);
      }
    }
    __syncthreads();
  }
#pragma unroll
  for (int t = 0; t < T; ++t) {
    const int i = base + t * B;
    if (i < n) op.finish(i, acc[t]);
  }
}

template <class Op, int B, int T>
void launch_all_pairs(int n, const Op& op, const char* name) {
  const int per_block = B * T;
  ferro_all_pairs_kernel<Op, B, T><<<(n + per_block - 1) / per_block, B>>>(n, op);
  detail::check_cuda_launch(name);
}
#endif

template <class Op>
void all_pairs(const Exec& ex, const char* name, int n, const Op& op) {
  if (n <= 0) return;
  if (ex.backend == Backend::Cuda) {
#if defined(__CUDACC__)
    int B = 128, T = 4;
    detail::all_pairs_shape(B, T);
    if (B == 256 && T == 1)
      launch_all_pairs<Op, 256, 1>(n, op, name);
    else if (B == 256 && T == 2)
      launch_all_pairs<Op, 256, 2>(n, op, name);
    else if (B == 128 && T == 1)
      launch_all_pairs<Op, 128, 1>(n, op, name);
    else if (B == 128 && T == 2)
      launch_all_pairs<Op, 128, 2>(n, op, name);
    else if (B == 64 && T == 4)
      launch_all_pairs<Op, 64, 4>(n, op, name);
    else
      launch_all_pairs<Op, 128, 4>(n, op, name);
#else
    detail::cuda_not_compiled(name);
#endif
    return;
  }
  (void)name;
  // Each target's sum runs over j in order, so the result does not depend on thread count.
#pragma omp parallel for schedule(dynamic, 16)
  for (int i = 0; i < n; ++i) {
    const typename Op::Target t = op.target(i);
    typename Op::Acc acc{};
    for (int j = 0; j < n; ++j) op.template pair<true>(t, op.source(j), acc);
    op.finish(i, acc);
  }
}

}  // namespace ferro
