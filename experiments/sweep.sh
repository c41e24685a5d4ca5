#!/usr/bin/env bash
# Trains and evaluates a set of model configs one after another and writes the paper's tables for them:
# Table 3 (SSS, NSS and mean accuracy per model) with a plot of accuracy against the number of anchors,
# and Tables 4 to 7 (the sensitivity sweeps) for the models named by --sensitivity.
#
#   bash experiments/sweep.sh [options] [CONFIG...]
#
# CONFIG: model configs; default: the architecture's five (--arch, default ragt-3: configs/ragt-3-*.yaml).
# Options (defaults are the quick scale for a 2-core CPU; for the paper's scale on a GPU give e.g.
# --data /data/NBMOD --input-size 416 --epochs 30 --batch-size 0 --train-limit 0 --test-limit 0):
#   --arch A            ragt-2, ragt-3, rast or rara (the configs named configs/<A>-*.yaml)
#   --data DIR          raw NBMOD tree or prepared set; default: the built-in synthetic scenes
#   --recipe FILE       a config without a model or a base of its own, listed after every model's config:
#                       e.g. configs/quick/recipe.yaml, the main job's short-run recipe (its input size and
#                       epochs too, unless --input-size / --epochs are given)
#   --seeds "S..."      train every model once per seed (train.seed), e.g. "42 7"; the report gives each
#                       model's mean over its seeds and their range (default: the configs' own seed, once)
#   --epochs N          epochs per model (default 4; with --recipe, the recipe's)
#   --input-size S      model input (default 128; with --recipe, the recipe's)
#   --batch-size B      batch size; 0: each config's own (default 8)
#   --train-limit N     training images per subset; 0: all (default 0)
#   --test-limit N      test images per subset; 0: all (default 0)
#   --threads T         torch threads (default: all cores)
#   --sensitivity NAME  also write the sensitivity tables of this model (repeatable; default: the first)
#   --out DIR           the sweep folder (default experiments/sweeps/<arch>-<input size>, or
#                       experiments/sweeps/<arch>-<recipe's file name> with --recipe)
# The sweep folder holds runs/<config>/ (the run folder train made for it), logs/<config>.log, models.tsv (one line per
# model and seed: status done/failed/pending, its run folder or the reason it failed, seconds), configs/ (with
# --recipe or --seeds: the config each run trained, the recipe and seed laid over the model's), run-info.md
# (command, data, machine, wall time) and report.md with accuracy_vs_anchors.png (ragrasp report sweep).
# A failed model is recorded and the sweep goes on; a rerun skips finished models and resumes a model
# whose run was stopped, and a rerun that names only some configs keeps the other lines of models.tsv. The
# folder's settings (epochs, input size, batch, limits, data, recipe) are kept in settings.txt; a rerun that
# asks for others is refused. Configs of one file name (configs/ragt-3-3.yaml, configs/quick/ragt-3-3.yaml) are
# refused together, since runs and logs are named by it.
# RAGRASP_BIN names the executable (default build/ragrasp).
set -euo pipefail
cd "$(dirname "$0")/.."

invocation="bash experiments/sweep.sh${*:+ $*}"
arch=ragt-3 data="" recipe="" seeds="" epochs="" size="" batch=8 train_limit=0 test_limit=0 threads="" out=""
sensitivity=() configs=()
while [ $# -gt 0 ]; do
  case "$1" in
    --arch) arch=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --recipe) recipe=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --epochs) epochs=$2; shift 2 ;;
    --input-size) size=$2; shift 2 ;;
    --batch-size) batch=$2; shift 2 ;;
    --train-limit) train_limit=$2; shift 2 ;;
    --test-limit) test_limit=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --sensitivity) sensitivity+=("$2"); shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    -*) echo "sweep.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) configs+=("$1"); shift ;;
  esac
