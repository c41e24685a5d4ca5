#!/usr/bin/env bash
# Builds (if needed) and runs every test. The parity tests need the authors' 71 MB checkpoint: they find it
# through RAGRASP_PARITY_WEIGHTS, which this script sets when ../shared/reference holds the file.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/ragrasp ] || bash scripts/setup.sh
cmake --build build -j"$(nproc)"
parity=../shared/reference/ragt33_parity_weights.pth
if [ -z "${RAGRASP_PARITY_WEIGHTS:-}" ] && [ -f "$parity" ]; then
  export RAGRASP_PARITY_WEIGHTS="$(realpath "$parity")"
fi
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
ctest --test-dir build --output-on-failure -j2 "$@"
