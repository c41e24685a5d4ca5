# Sourced by the experiment scripts: the configs they read, and those they generate and keep in their output
# folders.

# write_config FILE LINE...: the lines as FILE, written to a temporary file and renamed, so that a stopped
# script never leaves half a config.
write_config() {
  local file=$1
  shift
  printf '%s\n' "$@" > "$file.tmp"
  mv "$file.tmp" "$file"
}

# model_name CONFIG: its model.name, or its (first) base file's when it has none (configs/quick/ragt-3-3.yaml).
model_name() {
  local name base
  name=$(sed -n 's/^  name: *//p' "$1" | head -n 1 | tr -d "\"'")
  base=$(sed -n 's/^base: *//p' "$1" | head -n 1 | tr -d "\"'[]" | cut -d, -f1)
  if [ -z "$name" ] && [ -n "$base" ]; then
    case "$base" in /*) ;; *) base="$(dirname "$1")/$base" ;; esac
    name=$(model_name "$base")
  fi
  echo "$name"
}

# base_line CONFIG DIR: the `base:` line of a config in DIR laid over CONFIG. The path is relative to DIR, so that
# a committed output folder reads on any checkout.
base_line() { echo "base: $(realpath --relative-to="$2" "$1")"; }
