#pragma once
// Host/device annotation: kernels are written once and compiled for the CPU (OpenMP) and,
// with -DTALUS_CUDA=ON, for the GPU by nvcc.
#if defined(__CUDACC__)
#define TALUS_HD __host__ __device__
#define TALUS_INLINE __forceinline__
#else
#define TALUS_HD
#define TALUS_INLINE inline __attribute__((always_inline))
#endif

namespace talus {
using Real = double;
using Index = int;
}  // namespace talus
