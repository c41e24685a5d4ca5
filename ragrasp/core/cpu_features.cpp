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

bool cpu_has_bf16() {
#if defined(__x86_64__) && defined(__GNUC__)
  return __builtin_cpu_supports("avx512bf16") || __builtin_cpu_supports("amx-bf16");
#else
  return false;
#endif
}

OneDnnCap onednn_cap() {
  for (const char* variable : {"ONEDNN_MAX_CPU_ISA", "DNNL_MAX_CPU_ISA"}) {
    const char* value = std::getenv(variable);
    if (value == nullptr) continue;
    std::string isa(value);
    for (char& c : isa) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return {variable, isa};
  }
  return {};
}

bool cap_is_below_avx512(const std::string& value) {
  return value.rfind("SSE", 0) == 0 || (value.rfind("AVX", 0) == 0 && value.rfind("AVX512", 0) != 0) ||
         value.rfind("AVX512_MIC", 0) == 0;
}

bool cap_is_below_bf16(const std::string& value) {
  return cap_is_below_avx512(value) || value == "AVX512_CORE" || value == "AVX512_CORE_VNNI";
}

bool onednn_runs_avx512() {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool runs = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                           __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
                           !cap_is_below_avx512(onednn_cap().value);
  return runs;
#else
  return false;
#endif
}

}  // namespace ragrasp
