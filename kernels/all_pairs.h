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
// Tile shape of the CUDA sweep, "BxT" from FERRO_ALLPAIRS (benchmarking), else 128x2.
void all_pairs_shape(int& block, int& targets_per_thread);
void* all_pairs_scratch(size_t bytes);  // device memory kept between sweeps
int cuda_sm_count();

// Accumulators are plain structs of floats: partial sums add member by member.
template <class Acc>
FERRO_HD inline void acc_add(Acc& a, const Acc& b) {
  static_assert(sizeof(Acc) % sizeof(float) == 0, "an Acc is a struct of floats");
  float* pa = reinterpret_cast<float*>(&a);
  const float* pb = reinterpret_cast<const float*>(&b);
  for (unsigned k = 0; k < sizeof(Acc) / sizeof(float); ++k) pa[k] += pb[k];
}
}  // namespace detail

#if defined(__CUDACC__)
// Grid: x over target blocks, y over `splits` chunks of source tiles. With one split the
// block finishes its targets; with several (few targets: too few blocks to fill the GPU) it
// writes partial sums that a second kernel adds in split order (deterministic).
template <class Op, int B, int T>
__global__ void __launch_bounds__(B)
    ferro_all_pairs_kernel(int n, Op op, int tiles_per_split, typename Op::Acc* partial) {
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
  const int k0 = static_cast<int>(blockIdx.y) * tiles_per_split;
  const int k1 = k0 + tiles_per_split < ntiles ? k0 + tiles_per_split : ntiles;
  const int own0 = static_cast<int>(blockIdx.x) * T;  // tiles holding this block's targets
  for (int k = k0; k < k1; ++k) {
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
    if (i >= n) continue;
    if (partial)
      partial[static_cast<size_t>(blockIdx.y) * n + i] = acc[t];
    else
      op.finish(i, acc[t]);
  }
}

template <class Op>
__global__ void ferro_all_pairs_reduce(int n, int splits, Op op, const typename Op::Acc* partial) {
  const int i =
      static_cast<int>(blockIdx.x) * static_cast<int>(blockDim.x) + static_cast<int>(threadIdx.x);
  if (i >= n) return;
  typename Op::Acc a = partial[i];
  for (int s = 1; s < splits; ++s) detail::acc_add(a, partial[static_cast<size_t>(s) * n + i]);
  op.finish(i, a);
}

template <class Op, int B, int T>
void launch_all_pairs(int n, const Op& op, const char* name) {
  using Acc = typename Op::Acc;
  const int per_block = B * T;
  const int blocks = (n + per_block - 1) / per_block, ntiles = (n + B - 1) / B;
  // Enough blocks for ~4 per SM, each chunk at least 8 tiles long.
  int splits = (4 * detail::cuda_sm_count() + blocks - 1) / blocks;
  splits = splits < ntiles / 8 ? splits : ntiles / 8;
  if (splits < 1) splits = 1;
  const int tps = (ntiles + splits - 1) / splits;
  splits = (ntiles + tps - 1) / tps;
  Acc* partial = nullptr;
  if (splits > 1)
    partial = static_cast<Acc*>(detail::all_pairs_scratch(sizeof(Acc) * size_t(splits) * n));
  ferro_all_pairs_kernel<Op, B, T><<<dim3(blocks, splits), B>>>(n, op, tps, partial);
  detail::check_cuda_launch(name);
  if (partial) {
    ferro_all_pairs_reduce<Op><<<(n + 255) / 256, 256>>>(n, splits, op, partial);
    detail::check_cuda_launch(name);
  }
}
#endif

template <class Op>
void all_pairs(const Exec& ex, const char* name, int n, const Op& op) {
  if (n <= 0) return;
  if (ex.backend == Backend::Cuda) {
#if defined(__CUDACC__)
    int B = 128, T = 2;
    detail::all_pairs_shape(B, T);
    if (B == 256 && T == 1)
      launch_all_pairs<Op, 256, 1>(n, op, name);
    else if (B == 256 && T == 2)
      launch_all_pairs<Op, 256, 2>(n, op, name);
    else if (B == 128 && T == 1)
      launch_all_pairs<Op, 128, 1>(n, op, name);
    else if (B == 64 && T == 4)
      launch_all_pairs<Op, 64, 4>(n, op, name);
    else if (B == 128 && T == 4)
      launch_all_pairs<Op, 128, 4>(n, op, name);
    else
      launch_all_pairs<Op, 128, 2>(n, op, name);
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
