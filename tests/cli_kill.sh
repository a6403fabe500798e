#!/usr/bin/env bash
# Crash safety: `nvs train` and `nvs data make` killed with SIGKILL at random points and rerun
# each time. After every kill the run's checkpoints are whole safetensors files (never
# truncated) and the store's index lists only whole objects; in the end the resumed training
# run's weights and metrics lines equal an uninterrupted run's (same seed: byte for byte, no
# step missing or repeated) and the rerun store equals one made in a single go. The kill points
# are printed, and the counts written to $NVS_FIGURES/kills.json when that is set.
set -euo pipefail
source "$(dirname "$0")/cli_lib.sh"
steps() { grep -o '"step":[0-9]*,"epoch":[0-9]*,"loss":[^,]*' "$1" || true; }
# A random delay in [0, $1) s (bash's $RANDOM: other points each run; they are printed).
jitter() { awk -v hi="$1" -v r="$RANDOM" 'BEGIN { printf "%.2f", hi * r / 32768 }'; }
# A whole safetensors file: its header parses and its last tensor ends at the end of the file.
whole() {
  python3 - "$1" <<'PY' || fail "$1 is truncated or unreadable"
import json, os, struct, sys
with open(sys.argv[1], "rb") as f:
    n = struct.unpack("<Q", f.read(8))[0]
    header = json.loads(f.read(n))
end = max([t["data_offsets"][1] for k, t in header.items() if k != "__metadata__"], default=0)
assert os.path.getsize(sys.argv[1]) == 8 + n + end
PY
}
# killed_after PROGRESS TARGET MAX ARGS...: runs `nvs ARGS` until the command PROGRESS prints a
# number >= TARGET (0: at once, while it starts), then kills it with SIGKILL a random delay of
# up to MAX s later ($delay); true if it was still running then.
killed_after() {
  local progress=$1 target=$2 max=$3; shift 3
  "$nvs" "$@" >"$d/kill.log" 2>&1 &
  local pid=$!
  while kill -0 $pid 2>/dev/null && [ "$($progress)" -lt "$target" ]; do sleep 0.02; done
  delay=$(jitter "$max"); sleep "$delay"
  if kill -KILL $pid 2>/dev/null; then wait $pid 2>/dev/null || true; return 0; fi
  wait $pid || { cat "$d/kill.log"; fail "nvs $* failed"; }
  return 1
}
kills_wanted=5

# ---- nvs train ----
run "$d/log" data make --out "$d/data" --categories chair,table,car,airplane --per-category 4 --size 32
args=(--data "$d/data" --preset "$tiny" --epochs 3 --checkpoint-every 1)
run "$d/log" train "${args[@]}" --out "$d/a"
# Progress: the last step logged (a resumed run rewrites the log to its checkpoint's lines).
last_step() { steps "$d/b/metrics.jsonl" 2>/dev/null | tail -1 | grep -o '"step":[0-9]*' | grep -o '[0-9]*$' || echo 0; }
train_kills=0
for k in $(seq $kills_wanted); do
  resume=(); [ -e "$d/b/last.safetensors" ] && resume=(--resume)
  # The first kill while the run starts, then each one or two steps on.
  target=0; [ "$k" = 1 ] || target=$(($(last_step) + 1 + RANDOM % 2))
  if killed_after last_step "$target" 0.8 train "${args[@]}" --out "$d/b" "${resume[@]}"; then
    train_kills=$((train_kills + 1))
    echo "train: killed ${delay}s after step $target; the log then ended at step $(last_step)"
  else
    echo "train: finished before the kill"; break
  fi
  for f in last best; do [ ! -e "$d/b/$f.safetensors" ] || whole "$d/b/$f.safetensors"; done
done
if ! grep -q "^trained after" "$d/kill.log"; then
  resume=(); [ -e "$d/b/last.safetensors" ] && resume=(--resume)
  run "$d/log" train "${args[@]}" --out "$d/b" "${resume[@]}"
fi
diff <(steps "$d/a/metrics.jsonl") <(steps "$d/b/metrics.jsonl") || fail "the killed and resumed run's steps differ from the uninterrupted run's"
[ "$(grep -c . "$d/b/metrics.jsonl")" = "$(grep -c . "$d/a/metrics.jsonl")" ] || fail "metrics lines missing or repeated"
cmp "$d/a/last.safetensors" "$d/b/last.safetensors" || fail "the killed and resumed run's final weights differ"
[ -z "$(find "$d/b" -name '*.tmp*')" ] || { ls -la "$d/b"; fail "temporary files left in the run directory"; }

# ---- nvs data make ----
make_args=(--per-category 8 --size 128)  # 104 objects, a few seconds
run "$d/log" data make --out "$d/ma" "${make_args[@]}"
# Progress: objects complete (an object's directory appears, whole, by a rename).
objects() { { find "$d/mb" -mindepth 3 -maxdepth 3 -name views.json -not -path '*/.tmp-*' 2>/dev/null || true; } | wc -l; }
make_kills=0
for k in $(seq $kills_wanted); do
  target=0; [ "$k" = 1 ] || target=$(($(objects) + 1 + RANDOM % 8))
  if killed_after objects "$target" 0.2 data make --out "$d/mb" "${make_args[@]}"; then
    make_kills=$((make_kills + 1))
    echo "data make: killed ${delay}s after $target objects; $(objects) whole"
  else
    echo "data make: finished before the kill"; break
  fi
  # What index.json lists is whole: every file of it reads (or no index is written yet).
  [ ! -e "$d/mb/index.json" ] || run "$d/log" data check "$d/mb"
done
run "$d/log" data make --out "$d/mb" "${make_args[@]}"
diff -r "$d/ma" "$d/mb" || fail "the killed and rerun store differs from one made in one go"

echo "kills survived: train $train_kills, data make $make_kills"
[ $((train_kills + make_kills)) -ge 6 ] || fail "too few kills landed mid-run ($train_kills + $make_kills)"
if [ -n "${NVS_FIGURES:-}" ]; then
  mkdir -p "$NVS_FIGURES"
  echo "{\"train_kills\": $train_kills, \"data_make_kills\": $make_kills}" >"$NVS_FIGURES/kills.json"
fi
echo OK
