#!/usr/bin/env bash
# Builds (if needed) and runs every test. The parity tests need the authors' 71 MB checkpoint: they run when
# RAGRASP_PARITY_WEIGHTS names it, and are skipped otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/ragrasp ] || bash scripts/setup.sh
cmake --build build -j"$(nproc)"
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
ctest --test-dir build --output-on-failure -j2 "$@"
