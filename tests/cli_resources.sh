#!/usr/bin/env bash
# Resources: a full disk (a small tmpfs) and a read-only run directory give one-line errors
# naming the file, exit 1, and leave the run's earlier checkpoints as they were, so that the run
# resumes once there is room; `nvs data make` on a full disk likewise, its rerun completing the
# store. A model too large for the device is refused with the size asked for and the size
# available.
# The mounts need a private mount namespace: as root `unshare -m`, otherwise a user namespace
# (`unshare -rm`) where the kernel allows one; where neither works the test is skipped (77).
set -euo pipefail
if [ -z "${NVS_MOUNT_NAMESPACE:-}" ]; then
  export NVS_MOUNT_NAMESPACE=1
  if [ "$(id -u)" = 0 ] && unshare -m true 2>/dev/null; then exec unshare -m "$0" "$@"; fi
  if unshare -rm true 2>/dev/null; then exec unshare -rm "$0" "$@"; fi
  echo "SKIP: no private mount namespace (neither root nor user namespaces)"; exit 77
fi
source "$(dirname "$0")/cli_lib.sh"
trap 'umount "$d/disk" 2>/dev/null || true; rm -rf "$d"' EXIT

run "$d/log" data make --out "$d/data" --categories chair,table,car,airplane --per-category 4 --size 32
args=(--data "$d/data" --preset "$tiny" --checkpoint-every 1)
run "$d/log" train "${args[@]}" --out "$d/a" --epochs 1

# A disk that fills up while the run goes on: room for its config and metrics lines, not for
# the next checkpoint (half of one is free).
mkdir "$d/disk"
mount -t tmpfs -o size=16m tmpfs "$d/disk"
cp -a "$d/a" "$d/disk/run"
checkpoint=$(stat -c %s "$d/a/last.safetensors")
free=$(df --output=avail -B1 "$d/disk" | tail -1)
head -c $((free - checkpoint / 2)) /dev/zero >"$d/disk/filler"
refused ".*/disk/run/last.safetensors: .*No space left on device" train "${args[@]}" --out "$d/disk/run" --resume --epochs 2
# The checkpoints as they were; metrics.jsonl may hold the steps after the last checkpoint, which
# a resumed run replaces.
same_run() {
  for f in last.safetensors best.safetensors; do cmp "$d/a/$f" "$d/disk/run/$f" || fail "$1 changed $f"; done
  head -n "$(grep -c . "$d/a/metrics.jsonl")" "$d/disk/run/metrics.jsonl" | cmp - "$d/a/metrics.jsonl" || fail "$1 changed metrics.jsonl's lines"
}
same_run "a full disk"

# The same run directory read-only: refused before a step, nothing changed.
rm "$d/disk/filler"
mount -o remount,ro "$d/disk"
refused ".*/disk/run/[a-z_.]*: .*Read-only file system" train "${args[@]}" --out "$d/disk/run" --resume --epochs 2
refused ".*/disk/new.*Read-only file system" train "${args[@]}" --out "$d/disk/new" --epochs 2
same_run "a read-only disk"

# Room again: the run resumes from its checkpoint and finishes.
mount -o remount,rw,size=64m "$d/disk"
run "$d/log" train "${args[@]}" --out "$d/disk/run" --resume --epochs 2
grep -q "^trained after [0-9]* steps (2 epochs done)" "$d/log" || { cat "$d/log"; fail "resumed run after the full disk"; }

# nvs data make on a disk that fills up: each object that did not fit is named with its file,
# the index lists the others; a rerun with room completes the store and every file of it reads.
umount "$d/disk"
mount -t tmpfs -o size=600k tmpfs "$d/disk"
refused "[1-6] of 6 objects failed \\(listed above\\); the others are in .*/disk/store/index.json" data make --out "$d/disk/store" --categories chair,car --per-category 3 --size 32
grep -q "/disk/store/.*: write failed (No space left on device)" "$d/log" || { cat "$d/log"; fail "the failed objects' files are not named"; }
[ -z "$(find "$d/disk/store" -name '.tmp*')" ] || fail "a failed object's temporary directory was left"
mount -o remount,size=64m "$d/disk"
run "$d/log" data make --out "$d/disk/store" --categories chair,car --per-category 3 --size 32
run "$d/log" data check "$d/disk/store"
grep -q "6 objects" "$d/log" || { cat "$d/log"; fail "data check after the full disk"; }
[ -z "$(find "$d/disk/store" -name '.tmp*')" ] || fail "temporary files left in the store"

# A model too large for the device's memory (the paper preset on lavapipe's 2 GiB): the sizes
# and what to change, not a crash, nothing written.
run "$d/log" data make --out "$d/data228" --categories chair,car --per-category 4 --size 228
refused "out of device memory: asked for [0-9.]+ [MG]iB with [0-9.]+ [MG]iB of [0-9.]+ [MG]iB available \\(the model at batch 2 does not fit" \
  train --data "$d/data228" --preset paper --batch 2 --out "$d/big"
[ ! -e "$d/big/last.safetensors" ] || fail "a model that does not fit wrote a checkpoint"
echo OK