done
if [ ${#configs[@]} -eq 0 ]; then
  # Numeric order of the anchor counts: ragt-3-1, -3, -4, -9, -15 (and rast-1, -3, ..., -15).
  mapfile -t configs < <(ls configs/"$arch"-*.yaml 2>/dev/null | sort -V)
  [ ${#configs[@]} -gt 0 ] || { echo "sweep.sh: no configs/$arch-*.yaml" >&2; exit 2; }
fi
if [ -n "$recipe" ]; then
  [ -f "$recipe" ] || { echo "sweep.sh: --recipe $recipe: no such config" >&2; exit 2; }
  if grep -q '^base:' "$recipe"; then
    echo "sweep.sh: --recipe $recipe has a base: of its own, which would replace each model's config;" \
         "give a recipe without one (configs/quick/recipe.yaml)" >&2
    exit 2
  fi
  out=${out:-experiments/sweeps/$arch-$(basename "$recipe" .yaml)}
else
  epochs=${epochs:-4} size=${size:-128}
fi
out=${out:-experiments/sweeps/$arch-$size}
bin=${RAGRASP_BIN:-build/ragrasp}
[ -x "$bin" ] || { echo "sweep.sh: $bin is not built (bash scripts/setup.sh)" >&2; exit 1; }
for c in "${configs[@]}"; do [ -f "$c" ] || { echo "sweep.sh: $c: no such config" >&2; exit 2; }; done
# Runs, logs and the recipe's configs are named by the config's file name: two configs of one name would share
# them.
declare -A config_named
for c in "${configs[@]}"; do
  name=$(basename "$c" .yaml)
  if [ -n "${config_named[$name]+known}" ] && [ "$(realpath "${config_named[$name]}")" != "$(realpath "$c")" ]; then
    echo "sweep.sh: $c and ${config_named[$name]} have one file name, $name.yaml, and would share runs/$name;" \
         "copy one under another name" >&2
    exit 2
  fi
  config_named[$name]=$c
done
for seed in $seeds; do
  [[ $seed =~ ^[0-9]+$ ]] || { echo "sweep.sh: --seeds: '$seed' is not a seed (a number >= 0)" >&2; exit 2; }
done
# What a run of this folder trains with, beyond its config: a later invocation that asks for other settings
# would skip the runs made with these and report its own settings over them, so it is refused.
settings="epochs=${epochs:-recipe} input=${size:-recipe} batch=$batch train_limit=$train_limit test_limit=$test_limit"
settings+=" data=${data:-built-in} recipe=${recipe:-none}"
if [ -f "$out/settings.txt" ] && [ "$(cat "$out/settings.txt")" != "$settings" ]; then
  echo "sweep.sh: $out was swept with $(cat "$out/settings.txt");" \
       "this invocation asks for $settings: give another --out, or remove $out" >&2
  exit 2
fi
mkdir -p "$out/runs" "$out/logs"
printf '%s\n' "$settings" > "$out/settings.txt.tmp" && mv "$out/settings.txt.tmp" "$out/settings.txt"

# With a recipe or seeds, each run trains a config of its own in $out/configs: <model>.yaml, whose bases are the
# model's config and the recipe after it, and <model>-seed<S>.yaml, that one as base with train.seed S.
source experiments/config_files.sh
# Seed by seed, so that a sweep run in parts has every model of the first seed before the second's.
if [ -n "$recipe" ] || [ -n "$seeds" ]; then
  mkdir -p "$out/configs"
  models=()
  for c in "${configs[@]}"; do
    model=$c
    if [ -n "$recipe" ]; then
      model="$out/configs/$(basename "$c" .yaml).yaml"
      if [ "$(realpath -m "$model")" = "$(realpath "$c")" ]; then
        echo "sweep.sh: $c is where --recipe writes its config for it; give configs outside $out/configs" >&2
        exit 2
      fi
      write_config "$model" "# $(basename "$c") with the recipe of $recipe (experiments/sweep.sh)" \
        "base: [$(realpath --relative-to="$out/configs" "$c"), $(realpath --relative-to="$out/configs" "$recipe")]"
    fi
    models+=("$model")
  done
  configs=()
  [ -n "$seeds" ] || configs=("${models[@]}")
  for seed in $seeds; do
    for model in "${models[@]}"; do
      made="${model%.yaml}-seed$seed.yaml"
      [ -n "$recipe" ] || made="$out/configs/$(basename "$made")"
      write_config "$made" "# $(basename "$model") with seed $seed (experiments/sweep.sh)" \
        "$(base_line "$model" "$out/configs")" "train:" "  seed: $seed"
      configs+=("$made")
    done
  done
fi

slug() { basename "$1" .yaml; }
# The one run folder that train makes in runs/<config slug>/ (named after the model: ragt-3-9-1), or nothing.
run_folder() { { find "$out/runs/$1" -mindepth 1 -maxdepth 1 -type d 2>/dev/null || true; } | sort | head -n 1; }

# models.tsv is rewritten whole after every model (a temporary file, then a rename), so that a killed
# sweep leaves a readable table. Its lines are the earlier invocations' (in their order, kept when this one
# names fewer configs), then this one's new configs.
declare -A status where seconds names
tsv="$out/models.tsv" lines=()
if [ -f "$tsv" ]; then
  while IFS=$'\t' read -r name config st run secs; do
    [ "$name" = model ] && continue
    lines+=("$config") names[$config]=$name status[$config]=$st where[$config]=$run seconds[$config]=$secs
  done < "$tsv"
fi
for c in "${configs[@]}"; do
  [ -n "${names[$c]+known}" ] || lines+=("$c")
  names[$c]=$(model_name "$c")
done
write_tsv() {
  {
    printf 'model\tconfig\tstatus\trun\tseconds\n'
    for c in "${lines[@]}"; do
      printf '%s\t%s\t%s\t%s\t%s\n' "${names[$c]}" "$c" "${status[$c]:-pending}" "${where[$c]:-}" "${seconds[$c]:-0}"
    done
  } > "$tsv.tmp"
  mv "$tsv.tmp" "$tsv"
}
write_tsv

started=$(date +%s)
flags=(--train-limit "$train_limit" --test-limit "$test_limit")
[ -n "$epochs" ] && flags+=(--epochs "$epochs")
[ -n "$size" ] && flags+=(--input-size "$size")
[ "$batch" != 0 ] && flags+=(--batch-size "$batch")
[ -n "$data" ] && flags+=(--data "$data")
[ -n "$threads" ] && flags+=(--threads "$threads")
for c in "${configs[@]}"; do
  name=${names[$c]} s=$(slug "$c")
  run=$(run_folder "$s")
  if [ "${status[$c]:-}" = done ] && [ -n "$run" ] && [ -f "$run/results.json" ]; then
    echo "sweep.sh: $name done before, skipped"
    continue
  fi
  echo "sweep.sh: $name ($c) -> $out/runs/$s"
  t0=$(date +%s)
  if [ -n "$run" ] && [ -f "$run/last.ckpt" ]; then
    cmd=("$bin" train "$c" --resume "$run")
    [ -n "$epochs" ] && cmd+=(--epochs "$epochs")
    [ -n "$threads" ] && cmd+=(--threads "$threads")
  else
    rm -rf "$out/runs/$s"
    cmd=("$bin" train "$c" --out "$out/runs/$s" "${flags[@]}")
  fi
  ok=0
  "${cmd[@]}" 2>&1 | tee -a "$out/logs/$s.log" && ok=1
  run=$(run_folder "$s")
  if [ "$ok" = 1 ] && [ -n "$run" ] && [ -f "$run/results.json" ]; then
    status[$c]=done where[$c]=$run
  else
    status[$c]=failed
    where[$c]=$({ grep -v '^epoch ' "$out/logs/$s.log" || echo 'no output'; } | tail -n 1 | tr '\t' ' ' | cut -c1-300)
    echo "sweep.sh: $name failed: ${where[$c]}" >&2
  fi
  seconds[$c]=$(( ${seconds[$c]:-0} + $(date +%s) - t0 ))
  write_tsv
done
wall=$(( $(date +%s) - started ))
seeds_used=${seeds:-"the configs' own"}  # a quote inside "${...:-...}" would open a string there

{
  echo "# Sweep: $(for c in "${lines[@]}"; do echo "${names[$c]}"; done | awk '!seen[$0]++' | paste -sd, - | sed 's/,/, /g')"
  echo
  echo "- Command: \`$invocation\` (epochs ${epochs:-of the recipe}, input ${size:+$size px}${size:-of the recipe}," \
       "batch ${batch/#0/per config}, recipe ${recipe:-none}, seeds $seeds_used," \
       "train limit $train_limit, test limit $test_limit per subset; 0 = all)"
  echo "- Data: ${data:-the built-in synthetic scenes (data/synthetic, made by ragrasp synth)}"
  echo "- Machine: $(nproc) cores, $(sed -n 's/^model name\s*: //p' /proc/cpuinfo | head -n 1)," \
       "$(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo);" \
       "ragrasp at commit $(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  echo "- Wall time of this invocation: $((wall / 60)) min $((wall % 60)) s; per model (all invocations):"
  for c in "${lines[@]}"; do
    echo "  - ${names[$c]} ($(slug "$c")): ${status[$c]:-pending}, $(( ${seconds[$c]:-0} / 60 )) min $(( ${seconds[$c]:-0} % 60 )) s"
  done
  echo "- Finished: $(date -u '+%Y-%m-%d %H:%M UTC')"
} > "$out/run-info.md"

[ ${#sensitivity[@]} -eq 0 ] && sensitivity=("$(model_name "${configs[0]}")")
report=("$bin" report sweep "$out")
for m in "${sensitivity[@]}"; do report+=(--sensitivity "$m"); done
"${report[@]}"
echo "sweep.sh: $out/report.md, $out/accuracy_vs_anchors.png, $out/run-info.md"
