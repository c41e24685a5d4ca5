#include "ragrasp/runtime.h"

#include <unistd.h>

#include <cstdlib>

namespace ragrasp {

void ensure_openmp_policy(int argc, char** argv) {
  (void)argc;
  if (std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  execv("/proc/self/exe", argv);
  // execv failed (no /proc): carry on with the default policy.
}

}  // namespace ragrasp
