#!/usr/bin/env bash
# The paper's Table 2 on this machine: `ragrasp bench` of every config in configs/ at one input size, then
# `ragrasp report models` over the JSON files.
#
#   bash experiments/table2.sh [INPUT_SIZE [OUT_DIR]]     # defaults: 416, experiments/table2-<INPUT_SIZE>
#
# OUT_DIR ends up with configs/<model>.yaml (each config at INPUT_SIZE), <model>.json (bench) and table2.md.
# A model whose JSON is there already is not measured again: a stopped run continues where it was.
# RAGRASP_BENCH_ARGS adds bench flags (e.g. "--no-train --seconds 1"); RAGRASP_BIN names the executable.
set -euo pipefail
cd "$(dirname "$0")/.."
source experiments/config_files.sh
size=${1:-416}
out=${2:-experiments/table2-$size}
bin=${RAGRASP_BIN:-build/ragrasp}
[ -x "$bin" ] || { echo "table2.sh: $bin is not built (bash scripts/setup.sh)" >&2; exit 1; }
mkdir -p "$out/configs"
for config in configs/*.yaml; do
  # The file name is the sanitised model name (configs/ragt-3-3.yaml holds RAGT-3/3), as report expects.
  model=$(basename "$config" .yaml)
  sized="$out/configs/$model.yaml"
  write_config "$sized" "$(base_line "$config" "$out/configs")" "model:" "  input_size: $size"
  json="$out/$model.json"
  if [ -s "$json" ]; then
    echo "table2.sh: $json exists, not measured again"
    continue
  fi
  echo "table2.sh: bench $model at $size px"
  # shellcheck disable=SC2086  # RAGRASP_BENCH_ARGS is a list of flags
  if ! "$bin" bench "$sized" --json "$json" ${RAGRASP_BENCH_ARGS:-}; then
    echo "table2.sh: bench $model failed; its row will show no speed" >&2
  fi
done
# The sized configs: GMACs at the size the speeds were measured at.
"$bin" report models --config-dir "$out/configs" --bench "$out" --out "$out/table2.md"
