#!/usr/bin/env bash
# Does the paper's recipe learn from scratch? RAGT-3/3 trained twice on the built-in scenes at the main job's
# input size and budget (192 px, batch 8, 2 epochs of one view per image: 1,188 steps), once with the main
# job's short-run recipe (configs/quick/ragt-3-3.yaml) and once with the authors' recipe as the paper config
# has it (configs/ragt-3-3.yaml: their initialisation, dropout 0.1, lambda 2 / 0.024 / 10, constant lr 1e-3,
# AdamW with torch's defaults, fp32, no weight average, the last label of an anchor). The one change to the
# authors' recipe is epoch_views: one (the same transforms, drawn, not all eight each epoch), so that both
# runs see the same number of images and the curves have a point per 1/8 of the authors' epoch. Both choose
# best.ckpt on the validation scenes; the test scenes are scored once, at the end.
#
#   bash experiments/authors_recipe.sh [--out DIR] [sweep options]
#
# Output (default experiments/sweeps/authors-recipe-192): the two run folders (epochs.csv, curves.png,
# results.md), report.md and run-info.md (experiments/sweep.sh). A rerun skips a finished run and resumes a
# stopped one.
set -euo pipefail
cd "$(dirname "$0")/.."
source experiments/config_files.sh

out=experiments/sweeps/authors-recipe-192 pass=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) pass+=("$1"); shift ;;
  esac
done
mkdir -p "$out/configs"
authors="$out/configs/ragt-3-3-authors.yaml"
write_config "$authors" "# ragt-3-3.yaml with one view per image (experiments/authors_recipe.sh)" \
  "$(base_line configs/ragt-3-3.yaml "$out/configs")" "model:" "  name: RAGT-3/3 authors" "train:" "  epoch_views: one"
bash experiments/sweep.sh --out "$out" --input-size 192 --epochs 2 --batch-size 8 "${pass[@]}" \
  --sensitivity RAGT-3/3 --sensitivity "RAGT-3/3 authors" configs/quick/ragt-3-3.yaml "$authors"
