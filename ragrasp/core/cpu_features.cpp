#include "ragrasp/core/cpu_features.h"

#include <cctype>
#include <cstdlib>
#include <string>

namespace ragrasp {

bool cpu_has_avx2_fma() {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
#else
  return false;
#endif
}

bool onednn_runs_avx512() {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool runs = [] {
    if (!__builtin_cpu_supports("avx512f") || !__builtin_cpu_supports("avx512bw") ||
        !__builtin_cpu_supports("avx512vl") || !__builtin_cpu_supports("avx512dq"))
      return false;
    // oneDNN reads ONEDNN_MAX_CPU_ISA first, then its older name; its values are names such as AVX2, AVX2_VNNI,
    // AVX512_CORE, AVX512_CORE_BF16 and ALL.
    const char* cap = std::getenv("ONEDNN_MAX_CPU_ISA");
    if (!cap) cap = std::getenv("DNNL_MAX_CPU_ISA");
    if (!cap) return true;
    std::string isa(cap);
    for (char& c : isa) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    const bool below = isa.rfind("SSE", 0) == 0 || (isa.rfind("AVX", 0) == 0 && isa.rfind("AVX512", 0) != 0);
    return !below;
  }();
  return runs;
#else
  return false;
#endif
}

}  // namespace ragrasp
