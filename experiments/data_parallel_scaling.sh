#!/usr/bin/env bash
# Training speed of a recipe (by default the main job's, configs/quick/ragt-3-3.yaml) for 1 rank x 2 threads,
# 2 ranks x 1 thread with the collectives in shared memory and through Gloo, and 4 ranks x 1 thread (4 on a 2-core
# machine: a correctness run, not a speed one), one after another in one run, with c10d's all-reduce span per step.
# Each setting trains one short epoch on the built-in scenes.
#   bash experiments/data_parallel_scaling.sh [OUT_DIR] [TRAIN_LIMIT_PER_SUBSET] [CONFIG]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-experiments/results/data-parallel}
limit=${2:-120}
config=${3:-configs/quick/ragt-3-3.yaml}
bin=build/ragrasp
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The main job's data, generated and prepared once (data/synthetic).
$bin train "$config" --epochs 1 --train-limit 1 --test-limit 1 --detections 0 \
  --out "$work/warm" > "$work/warm.log"
data=$(grep -o 'data/synthetic/prepared-[0-9x]*' "$work/warm.log" | head -1)  # at the recipe's input size
table="$out/scaling.md"
{
  echo "# Data-parallel training speed, $(date -u +%Y-%m-%d)"
  echo
  echo "CPU: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) hardware threads; flags:" \
    "$(lscpu | grep -o -w 'avx2\|avx512f\|avx512_bf16\|amx_bf16' | sort -u | tr '\n' ' ')"
  echo
  echo "$config (global batch 8, its precision), one epoch of $((2 * limit)) images" \
    "(--train-limit $limit per subset), the run's epoch line."
  echo
  echo "| ranks x threads | collectives | training images/s | vs 1 x 2 | all-reduce span ms per step (during backward) |"
  echo "|---|---|---|---|---|"
} > "$table"
base=""
for setting in "1 2 -" "2 1 shared-memory" "2 1 gloo" "4 1 shared-memory"; do
  read -r ranks threads backend <<< "$setting"
  log="$work/train-$ranks-$threads-$backend.log"
  flags=()
  [ "$backend" = "-" ] || flags=(--dist-backend "$backend")
  if ! $bin train "$config" --data "$data" --epochs 1 --train-limit "$limit" --test-limit 20 \
    --detections 0 --threads "$threads" --nproc-per-node "$ranks" "${flags[@]}" \
    --out "$work/runs-$ranks-$backend" > "$log" 2>&1; then
    # The setting's row says so and its log is kept; the other settings still run.
    cp "$log" "$out/train-$ranks-$threads-$backend.log"
    echo "data_parallel_scaling: $ranks x $threads ($backend) failed: $(tail -n 1 "$log")" >&2
    echo "| $ranks x $threads | $backend | failed: see train-$ranks-$threads-$backend.log | | |" >> "$table"
    continue
  fi
  speed=$(grep -o '[0-9.]* images/s' "$log" | head -1 | cut -d' ' -f1 || true)
  comm=$( (grep -o 'all-reduce [0-9]* ms per step ([0-9]* ms' "$log" || true) | head -1 | sed 's/all-reduce \([0-9]*\) ms per step (\([0-9]*\) ms/\1 (\2)/' || true)
  [ -n "$base" ] || base=$speed
  ratio=$(awk -v a="$speed" -v b="$base" 'BEGIN { printf "%.2f", a / b }')
  echo "| $ranks x $threads | $backend | $speed | ${ratio}x | ${comm:--} |" >> "$table"
  cp "$log" "$out/train-$ranks-$threads-$backend.log"
done
cat "$table"
