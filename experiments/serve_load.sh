#!/usr/bin/env bash
# Load on `ragrasp serve` over loopback: starts the service, sends a bounded number of POST /v1/grasps from
# several concurrent curl clients, and reports requests/s, p50/p95 latency, errors and the server's resident
# memory before and after the load; then stops it with SIGTERM and checks that it drained.
#
#   bash experiments/serve_load.sh --config C --weights W --image IMG [options] [-- serve flags...]
#
# Options:
#   --requests N    requests in all (default 200)
#   --clients C     concurrent clients (default 4)
#   --depth D       also send this depth image (and --camera's camera.yaml) as multipart: poses in the answers
#   --camera CAM    camera.yaml for --depth
#   --port P        port (default 18080)
#   --out FILE      also write the report (Markdown) to FILE
# RAGRASP_BIN names the executable (default build/ragrasp). Needs curl.
set -euo pipefail
cd "$(dirname "$0")/.."

config="" weights="" image="" depth="" camera="" requests=200 clients=4 port=18080 out=""
serve_flags=()
while (($#)); do
  case "$1" in
    --config) config="$2"; shift 2 ;;
    --weights) weights="$2"; shift 2 ;;
    --image) image="$2"; shift 2 ;;
    --depth) depth="$2"; shift 2 ;;
    --camera) camera="$2"; shift 2 ;;
    --requests) requests="$2"; shift 2 ;;
    --clients) clients="$2"; shift 2 ;;
    --port) port="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --) shift; serve_flags=("$@"); break ;;
    *) echo "serve_load: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -n "$config" ] && [ -n "$weights" ] && [ -n "$image" ] || {
  echo "serve_load: give --config, --weights and --image" >&2
  exit 2
}
[ -z "$depth" ] || [ -n "$camera" ] || { echo "serve_load: --depth needs --camera" >&2; exit 2; }
command -v curl > /dev/null || { echo "serve_load: needs curl (apt-get install curl)" >&2; exit 2; }
bin="${RAGRASP_BIN:-build/ragrasp}"
work=$(mktemp -d)
[ -z "${SERVE_LOAD_KEEP:-}" ] || echo "serve_load: keeping $work" >&2
# On a failure the server's log is printed before the folder goes: it is the only record of a crash.
finish() {
  local code=$?
  kill "$server" 2> /dev/null || true
  if [ "$code" != 0 ] && [ -f "$work/serve.log" ]; then
    echo "serve_load: failed (exit $code); the server's log:" >&2
    cat "$work/serve.log" >&2
  fi
  [ -n "${SERVE_LOAD_KEEP:-}" ] || rm -rf "$work"
}
server=""
trap finish EXIT

"$bin" serve --config "$config" --weights "$weights" --port "$port" "${serve_flags[@]}" > "$work/serve.log" 2>&1 &
server=$!
url="http://127.0.0.1:$port"
up=0
for _ in $(seq 600); do
  curl -sf "$url/healthz" > /dev/null 2>&1 && { up=1; break; }
  kill -0 "$server" 2> /dev/null || { echo "serve_load: the server stopped before it answered" >&2; exit 1; }
  sleep 0.1
done
[ "$up" = 1 ] || { echo "serve_load: the server did not answer /healthz within 60 s" >&2; exit 1; }
rss() { awk '/^VmRSS/ {print $2}' "/proc/$server/status"; }  # KiB

if [ -n "$depth" ]; then
  post=(-F "image=@$image" -F "depth=@$depth" -F "camera=@$camera")
else
  post=(--data-binary "@$image" -H "Content-Type: image/${image##*.}")
  [ "${image##*.}" != jpg ] || post=(--data-binary "@$image" -H "Content-Type: image/jpeg")
fi
curl -s -o /dev/null "${post[@]}" "$url/v1/grasps"  # warm-up: the first request pays for lazy set-up
rss_before=$(rss)

# A request that gets no answer at all (a reset, a server that died) is an error row (code 000), not the end of
# the run.
one() { curl -s -o /dev/null -w '%{http_code} %{time_total}\n' "${post[@]}" "$url/v1/grasps" || true; }
export -f one
export url
start=$(date +%s.%N)
seq "$requests" | xargs -P "$clients" -I{} bash -c "$(declare -p post); one" > "$work/times"
end=$(date +%s.%N)
rss_after=$(rss)

kill -TERM "$server"
wait "$server" || true
drained=$(grep -c "drained after SIGTERM" "$work/serve.log" || true)

report=$(awk -v start="$start" -v end="$end" -v n="$requests" -v c="$clients" -v before="$rss_before" \
  -v after="$rss_after" -v drained="$drained" -v model="$(grep -m1 '^serve:' "$work/serve.log")" '
  { code[NR] = $1; t[NR] = $2; if ($1 != 200) errors++ }
  END {
    # Latencies sorted (insertion sort: a few hundred values).
    for (i = 2; i <= NR; i++) { v = t[i]; j = i - 1; while (j > 0 && t[j] > v) { t[j + 1] = t[j]; j-- } t[j + 1] = v }
    p50 = t[int(0.50 * (NR - 1)) + 1]; p95 = t[int(0.95 * (NR - 1)) + 1]
    wall = end - start
    printf "| requests | clients | wall s | requests/s | p50 ms | p95 ms | errors | RSS before MiB | RSS after MiB | drained on SIGTERM |\n"
    printf "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n"
    printf "| %d | %d | %.2f | %.2f | %.0f | %.0f | %d | %.1f | %.1f | %s |\n", n, c, wall, n / wall, 1000 * p50,
           1000 * p95, errors + 0, before / 1024, after / 1024, (drained > 0 ? "yes" : "NO")
    printf "\n%s\n", model
  }' "$work/times")
echo "$report"
grep -E "inference:|batches of" "$work/serve.log" || true
grep "drained" "$work/serve.log" || true
if [ -n "$out" ]; then
  {
    echo "$report"
    echo
    grep -E "inference:|batches of|drained" "$work/serve.log" | sed 's/^ *//'
  } > "$out.tmp" && mv "$out.tmp" "$out"
fi
