#pragma once
// The authors'-format RAGT-3/3 checkpoint with deterministic values (ragt33_parity_weights.pth, 71 MB, kept
// out of the repository; tests/data/ragt33_parity_expected.json holds what the authors' code computes from
// it). The tests that need it find it through RAGRASP_PARITY_WEIGHTS, which .ci/run sets where the file is at
// hand, and are skipped without it.
#include <cstdlib>

namespace ragrasp::test {

// The checkpoint's path, or nullptr when RAGRASP_PARITY_WEIGHTS is unset or empty.
inline const char* parity_weights() {
  const char* path = std::getenv("RAGRASP_PARITY_WEIGHTS");
  return path && *path ? path : nullptr;
}

inline constexpr const char* kNoParityWeights =
    "RAGRASP_PARITY_WEIGHTS is unset: it names the authors'-format RAGT-3/3 checkpoint ragt33_parity_weights.pth "
    "(not in the repository), which .ci/run passes where it finds it";

}  // namespace ragrasp::test
