# What the command-line tests share; each sources it after `set -euo pipefail` with the nvs
# binary as $1. Gives $nvs, a scratch directory $d (removed at exit), $tiny (a config of the
# small preset's structure at a few channels, 28 px, 3 views, batch 2: a step takes about a
# second on lavapipe) and:
#   fail MESSAGE              print FAIL: MESSAGE, exit 1
#   novalidation LOG          fail if LOG holds a validation-layer message
#   run LOG ARGS...           nvs ARGS must succeed, its output in LOG, validation-clean
#   refused PATTERN ARGS...   nvs ARGS must exit 1 with an error line matching PATTERN (in $d/log; printed)
#   tensor FILE NAME          the bytes of tensor NAME of safetensors FILE, as hex
nvs=$1
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
tiny=$(dirname "${BASH_SOURCE[0]}")/tiny_model.json
fail() { echo "FAIL: $*"; exit 1; }
novalidation() { if grep -q '\[vulkan validation\]' "$1"; then cat "$1"; fail "validation message"; fi; }
run() {
  local log=$1; shift
  "$nvs" "$@" >"$log" 2>&1 || { cat "$log"; fail "nvs $*"; }
  novalidation "$log"
}
refused() {
  local pattern=$1; shift
  local status=0
  "$nvs" "$@" >"$d/log" 2>&1 || status=$?
  [ "$status" = 1 ] || { cat "$d/log"; fail "exit status $status for: nvs $*"; }
  novalidation "$d/log"
  grep -Eq "^nvs: error: $pattern" "$d/log" || { cat "$d/log"; fail "message for: nvs $*"; }
  grep "^nvs: error: " "$d/log" | head -1  # what the user saw, in the test's log
}
tensor() {
  local n header offsets
  n=$(od -An -t u8 -N8 "$1" | tr -d ' ')
  header=$(head -c $((8 + n)) "$1" | tail -c +9)
  offsets=$(grep -o "\"$2\":{[^}]*}" <<<"$header" | grep -o 'data_offsets":\[[0-9]*,[0-9]*' | grep -o '[0-9]*,[0-9]*') ||
    fail "$1 has no tensor $2"
  tail -c +$((8 + n + ${offsets%,*} + 1)) "$1" | head -c $((${offsets#*,} - ${offsets%,*})) | od -An -tx1 -v
}
