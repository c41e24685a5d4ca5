#include "ragrasp/runtime/process.h"

#include <malloc.h>
#include <signal.h>
#include <unistd.h>

#include <cstdlib>

namespace ragrasp {

void ensure_openmp_policy(char** argv, const char* policy) {
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  setenv("OMP_WAIT_POLICY", policy, 1);
  execv("/proc/self/exe", argv);
  // execv failed (no /proc): carry on with the default policy.
}

bool keep_freed_memory() {
  const char* opt_out = std::getenv("RAGRASP_DEFAULT_MALLOC");
  if (opt_out != nullptr && opt_out[0] != '\0' && opt_out[0] != '0') return false;
  return mallopt(M_MMAP_MAX, 0) == 1 && mallopt(M_TRIM_THRESHOLD, -1) == 1;  // -1: never trim
}

void report_write_limits() { ::signal(SIGXFSZ, SIG_IGN); }

}  // namespace ragrasp
