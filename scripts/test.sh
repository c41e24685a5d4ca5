#!/usr/bin/env bash
# Builds (if needed) and runs every test. The parity tests need the authors' 71 MB checkpoint: they run when
# RAGRASP_PARITY_WEIGHTS names it, and are skipped otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/ragrasp ] || bash scripts/setup.sh
cmake --build build -j"$(nproc)"
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
# A test that hangs (a rank waiting for a dead peer, a server that never answers) fails after 15 minutes instead
# of holding the run: the slowest test takes well under a minute.
ctest --test-dir build --output-on-failure --timeout 900 -j2 "$@"
