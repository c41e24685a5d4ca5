#pragma once
// The CPU's vector units, for the kernels that ragrasp compiles for AVX2 and FMA whatever the build's flags
// (models/batch_norm_silu.cpp, ragrasp/train/parameter_update.cpp) and runs only where the CPU has both.

// Marks a function compiled for AVX2 and FMA: on x86-64 with GCC or Clang; elsewhere nothing, and
// cpu_has_avx2_fma() is false.
#if defined(__x86_64__) && defined(__GNUC__)
#define RAGRASP_AVX2 __attribute__((target("avx2,fma")))
#else
#define RAGRASP_AVX2
#endif

namespace ragrasp {

// Whether this CPU runs the functions marked RAGRASP_AVX2: it has AVX2 and FMA.
bool cpu_has_avx2_fma();

}  // namespace ragrasp
