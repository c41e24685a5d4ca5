#!/usr/bin/env bash
# Training speed of the main job's recipe (configs/quick/ragt-3-3.yaml) for 1 rank x 2 threads, 2 ranks x 1 thread
# and 4 ranks x 1 thread (4 on a 2-core machine: a correctness run, not a speed one), side by side in one run, and
# c10d's measured all-reduce time per step. Each setting trains one short epoch on the built-in scenes.
#   bash experiments/data_parallel_scaling.sh [OUT_DIR] [TRAIN_LIMIT_PER_SUBSET]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-experiments/results/data-parallel}
limit=${2:-120}
bin=build/ragrasp
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The main job's data, generated and prepared once (data/synthetic).
$bin train configs/quick/ragt-3-3.yaml --epochs 1 --train-limit 1 --test-limit 1 --detections 0 \
  --out "$work/warm" > /dev/null
data=data/synthetic/prepared-192
table="$out/scaling.md"
{
  echo "# Data-parallel training speed, $(date -u +%Y-%m-%d)"
  echo
  echo "CPU: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) hardware threads; flags:" \
    "$(lscpu | grep -o -w 'avx2\|avx512f\|avx512_bf16\|amx_bf16' | sort -u | tr '\n' ' ')"
  echo
  echo "configs/quick/ragt-3-3.yaml (192 px, global batch 8, its precision), one epoch of $((2 * limit)) images" \
    "(--train-limit $limit per subset), best of the run's epoch line."
  echo
  echo "| ranks x threads | training images/s | vs 1 x 2 | all-reduce ms per step (overlapped with backward) |"
  echo "|---|---|---|---|"
} > "$table"
base=""
for setting in "1 2" "2 1" "4 1"; do
  read -r ranks threads <<< "$setting"
  log="$work/train-$ranks-$threads.log"
  $bin train configs/quick/ragt-3-3.yaml --data "$data" --epochs 1 --train-limit "$limit" --test-limit 20 \
    --detections 0 --threads "$threads" --nproc-per-node "$ranks" \
    --out "$work/runs-$ranks" > "$log" 2>&1
  speed=$(grep -o '[0-9.]* images/s' "$log" | head -1 | cut -d' ' -f1 || true)
  comm=$( (grep -o 'all-reduce [0-9]* ms per step ([0-9]* ms' "$log" || true) | head -1 | sed 's/all-reduce \([0-9]*\) ms per step (\([0-9]*\) ms/\1 (\2)/' || true)
  [ -n "$base" ] || base=$speed
  ratio=$(awk -v a="$speed" -v b="$base" 'BEGIN { printf "%.2f", a / b }')
  echo "| $ranks x $threads | $speed | ${ratio}x | ${comm:--} |" >> "$table"
  cp "$log" "$out/train-$ranks-$threads.log"
done
cat "$table"
