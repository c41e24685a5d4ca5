#!/usr/bin/env bash
# int8 and bf16 against fp32 on the CPU (docs/deployment.md, "int8 and bf16 on the CPU"):
#   1. speed: `ragrasp bench` of RAGT-3/3, RAST-9 and RARA-3 at 416 px, batch 1, every path and precision,
#      random weights (speed does not depend on them), the paths taking turns within each run;
#   2. accuracy cost: `evaluate --precision int8` and `--precision bf16` of a trained run on its own test
#      images (each beside fp32 on the same images), calibrated on the run's training images;
#   3. the authors' parity checkpoint (when --parity PTH names it) on the two reference images: the most
#      confident grasp in fp32 and in int8.
#
#   bash experiments/precisions.sh [--run RUN] [--parity PTH] [--out DIR] [--seconds S]
#
# RUN defaults to the main job's run (runs/ragt-3-3-1). Output (default experiments/sweeps/precisions): the
# bench JSON and tables, the evaluation JSON and Markdown, the parity detections. Figures are copied into
# experiments/results/int8-bf16/ by hand, with the date and the CPU's flags.
set -euo pipefail
cd "$(dirname "$0")/.."

run=runs/ragt-3-3-1 parity="" out=experiments/sweeps/precisions seconds=5
while [ $# -gt 0 ]; do
  case "$1" in
    --run) run=$2; shift 2 ;;
    --parity) parity=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "unknown argument: $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-PASSIVE}
{ lscpu | grep '^Model name'; grep -o -w -E 'avx2|avx512f|avx512_bf16|avx512_vnni|amx_bf16|amx_int8' /proc/cpuinfo |
  sort -u | tr '\n' ' '; echo; } > "$out/cpu.txt"

for model in ragt-3-3 rast-9 rara-3; do
  [ -f "$out/bench-$model.json" ] && continue
  build/ragrasp bench "configs/$model.yaml" --batches 1 --no-train --data-images 0 --peak-size 0 \
    --seconds "$seconds" --paths eager-default,eager,torchscript,torchscript:bf16,torchscript:int8 \
    --json "$out/bench-$model.json.tmp" | tee "$out/bench-$model.md"
  mv "$out/bench-$model.json.tmp" "$out/bench-$model.json"
done

if [ -d "$run" ]; then
  for precision in int8 bf16; do
    [ -f "$out/evaluate-$precision.json" ] && continue
    build/ragrasp evaluate --checkpoint "$run" --precision "$precision" --json "$out/evaluate-$precision.json" \
      --markdown "$out/evaluate-$precision.md"
  done
else
  echo "no run folder $run: accuracy cost not measured (--run RUN)"
fi

if [ -n "$parity" ]; then
  for image in tests/data/example_sss_000009r_416.png tests/data/example_nss_000035r_416.png; do
    for precision in fp32 int8; do
      build/ragrasp detect --config configs/ragt-3-3.yaml --weights "$parity" --image "$image" \
        --precision "$precision" --calibrate tests/data/realdata/cornell_preprocessed224/Images \
        --no-nms --max-grasps 1 --min-confidence 0 --out "$out/parity-$(basename "$image" .png)-$precision.png" \
        --json "$out/parity-$(basename "$image" .png)-$precision.json" | tail -3
    done
  done
fi
