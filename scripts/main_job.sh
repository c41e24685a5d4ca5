#!/usr/bin/env bash
# The main job on the built-in default: set up, generate the built-in synthetic NBMOD scenes (docs/data.md: test,
# validation and training images of SSS and NSS), train RAGT-3/3 from scratch with the short-run recipe of
# configs/quick/ragt-3-3.yaml (256 x 192 px, 2 epochs; docs/recipes.md), choose best.ckpt on the validation images, score
# the test images once for best.ckpt and last.ckpt (each image averaged with its flips, and best.ckpt in one pass), and
# leave the run folder under runs/. Extra arguments go to
# `ragrasp train` (e.g. --epochs 4, --resume runs/ragt-3-3-1).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
build/ragrasp info configs/quick/ragt-3-3.yaml
build/ragrasp train configs/quick/ragt-3-3.yaml "$@"
