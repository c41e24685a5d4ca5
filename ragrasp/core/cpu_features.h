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

#include <string>

namespace ragrasp {

// Whether this CPU runs the functions marked RAGRASP_AVX2: it has AVX2 and FMA.
bool cpu_has_avx2_fma();

// Whether this CPU has bf16 product instructions: AVX512-BF16 or AMX-BF16.
bool cpu_has_bf16();

// The instruction-set cap oneDNN (which runs LibTorch's CPU convolutions) reads: ONEDNN_MAX_CPU_ISA, else its older
// name DNNL_MAX_CPU_ISA, as oneDNN reads them, with the value upper-cased (AVX2, AVX512_CORE_BF16, ALL); both empty
// when neither is set. Read at each call, so that a test can set it.
struct OneDnnCap {
  std::string variable, value;
};
OneDnnCap onednn_cap();

// Whether a cap value keeps oneDNN below its avx512_core kernels (SSE41 to AVX2_VNNI, the AVX512_MIC sets), and below
// its bf16 ones (also AVX512_CORE and AVX512_CORE_VNNI). ALL, AVX512_CORE_BF16 and the sets after it keep neither.
bool cap_is_below_avx512(const std::string& value);
bool cap_is_below_bf16(const std::string& value);

// Whether oneDNN runs its AVX-512 kernels here: the CPU has AVX-512 F, BW, VL and DQ (oneDNN's avx512_core) and the
// cap (when the process started) is not below them.
bool onednn_runs_avx512();

}  // namespace ragrasp
