#pragma once
// The CPU's vector units, for the kernels that ragrasp compiles for AVX2 and FMA whatever the build's flags
// (models/batch_norm_silu.cpp, models/winograd_conv.cpp, ragrasp/train/parameter_update.cpp) and runs only where the
// CPU has both, and the instruction sets oneDNN's kernels run with.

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

// Whether oneDNN, which runs LibTorch's CPU convolutions, runs its AVX-512 kernels here: the CPU has AVX-512 F, BW,
// VL and DQ (oneDNN's avx512_core) and neither ONEDNN_MAX_CPU_ISA nor DNNL_MAX_CPU_ISA caps oneDNN below that.
bool onednn_runs_avx512();

}  // namespace ragrasp
