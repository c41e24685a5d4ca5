#!/usr/bin/env bash
# The main job on the built-in default: set up, generate synthetic NBMOD scenes, train RAGT-3/3 at a reduced
# input size that fits a 2-core CPU, evaluate, and leave the run folder under runs/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
build/ragrasp info configs/ragt-3-3.yaml
build/ragrasp train configs/ragt-3-3.yaml "$@"
