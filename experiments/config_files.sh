# Sourced by the experiment scripts: the configs they generate and keep in their output folders.

# write_config FILE LINE...: the lines as FILE, written to a temporary file and renamed, so that a stopped
# script never leaves half a config.
write_config() {
  local file=$1
  shift
  printf '%s\n' "$@" > "$file.tmp"
  mv "$file.tmp" "$file"
}

# base_line CONFIG DIR: the `base:` line of a config in DIR laid over CONFIG. The path is relative to DIR, so that
# a committed output folder reads on any checkout.
base_line() { echo "base: $(realpath --relative-to="$2" "$1")"; }
