#!/usr/bin/env bash
# The layering rule of docs/architecture.md: a file of the library includes only files of its own folder and
# of the folders before it in LAYERS. Prints every include that runs back up, and fails when there is one.
set -euo pipefail
cd "$(dirname "$0")/.."

LAYERS=(ragrasp/core datasets ragrasp/report models ragrasp/runtime ragrasp/ram ragrasp/io ragrasp/deploy
        ragrasp/eval ragrasp/train ragrasp/analysis ragrasp/cli)

layer_of() {  # the index in LAYERS of the folder holding $1, or nothing
  local dir
  dir=$(dirname "$1")
  for i in "${!LAYERS[@]}"; do
    if [ "${LAYERS[$i]}" = "$dir" ]; then
      echo "$i"
      return
    fi
  done
}

bad=0
files=0
for folder in "${LAYERS[@]}"; do
  for file in "$folder"/*.h "$folder"/*.cpp; do
    [ -e "$file" ] || continue
    files=$((files + 1))
    own=$(layer_of "$file")
    while IFS= read -r included; do
      [ -n "$included" ] || continue
      theirs=$(layer_of "$included")
      if [ -z "$theirs" ]; then
        if [ ! -e "$included" ]; then
          echo "$file includes \"$included\", which is not a file of the library"
          bad=$((bad + 1))
        fi
        continue
      fi
      if [ "$theirs" -gt "$own" ]; then
        echo "$file (${LAYERS[$own]}) includes $included (${LAYERS[$theirs]}): a layer above its own"
        bad=$((bad + 1))
      fi
    done < <(sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"\([^"]*\)".*/\1/p' "$file")
  done
done
if [ "$bad" -gt 0 ]; then
  echo "check_layers: $bad includes break the layering of docs/architecture.md"
  exit 1
fi
echo "check_layers: $files files, every include within its layer or below"
