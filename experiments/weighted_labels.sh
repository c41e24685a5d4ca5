#!/usr/bin/env bash
# Weighted grasp labels against plain ones (the paper's proposed fix for long fruit): the same model,
# data and schedule trained twice, once with train.label_weights enabled, compared in one report.
#
#   bash experiments/weighted_labels.sh [--config CONFIG] [--outer-weight W] [--centre-zone Z] [sweep options]
#
# CONFIG defaults to configs/ragt-3-3.yaml, W to 0.6 and Z to 0.5 (ragrasp/core/label_weighting.h). The other
# options go to experiments/sweep.sh (--recipe, --seeds, --data, --epochs, --input-size, ...); the data must
# carry centre offsets, which the built-in synthetic scenes do. Output: experiments/sweeps/weighted-<model>-<size>/
# (weighted-<model>-<recipe's file name>/ with --recipe) with arms/ (the plain and the weighted config),
# report.md (plain and weighted side by side, with both sensitivity sweeps) and run-info.md.
set -euo pipefail
cd "$(dirname "$0")/.."
source experiments/config_files.sh

config=configs/ragt-3-3.yaml outer=0.6 zone=0.5 size=128 recipe="" out="" pass=()
while [ $# -gt 0 ]; do
  case "$1" in
    --config) config=$2; shift 2 ;;
    --outer-weight) outer=$2; shift 2 ;;
    --centre-zone) zone=$2; shift 2 ;;
    --input-size) size=$2; pass+=("$1" "$2"); shift 2 ;;
    --recipe) recipe=$2; pass+=("$1" "$2"); shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) pass+=("$1"); shift ;;
  esac
done
[ -f "$config" ] || { echo "weighted_labels.sh: $config: no such config" >&2; exit 2; }
slug=$(basename "$config" .yaml)
name=$(model_name "$config")
tag=$size
[ -z "$recipe" ] || tag=$(basename "$recipe" .yaml)
out=${out:-experiments/sweeps/weighted-$slug-$tag}
mkdir -p "$out/arms"
# The weighted arm's runs were trained with the folder's first weights: other weights need another folder.
weights="centre_zone=$zone outer_weight=$outer"
if [ -f "$out/arms/weights.txt" ] && [ "$(cat "$out/arms/weights.txt")" != "$weights" ]; then
  echo "weighted_labels.sh: $out was trained with $(cat "$out/arms/weights.txt"); this invocation asks for" \
       "$weights: give another --out, or remove $out" >&2
  exit 2
fi
printf '%s\n' "$weights" > "$out/arms/weights.txt.tmp" && mv "$out/arms/weights.txt.tmp" "$out/arms/weights.txt"

# Two configs on the given one: the plain labels under their own name, and the weighted ones.
plain="$out/arms/$slug-plain.yaml" weighted="$out/arms/$slug-weighted.yaml"
write_config "$plain" "# $slug.yaml with plain labels (experiments/weighted_labels.sh)" "$(base_line "$config" "$out/arms")" \
  "model:" "  name: $name plain"
write_config "$weighted" "# $slug.yaml with weighted labels (experiments/weighted_labels.sh)" \
  "$(base_line "$config" "$out/arms")" "model:" "  name: $name weighted" "train:" "  label_weights:" \
  "    enabled: true" "    centre_zone: $zone" "    outer_weight: $outer"

bash experiments/sweep.sh --out "$out" "${pass[@]}" --sensitivity "$name plain" --sensitivity "$name weighted" \
  "$plain" "$weighted"
